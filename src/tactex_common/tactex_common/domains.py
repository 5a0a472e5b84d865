"""Exclusive ROS domains on one host and the environment of a process in one (pure: no rclpy).

Every graph run, grasp query and node test takes a lease, so concurrent runs and test suites on one machine
never see each other's topics.
"""

import contextlib
import fcntl
import numbers
import os
from pathlib import Path
import sys
import tempfile


MAX_DOMAIN_ID = 101  # above it the DDS ports of a domain reach Linux's ephemeral port range


class DomainTaken(RuntimeError):
    """The domain asked for, or every domain of the range, is held by another lease."""


def check_domain_id(value):
    """Return ``value`` as a ROS_DOMAIN_ID (an int) a run may use, or raise ValueError naming it."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f'ROS_DOMAIN_ID must be an integer in [0, {MAX_DOMAIN_ID}], got {value!r}')
    return int(value)


class DomainLease:
    """An exclusive ROS_DOMAIN_ID, held by an flock until released (or the ``with`` block ends) or until its
    process exits.

    Domains 11..101 by default: below 11 are the ones people pick by hand; above 101 the DDS ports reach
    Linux's ephemeral port range. Raises DomainTaken when none of ``first``..``last`` is free.
    """

    def __init__(self, first=11, last=MAX_DOMAIN_ID, lock_dir=None):
        self._dir = Path(lock_dir or Path(tempfile.gettempdir()) / 'tactex-domains')
        if not self._dir.is_dir():
            self._dir.mkdir(parents=True, exist_ok=True)
            with contextlib.suppress(PermissionError):  # another user made it meanwhile
                self._dir.chmod(0o1777)  # shared by every user's runs, as /tmp is
        self._file = None
        self.domain_id = None
        for domain_id in range(first, last + 1):
            handle = _open_lock_file(self._dir / f'{domain_id}.lock')
            if handle is None:  # another user's, and not readable: theirs to hold
                continue
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.close()
                continue
            self._file, self.domain_id = handle, domain_id
            return
        raise DomainTaken(f'ROS_DOMAIN_ID {first} is held by another tactex run' if first == last
                          else f'no free ROS_DOMAIN_ID in {first}..{last}')

    def release(self):
        """Give the domain back."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.release()


def _open_lock_file(path):
    """The lock file at ``path`` opened read-only (enough for flock), made readable to all if this call creates
    it; None when another user's file is not readable or cannot be made. An existing file is opened without
    O_CREAT, which a sticky directory refuses on another user's file where the kernel protects regular files
    (fs.protected_regular)."""
    while True:
        try:
            return os.fdopen(os.open(path, os.O_RDONLY))
        except FileNotFoundError:
            pass
        except PermissionError:
            return None
        try:
            descriptor = os.open(path, os.O_RDONLY | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:  # another process made it meanwhile: open that one
            continue
        except PermissionError:  # a directory another user made without write access for others
            return None
        os.fchmod(descriptor, 0o644)  # whatever this process's umask
        return os.fdopen(descriptor)


def ros_environment(domain_id, discovery_range='LOCALHOST'):
    """Environment of the processes of a run or test in ``domain_id``: the current one with that domain,
    discovery kept on this host by default, this interpreter's prefix among the ament prefixes."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = discovery_range
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    prefixes = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if sys.prefix not in prefixes:
        env['AMENT_PREFIX_PATH'] = os.pathsep.join([sys.prefix] + prefixes)
    env['PYTHONUNBUFFERED'] = '1'
    return env
