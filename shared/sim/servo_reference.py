"""What the arm servos aim at between two joint commands.

Commands arrive at the control rate (50 Hz), physics runs at 500 Hz. Held as a step,
each command makes a position servo lurch and then trail a moving arm by kv/kp x
speed (0.1 s with the default gains). With ``feedforward`` the target instead ramps
from where it is to each new command over one nominal command period, and the servo
target is shifted by kv/kp x the ramp's velocity, so the actuator applies
kp (q_ref - q) + kv (qd_ref - qd): it tracks the commanded trajectory the way Franka's
joint controller tracks a streamed one. The ramp never passes the last command and
stops there when commands stop (a dead IK service leaves the arm still).

The period is the nominal one, not the measured gap between commands: over a real
bus commands arrive with a few ms of jitter, and a ramp timed by the last gap would
turn an early command into a burst of double speed.
"""

from __future__ import annotations

import numpy as np


class ServoReference:
    """Servo targets for the 14 arm joints from timed joint commands.

    Without feed-forward it is the plain step hold: the target is the last command.
    """

    def __init__(self, q: np.ndarray, time_s: float, *, period_s: float, kv_over_kp_s: np.ndarray,
                 velocity_limit_rad_s: np.ndarray, feedforward: bool) -> None:
        self._period_s = period_s
        self._kv_over_kp_s = kv_over_kp_s
        self._velocity_limit = velocity_limit_rad_s
        self._feedforward = feedforward
        self._start = self._end = q.copy()
        self._start_s = time_s
        self._durations_s = np.full_like(q, period_s)

    def command(self, q: np.ndarray, time_s: float) -> None:
        """A new joint command at ``time_s``: ramp from the current target to it."""
        self._start = self._position(time_s)
        self._end = q.copy()
        self._start_s = time_s
        # a joint that would have to outrun its velocity limit takes longer instead
        self._durations_s = np.maximum(self._period_s, np.abs(self._end - self._start) / self._velocity_limit)

    def ctrl(self, time_s: float) -> np.ndarray:
        """The servo targets at ``time_s`` (rad): the command itself without feed-forward."""
        if not self._feedforward:
            return self._end.copy()
        progress = self._progress(time_s)
        velocity = np.where(progress < 1.0, (self._end - self._start) / self._durations_s, 0.0)
        return self._start + (self._end - self._start) * progress + self._kv_over_kp_s * velocity

    def _progress(self, time_s: float) -> np.ndarray:
        return np.clip((time_s - self._start_s) / self._durations_s, 0.0, 1.0)

    def _position(self, time_s: float) -> np.ndarray:
        if not self._feedforward:
            return self._end.copy()
        return self._start + (self._end - self._start) * self._progress(time_s)
