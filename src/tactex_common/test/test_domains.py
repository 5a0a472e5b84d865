"""DomainLease: concurrent holders never share a ROS domain."""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile

import pytest

from tactex_common.domains import check_domain_id, DomainLease, MAX_DOMAIN_ID, ros_environment


def test_concurrent_leases_get_different_domains_and_a_released_one_is_reused(tmp_path):
    first = DomainLease(first=20, last=22, lock_dir=tmp_path)
    second = DomainLease(first=20, last=22, lock_dir=tmp_path)
    assert (first.domain_id, second.domain_id) == (20, 21)
    first.release()
    with DomainLease(first=20, last=22, lock_dir=tmp_path) as third:
        assert third.domain_id == 20
    assert DomainLease(first=20, last=22, lock_dir=tmp_path).domain_id == 20  # the block gave it back


def test_a_lease_held_by_another_process_is_skipped_and_a_full_range_is_an_error(tmp_path):
    holder = subprocess.Popen([sys.executable, '-c', 'import time\n'
                               'from tactex_common.domains import DomainLease\n'
                               f'lease = DomainLease(first=30, last=30, lock_dir={str(tmp_path)!r})\n'
                               'print(lease.domain_id, flush=True)\n'
                               'time.sleep(60)'], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == '30'
        with pytest.raises(RuntimeError, match='ROS_DOMAIN_ID 30 is held by another tactex run'):
            DomainLease(first=30, last=30, lock_dir=tmp_path)
        neighbour = DomainLease(first=30, last=31, lock_dir=tmp_path)
        assert neighbour.domain_id == 31
        with pytest.raises(RuntimeError, match='no free ROS_DOMAIN_ID in 30..31'):
            DomainLease(first=30, last=31, lock_dir=tmp_path)
        neighbour.release()
    finally:
        holder.kill()
        holder.wait()
    assert DomainLease(first=30, last=30, lock_dir=tmp_path).domain_id == 30  # the holder's exit freed it


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which('setpriv') is None, reason='needs root to act as another user')
def test_another_user_s_leases_are_skipped_and_the_shared_directory_is_usable():
    with tempfile.TemporaryDirectory() as parent:  # pytest's tmp_path is not open to other users
        Path(parent).chmod(0o755)
        _lease_as_root_then_as_nobody(Path(parent) / 'locks')


def _as_nobody(code):
    return subprocess.run(['setpriv', '--reuid=nobody', '--regid=nogroup', '--clear-groups', sys.executable, '-c',
                           'import sys; sys.path[:0] = sys.argv[1:]\n' + code, *sys.path],
                          capture_output=True, text=True, timeout=60)


def _lease_as_root_then_as_nobody(lock_dir):
    if _as_nobody('import tactex_common.domains').returncode != 0:
        pytest.skip('this checkout or its venv is not readable by the user nobody')
    previous = os.umask(0o077)  # a private umask: the lock file is still readable by other users
    try:
        held = DomainLease(first=40, last=41, lock_dir=lock_dir)
    finally:
        os.umask(previous)
    assert (lock_dir / '40.lock').stat().st_mode & 0o777 == 0o644
    other_user = _as_nobody('from tactex_common.domains import DomainLease\n'
                            f'print(DomainLease(first=40, last=41, lock_dir={str(lock_dir)!r}).domain_id)')
    held.release()
    assert other_user.returncode == 0, other_user.stderr
    assert (held.domain_id, other_user.stdout.strip()) == (40, '41')


def test_the_environment_of_a_domain_keeps_discovery_on_this_host_and_finds_this_interpreter(monkeypatch):
    monkeypatch.setenv('AMENT_PREFIX_PATH', '/opt/elsewhere')
    env = ros_environment(42)
    assert env['ROS_DOMAIN_ID'] == '42' and env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert env['AMENT_PREFIX_PATH'].split(':') == [sys.prefix, '/opt/elsewhere']
    assert ros_environment(42, 'SUBNET')['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'


def test_a_domain_id_outside_what_a_run_may_use_is_refused_naming_it():
    assert check_domain_id(0) == 0 and check_domain_id(MAX_DOMAIN_ID) == MAX_DOMAIN_ID
    for bad in (-1, MAX_DOMAIN_ID + 1, 232, 3.0, '7', True):
        with pytest.raises(ValueError, match=f'got {bad!r}'):
            check_domain_id(bad)
