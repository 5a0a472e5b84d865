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
