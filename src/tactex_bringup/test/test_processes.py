"""Benchmark children: one stop ends every running command, a stop in the running thread ends its own."""

import os
from pathlib import Path
import signal
import sys
import threading
import time

import pytest

from tactex_bringup.processes import ChildCommands, parallel_commands

# A child that says it runs, then on SIGTERM takes a moment (a bag being finalised), says so and exits 143.
CHILD = '''
import pathlib, signal, sys, time
marks = pathlib.Path(sys.argv[1])
def on_sigterm(_signum, _frame):
    time.sleep(0.3)
    (marks / f'stopped-{sys.argv[2]}').touch()
    sys.exit(143)
signal.signal(signal.SIGTERM, on_sigterm)
(marks / f'started-{sys.argv[2]}').touch()
time.sleep(60)
'''


def _child(marks, name):
    return [sys.executable, '-c', CHILD, str(marks), str(name)]


def _wait_for(path, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not Path(path).exists():
        assert time.monotonic() < deadline, f'{path} never appeared'
        time.sleep(0.02)


def test_stop_ends_every_running_child_and_refuses_later_ones(tmp_path):
    commands = ChildCommands()
    results = []
    threads = [threading.Thread(target=lambda n=n: results.append(commands.run(_child(tmp_path, n))))
               for n in range(2)]
    for thread in threads:
        thread.start()
    for n in range(2):
        _wait_for(tmp_path / f'started-{n}')
    started = time.monotonic()
    commands.stop()
    for thread in threads:
        thread.join(timeout=20)
    assert time.monotonic() - started < 10  # not the children's 60 s
    assert sorted(result.returncode for result in results) == [143, 143]
    assert all((tmp_path / f'stopped-{n}').exists() for n in range(2))
    later = commands.run(_child(tmp_path, 'later'))
    assert later.returncode != 0 and 'stopped' in later.stderr
    assert not (tmp_path / 'started-later').exists()


def test_stderr_and_exit_code_come_back():
    result = ChildCommands().run([sys.executable, '-c', 'import sys; sys.stderr.write("no such object"); '
                                                        'sys.exit(2)'])
    assert (result.returncode, result.stderr) == (2, 'no such object')


def test_a_ctrl_c_in_the_running_thread_stops_its_child_and_waits_for_it(tmp_path):
    def interrupt_once_started():
        _wait_for(tmp_path / 'started-0')
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=interrupt_once_started, daemon=True).start()
    with pytest.raises(KeyboardInterrupt):
        ChildCommands().run(_child(tmp_path, 0))
    assert (tmp_path / 'stopped-0').exists()  # the child was stopped and had finished when the interrupt went on


def test_a_stop_leaving_the_pool_stops_the_running_commands_and_starts_no_queued_one(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with parallel_commands(2) as (pool, commands):
            results = pool.map(lambda n: commands.run(_child(tmp_path, n)), range(4))
            for n in range(2):
                _wait_for(tmp_path / f'started-{n}')
            raise KeyboardInterrupt   # what the CLI's Ctrl-C or SIGTERM raises in the main thread
    assert all((tmp_path / f'stopped-{n}').exists() for n in range(2))
    assert not any((tmp_path / f'started-{n}').exists() for n in (2, 3))
    assert [next(results).returncode for _ in range(2)] == [143, 143]  # the queued two were cancelled
