"""Requests sent again until one is answered: Fast DDS can drop the answer to a request sent right after
discovery, when the server has not yet matched the client's answer reader (ros2/rmw_fastrtps#842). The server
then only logs a warning ('Failed to send goal response', 'failed to send response (timeout)') and the client
would wait forever."""

import time


def resend_until_answered(send, spin, resend_after, timeout, what):
    """Call ``send()``, which sends one request and returns its future, and return the result of the first
    future answered; ``send()`` is called again every ``resend_after`` s until then, and ``spin(period)``
    processes callbacks meanwhile. A server answers in the order it took the requests, so the first answer
    is to the earliest request it took.

    Raises TimeoutError, naming ``what`` and how many were sent, when nothing is answered within ``timeout`` s.
    """
    futures = []
    deadline = time.monotonic() + timeout
    while True:
        futures.append(send())
        resend_at = min(deadline, time.monotonic() + resend_after)
        while time.monotonic() < resend_at:
            answered = [future for future in futures if future.done()]
            if answered:
                return answered[0].result()
            spin(0.05)
        if time.monotonic() >= deadline:
            raise TimeoutError(f'{len(futures)} {what} requests went unanswered for {timeout:.0f} s')
