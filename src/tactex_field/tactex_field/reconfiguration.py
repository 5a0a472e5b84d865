"""Reconfiguration observer (paper, section 3): detects structural minima and escapes them. Pure.

The robot is *stuck* when the TCP speed and the mean RCP speed both stay below their thresholds for
``window`` seconds. Then a *small reconfiguration* turns the attractive sources repulsive for
``small_duration`` seconds. A small reconfiguration *escaped* when the exploration progressed (a repulsive
source was inserted or an attractive source deleted) between its start and the next time the robot is
stuck; after ``small_attempts`` small reconfigurations in a row that did not escape, a *large
reconfiguration* drives the joints back to a start configuration (joint space).

Beyond the paper, when the observer is built with ``change_viewpoint``: a large reconfiguration moves the
hand on to the next of several start configurations around the object (*viewpoints*, numbered from 0, the
initial one) instead of back to the same one: first back to the current viewpoint (the way out, as in the
paper), then to the next (a move above the object). And a *stalled* exploration also starts one: the hand
keeps revisiting what it knows while sources it cannot reach from here remain. The test is a window that
restarts each time ``stall_contacts`` new contacts have come in since it began (and when a large
reconfiguration ends): when ``stall_window`` seconds pass without that, the exploration has stalled. (Not a
sliding window: contacts trickling in more slowly than ``stall_contacts`` per window hold off a stall until the
window ends.) Each leg of a large reconfiguration ends when the hand has come to rest (every RCP slower than
``rest_speed`` after at least ``min_leg_time``) or after ``large_timeout``.
"""

from dataclasses import dataclass

NONE, SMALL, LARGE = 0, 1, 2


@dataclass(frozen=True)
class ReconfigurationConfig:
    """Thresholds and durations of the observer (speeds in m/s, times in s)."""

    tcp_speed_threshold: float = 0.01
    rcp_speed_threshold: float = 0.015
    window: float = 1.0
    small_duration: float = 1.0
    small_attempts: int = 3
    large_timeout: float = 4.0
    rest_speed: float = 0.01
    min_leg_time: float = 0.5
    stall_window: float = 15.0      # 0: no stall detection
    stall_contacts: int = 10


class ReconfigurationObserver:
    """State machine NONE -> SMALL -> NONE ... -> LARGE -> NONE, with the start time of each reconfiguration.

    ``viewpoint`` is the index of the viewpoint the hand explores from; during a large reconfiguration
    ``target`` is the one the current leg drives to.
    """

    def __init__(self, config=ReconfigurationConfig(), change_viewpoint=False):
        self.config = config
        self.change_viewpoint = change_viewpoint
        self.mode = NONE
        self.small_times = []
        self.large_times = []
        self.stall_times = []
        self.viewpoint = 0
        self.target = 0
        self._slow_since = None
        self._mode_since = 0.0
        self._ineffective = 0
        self._progress_at_small = None
        self._stall_since = 0.0
        self._contacts_at_window_start = 0

    def update(self, t, tcp_speed, mean_rcp_speed, max_rcp_speed, progress, contacts):
        """Advance to time ``t`` [s] and return the mode to apply in this step.

        ``progress`` is a counter that grows whenever the exploration learns something (sources inserted
        or deleted); ``contacts`` counts the repulsive sources inserted so far; ``max_rcp_speed`` is the
        speed of the fastest RCP.
        """
        c = self.config
        if self.mode == SMALL and t - self._mode_since >= c.small_duration:
            self._enter(NONE, t)
        elif self.mode == LARGE:
            elapsed = t - self._mode_since
            if elapsed >= c.large_timeout or (elapsed >= c.min_leg_time and max_rcp_speed < c.rest_speed):
                if self.target == self.viewpoint and self.change_viewpoint:
                    self.target = self.viewpoint + 1
                    self._mode_since = t
                else:
                    self.viewpoint = self.target
                    self._enter(NONE, t)
                    self._stall_since, self._contacts_at_window_start = t, contacts  # a fresh window
        if self.mode != NONE:
            return self.mode
        if contacts - self._contacts_at_window_start >= c.stall_contacts:
            self._stall_since, self._contacts_at_window_start = t, contacts
        elif self.change_viewpoint and 0.0 < c.stall_window <= t - self._stall_since:
            self.stall_times.append(t)
            self._start_large(t)
            return self.mode
        slow = tcp_speed < c.tcp_speed_threshold and mean_rcp_speed < c.rcp_speed_threshold
        if not slow:
            self._slow_since = None
            return NONE
        if self._slow_since is None:
            self._slow_since = t
        if t - self._slow_since < c.window:
            return NONE
        if self._progress_at_small is not None:
            self._ineffective = self._ineffective + 1 if progress == self._progress_at_small else 0
        if self._ineffective >= c.small_attempts:
            self._start_large(t)
        else:
            self._progress_at_small = progress
            self.small_times.append(t)
            self._enter(SMALL, t)
        return self.mode

    def _start_large(self, t):
        self._ineffective = 0
        self._progress_at_small = None
        self.large_times.append(t)
        self.target = self.viewpoint
        self._enter(LARGE, t)

    def _enter(self, mode, t):
        self.mode = mode
        self._mode_since = t
        self._slow_since = None
