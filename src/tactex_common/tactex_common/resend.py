"""Requests sent again until one is answered: Fast DDS can drop the answer to a request sent right after
discovery, when the server has not yet matched the client's answer reader (ros2/rmw_fastrtps#842). The server
then only logs a warning ('Failed to send goal response', 'failed to send response (timeout)') and the client
would wait forever."""

import time


def resend_until_answered(send, spin, resend_after, timeout, what, clock=time.monotonic):
    """Call ``send()``, which sends one request and returns its future, and return the result of the earliest
    sent request that is answered; ``send()`` is called again every ``resend_after`` s until then, and
    ``spin(period)`` processes callbacks meanwhile. The futures left unanswered are cancelled, which lets an
    rclpy client forget them (a late answer is then ignored). ``clock()`` gives the time in seconds.

    Raises ValueError for a ``resend_after`` or ``timeout`` that is not positive, and TimeoutError, naming
    ``what`` and how many were sent, when nothing is answered within ``timeout`` s.
    """
    if not resend_after > 0 or not timeout > 0:
        raise ValueError(f'resend_after and timeout must be positive, got {resend_after} and {timeout}')
    futures = [send()]
    deadline = clock() + timeout
    resend_at = clock() + resend_after
    try:
        while True:
            answered = [future for future in futures if future.done()]
            if answered:
                return answered[0].result()
            now = clock()
            if now >= deadline:
                raise TimeoutError(f'{len(futures)} {what} requests went unanswered for {timeout:.0f} s')
            if now >= resend_at:
                futures.append(send())
                resend_at = now + resend_after
            spin(0.05)
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
