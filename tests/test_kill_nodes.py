"""A node SIGKILLed mid-run: the CLI names it and exits non-zero at once, nothing is left, the bag reads back."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import pytest

from tactex_bringup.bag_io import read_messages_mcap, read_messages_rosbags
from tactex_bringup.bag_repair import repair_bag
from tactex_bringup.orchestrator import NODES

REPO = Path(__file__).resolve().parents[1]
MODULES = dict(NODES)
# Seconds from the kill to the CLI's exit: a hang is what it catches. The stop gives the nodes 3 s of grace, then
# the recorder its flush; on this shared 2-core machine that has taken 2-3x its usual time.
EXIT_WITHIN = 15.0


def wait_until_recording(bag, cli, timeout=120):
    """Wait until the bag's .mcap file exists and has grown over two seconds (chunks reach the disk)."""
    deadline = time.monotonic() + timeout
    sizes = []
    while time.monotonic() < deadline:
        assert cli.poll() is None, cli.communicate()[1]
        files = list(bag.glob('*.mcap'))
        sizes = (sizes + [files[0].stat().st_size if files else 0])[-5:]
        if len(sizes) == 5 and 0 < sizes[0] < sizes[-1]:
            return
        time.sleep(0.5)
    pytest.fail(f'the bag {bag} did not grow within {timeout} s (sizes {sizes})')


@pytest.mark.timeout(300)
@pytest.mark.parametrize('node', [
    'field',
    pytest.param('recorder', marks=pytest.mark.slow),
    pytest.param('sim', marks=pytest.mark.slow),
    pytest.param('tactile', marks=pytest.mark.slow),
    pytest.param('vmc', marks=pytest.mark.slow),
])
def test_killed_node_stops_the_run(tmp_path, node, processes_of_session):
    bag = tmp_path / 'bag'
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    cli = subprocess.Popen([sys.executable, '-m', 'tactex_bringup.cli', 'explore', '--object', 'box',
                            '--sim-time', '600', '--bag', str(bag), '--no-progress'],
                           env=env, cwd=REPO, start_new_session=True, stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
    try:
        wait_until_recording(bag, cli)
        targets = [pid for pid, args in processes_of_session(cli.pid) if f'-m {MODULES[node]} ' in args + ' ']
        assert len(targets) == 1, processes_of_session(cli.pid)
        os.kill(targets[0], signal.SIGKILL)
        killed = time.monotonic()
        try:
            _, stderr = cli.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            pytest.fail(f'the CLI did not exit within 60 s of killing {node}')
        took = time.monotonic() - killed
    finally:
        if cli.poll() is None:
            os.killpg(cli.pid, signal.SIGKILL)
            cli.wait()
    print(f'{node}: CLI exit {cli.returncode} {took:.2f} s after the kill')
    left = processes_of_session(cli.pid)
    assert cli.returncode != 0
    assert f"node '{node}'" in stderr, stderr
    assert left == [], left
    assert took <= EXIT_WITHIN, f'the CLI exited {took:.1f} s after the kill'
    if node == 'recorder':
        result = repair_bag(bag)
        assert result['repaired'] and result['recovered'] > 0
        print(f'recorder: repaired, {result["recovered"]} messages recovered, {result["dropped_bytes"]} bytes dropped')
    messages = list(read_messages_rosbags(bag))
    assert len(messages) == len(list(read_messages_mcap(bag))) > 0
