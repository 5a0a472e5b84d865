"""Output hygiene for libraries whose C code writes to the process's standard streams."""

import contextlib
import ctypes
import os
import sys

_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def quiet_c_output():
    """Silence what C code prints on file descriptors 1 and 2 meanwhile (PyBullet's build time on import and
    its connection banner, V-HACD progress), so a CLI's output is only its own. Python exceptions still
    propagate and are reported after the streams are back."""
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    saved = [os.dup(fd) for fd in (1, 2)]
    with open(os.devnull, 'wb') as null:
        for fd in (1, 2):
            os.dup2(null.fileno(), fd)
    try:
        yield
    finally:
        # C stdio buffers what is printed to a pipe: flush it into /dev/null before switching back.
        _LIBC.fflush(None)
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)
