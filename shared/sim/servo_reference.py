"""What the arm servos aim at between two joint commands.

Commands arrive at the control rate (50 Hz), physics runs at 500 Hz. Held as a step,
each command makes a position servo lurch and then trail a moving arm by kv/kp x
speed (0.1 s with the default gains). With ``feedforward`` the target instead ramps
from where it is to each new command over one nominal command period, and the servo
target is shifted by kv/kp x the ramp's velocity, so the actuator applies
kp (q_ref - q) + kv (qd_ref - qd): it tracks the commanded trajectory the way Franka's
joint controller tracks a streamed one. The ramp never passes the last command and
stops there when commands stop (a dead IK service leaves the arm still).

Commands are played one per nominal period, not as they arrive: over a real bus they
come with a few ms of jitter, a tick with none and then two, and a ramp that rushed
to the newest would turn that into a stop and a burst of double speed. A command
that arrives while the previous one is still ramping waits (at most
``MAX_PENDING``; under a sustained backlog the oldest waiting one is skipped), which
delays the arm by up to a period in exchange for a smooth trajectory.
"""

from __future__ import annotations

from collections import deque

import numpy as np

MAX_PENDING = 2
"""Commands that may wait for the one ramping now; more means the bus is backed up."""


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
        self._start_s = time_s - period_s  # at rest: the ramp to q is over
        self._durations_s = np.full_like(q, period_s)
        self._pending: deque[np.ndarray] = deque(maxlen=MAX_PENDING)

    def command(self, q: np.ndarray, time_s: float) -> None:
        """A new joint command at ``time_s``: ramped in after those already waiting."""
        if not self._feedforward:
            self._end = q.copy()
            return
        self._pending.append(q.copy())
        self._advance(time_s, idle=True)

    def ctrl(self, time_s: float) -> np.ndarray:
        """The servo targets at ``time_s`` (rad): the command itself without feed-forward."""
        if not self._feedforward:
            return self._end.copy()
        self._advance(time_s, idle=False)
        progress = self._progress(time_s)
        velocity = np.where(progress < 1.0, (self._end - self._start) / self._durations_s, 0.0)
        return self._start + (self._end - self._start) * progress + self._kv_over_kp_s * velocity

    def _advance(self, time_s: float, *, idle: bool) -> None:
        """Start ramping to the next waiting command once the current ramp is done: from
        ``time_s`` when the command arrives at an idle arm, else seamlessly where the
        previous ramp ended."""
        while self._pending and np.all(self._progress(time_s) >= 1.0):
            finished_s = self._start_s + float(np.max(self._durations_s))
            self._start, self._end = self._end, self._pending.popleft()
            self._start_s = time_s if idle else finished_s
            # a joint that would have to outrun its velocity limit takes longer instead
            self._durations_s = np.maximum(self._period_s, np.abs(self._end - self._start) / self._velocity_limit)

    def _progress(self, time_s: float) -> np.ndarray:
        return np.clip((time_s - self._start_s) / self._durations_s, 0.0, 1.0)
