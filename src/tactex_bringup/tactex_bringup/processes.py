"""Child processes of a graph run, and of the benchmarks' runs (pure: no rclpy).

Every node runs in its own process, started as ``python -m <module> --ros-args ...`` with the run's
environment. Children ask the kernel to SIGTERM them when the orchestrator dies (PR_SET_PDEATHSIG), so no
process of the graph outlives the CLI even when the CLI is killed (the recorder only as long as it takes to
finalise its bag). The benchmarks run whole ``tactex explore`` commands the same way (``ChildCommands``), several
at once (``parallel_commands``), so that one stop reaches every one of them.
"""

from concurrent.futures import ThreadPoolExecutor
import contextlib
import ctypes
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import threading
import time

import psutil

_PR_SET_PDEATHSIG = 1
# Loaded here, not in the child: between fork and exec (the orchestrator has threads by then) only the call is safe.
_LIBC = ctypes.CDLL('libc.so.6', use_errno=True)


def _die_with_parent():
    _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


@contextlib.contextmanager
def sigint_held():
    """Hold SIGINT while rclpy runs callbacks and deliver it when the block ends.

    A KeyboardInterrupt raised inside rclpy's executor can leave an entity's handle marked in use; destroying
    the node then waits for ever (a Ctrl-C'd `tactex explore` hung in destroy_when_not_in_use).
    Only the main thread can set signal handlers; elsewhere the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received and callable(previous):
            previous(signal.SIGINT, None)      # Python's handler: KeyboardInterrupt, here, outside rclpy
        elif received and previous == signal.SIG_DFL:
            signal.raise_signal(signal.SIGINT)


class NodeProcess:
    """One node of the graph in its own process, its output in a log file."""

    def __init__(self, name, module, ros_args, env, log_path):
        self.name = name
        self.log_path = Path(log_path)
        self._log = open(self.log_path, 'wb')
        self.process = subprocess.Popen([sys.executable, '-m', module, '--ros-args', *ros_args], env=env,
                                        stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        preexec_fn=_die_with_parent)

    def alive(self):
        """True while the process runs."""
        return self.process.poll() is None

    def cpu_time(self):
        """CPU seconds (user + system) the process has used so far; None once it has exited."""
        try:
            times = psutil.Process(self.process.pid).cpu_times()
        except psutil.Error:
            return None
        return times.user + times.system

    def tail(self, lines=8):
        """The last lines of the node's log."""
        if not self._log.closed:
            self._log.flush()
        text = self.log_path.read_text(errors='replace').splitlines()
        return '\n'.join(text[-lines:])

    def interrupt(self):
        """Ask the node to shut down (SIGINT, like Ctrl-C)."""
        if self.alive():
            self.process.send_signal(signal.SIGINT)

    def finish(self, deadline):
        """Wait until ``deadline`` (monotonic) for the exit, then kill; return the exit code."""
        try:
            self.process.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        self._log.close()
        return self.process.returncode


def stop_all(processes, grace=10.0):
    """Interrupt every process at once, then wait up to ``grace`` seconds; return {name: exit code}."""
    for process in processes:
        process.interrupt()
    deadline = time.monotonic() + grace
    return {process.name: process.finish(deadline) for process in processes}


class ChildCommands:
    """Commands run to their end as child processes, from any number of threads, that one ``stop`` ends together.

    ``stop`` sends every running child SIGTERM, which a ``tactex`` command takes as its stop (the graph stopped,
    the bag finalised, exit 143), and refuses every later ``run``. A run interrupted in its own thread (a Ctrl-C
    in the main thread) stops its child the same way and waits for it before it lets the interrupt go on.
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._running = set()
        self._stopped = False

    def run(self, command, env=None):
        """Run ``command`` (its stdout discarded) to its end; the CompletedProcess with its stderr text."""
        with tempfile.TemporaryFile() as stderr:
            with self._lock:
                if self._stopped:
                    return subprocess.CompletedProcess(command, -signal.SIGTERM, None, 'not started: stopped')
                process = subprocess.Popen(command, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                           stderr=stderr, preexec_fn=_die_with_parent)
                self._running.add(process)
            try:
                process.wait()
            except BaseException:
                with sigint_held():
                    process.send_signal(signal.SIGTERM)
                    process.wait()
                raise
            finally:
                with self._lock:
                    self._running.discard(process)
            stderr.seek(0)
            return subprocess.CompletedProcess(command, process.returncode, None,
                                               stderr.read().decode(errors='replace'))

    def stop(self):
        """SIGTERM every running child and start no further one."""
        with self._lock:
            self._stopped = True
            for process in self._running:
                process.send_signal(signal.SIGTERM)


@contextlib.contextmanager
def parallel_commands(jobs):
    """(thread pool of ``jobs`` workers, ChildCommands for them to run). When the block ends on an exception (a
    Ctrl-C or the CLI's SIGTERM in the main thread, or an error) the pool's queued work is cancelled and every
    running child stopped and waited for, signals held, before the exception goes on; leaving the pool alone
    would wait for every running command, and start every queued one, first."""
    commands = ChildCommands()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        try:
            yield pool, commands
        except BaseException:
            try:
                with sigint_held():
                    commands.stop()
                    pool.shutdown(wait=True, cancel_futures=True)
            except KeyboardInterrupt:
                pass  # a second stop while the first is under way: the exception that began it goes on
            raise
