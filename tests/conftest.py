"""Helpers of the cross-package tests: run the real `tactex` CLI as a child process."""

import os
from pathlib import Path
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]


def tactex(*args, timeout=600, **popen):
    """Run `tactex ARGS...` with this interpreter; return the CompletedProcess."""
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([sys.executable, '-m', 'tactex_bringup.cli', *args], capture_output=True, text=True,
                          timeout=timeout, env=env, cwd=REPO, **popen)


@pytest.fixture(scope='session')
def run_tactex():
    """The `tactex` runner."""
    return tactex


def session_processes(session_id):
    """``(pid, args)`` of the processes alive in the session (a CLI started in its own and every node it started)."""
    out = subprocess.run(['ps', '-eo', 'pid=,sid=,args='], capture_output=True, text=True).stdout
    rows = [line.split(None, 2) + [''] for line in out.splitlines()]
    return [(int(row[0]), row[2]) for row in rows if int(row[1]) == session_id]


@pytest.fixture(scope='session')
def processes_of_session():
    """``session_processes``, for the tests."""
    return session_processes
