"""Reconfiguration observer (paper, section 3): detects structural minima and escapes them. Pure.

The robot is *stuck* when the TCP speed and the mean RCP speed both stay below their thresholds for
``window`` seconds. Then a *small reconfiguration* turns the attractive sources repulsive for
``small_duration`` seconds. A small reconfiguration *escaped* when the exploration progressed (a repulsive
source was inserted or an attractive source deleted) between its start and the next time the robot is
stuck; after ``small_attempts`` small reconfigurations in a row that did not escape, a *large
reconfiguration* drives the joints back to the initial configuration, until the RCPs are within
``home_tolerance`` of where they started or ``large_timeout`` has passed.
"""

from dataclasses import dataclass

NONE, SMALL, LARGE = 0, 1, 2


@dataclass(frozen=True)
class ReconfigurationConfig:
    """Thresholds and durations of the observer (speeds in m/s, times in s, lengths in m)."""

    tcp_speed_threshold: float = 0.01
    rcp_speed_threshold: float = 0.015
    window: float = 1.0
    small_duration: float = 1.0
    small_attempts: int = 3
    large_timeout: float = 4.0
    home_tolerance: float = 0.01


class ReconfigurationObserver:
    """State machine NONE -> SMALL -> NONE ... -> LARGE -> NONE, with the start time of each reconfiguration."""

    def __init__(self, config=ReconfigurationConfig()):
        self.config = config
        self.mode = NONE
        self.small_times = []
        self.large_times = []
        self._slow_since = None
        self._mode_since = 0.0
        self._ineffective = 0
        self._progress_at_small = None

    def update(self, t, tcp_speed, mean_rcp_speed, progress, home_distance):
        """Advance to time ``t`` [s] and return the mode to apply in this step.

        ``progress`` is a counter that grows whenever the exploration learns something (sources inserted
        or deleted); ``home_distance`` is the largest distance of an RCP from its initial position [m].
        """
        c = self.config
        if self.mode == SMALL and t - self._mode_since >= c.small_duration:
            self._enter(NONE, t)
        elif self.mode == LARGE and (home_distance <= c.home_tolerance or t - self._mode_since >= c.large_timeout):
            self._enter(NONE, t)
        if self.mode != NONE:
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
            self._ineffective = 0
            self._progress_at_small = None
            self.large_times.append(t)
            self._enter(LARGE, t)
        else:
            self._progress_at_small = progress
            self.small_times.append(t)
            self._enter(SMALL, t)
        return self.mode

    def _enter(self, mode, t):
        self.mode = mode
        self._mode_since = t
        self._slow_since = None
