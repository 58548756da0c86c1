"""The learned planner: the HSMM's phase belief and GMR's velocities from the receiver's motion."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.learning.features import OnlineFeatures, facing_receiver_hands
from shared.learning.forward import OnlineForward
from shared.learning.model import TrainedModel
from shared.learning.readout import AffineReadout
from shared.planning.base import IntegratingPlanner, PlannerInput
from shared.planning.limits import PlanLimits
from shared.planning.meeting_height import MeetingHeight
from shared.vectors import vector_norm


TRANSFER = 1
"""Index of the transfer phase in the phase probabilities (reach, transfer, retreat)."""


class HsmmPlanner(IntegratingPlanner):
    """Features -> online HSMM forward over the input marginal -> GMR velocities, plus the
    transfer coupling -> clamp.

    Transfer coupling: in the transfer state giver and receiver hold one rigid object, so
    the giver's hands sit at a fixed offset from the receiver's (the model's
    ``transfer_offset_m``, learnt at mid-transfer). GMR alone integrates its velocities
    open loop and arrives wherever their sum leads: within 5 cm of the human giver's
    transfer point in 38 % of held-out handovers. Adding ``p_transfer x (target - plan) /
    transfer_coupling_s``, where ``target`` is the facing receiver hand minus that offset and
    ``p_transfer`` the forward variable's transfer belief, closes that loop only where the
    demonstrations are coupled, so the reach keeps the learnt velocity profile and the hands
    arrive where the receiver's are (docs/learning.md has the numbers). With
    ``PlannerInput.contact_x_m`` (the loop knows the object's depth) the offset's x is that
    contact distance instead of the training objects' mean. Only while the robot holds the
    object: after the release nothing couples the hands, and a coupled retreat would chase
    the receiver (and, looking like transfer to the features, stay there). None: off.

    ``tcp_hands``: the hands it is given are a robot's TCPs, which hold the object at its
    centre, not a person's hand markers, which sit behind it (the model's
    ``holding_offset_m``, 7 cm in x on ``data/demos``). The features then see the hands that
    much further back, as in training; plans stay in TCP coordinates. Without it, a robot
    looked 7 cm closer to the receiver and holding the object 7 cm off its usual grasp, and a
    replayed receiver met a robot that hardly moved. Off for rollouts on demonstrations,
    whose giver hands are markers.

    ``meeting_height``: while the robot holds the object and the input gives the receiver's
    stature, the hands also rise or sink to the model's ``meeting_height`` for that receiver,
    and move sideways to the receiver's hands, as the gap to the coupling's target closes
    (``shared.planning.meeting_height``): GMR, taught by one pair, lifts by that pair's amount
    whoever the receiver is, and hardly steers sideways. Off, or without a stature or a
    learnt ratio, the height and the side are GMR's and the coupling's.
    """

    def __init__(self, model: TrainedModel, rate_hz: float | None = None, max_speed_mps: float = 1.2, *,
                 limits: PlanLimits = PlanLimits(), transfer_coupling_s: float | None = 0.15,
                 tcp_hands: bool = False, meeting_height: bool = True) -> None:
        if transfer_coupling_s is not None and not transfer_coupling_s > 0:
            raise ValueError("transfer_coupling_s must be positive or None")
        self.model = model
        rate = model.rate_hz if rate_hz is None else rate_hz
        self.max_speed_mps = max_speed_mps
        self.transfer_coupling_s = transfer_coupling_s
        self._marker_shift = model.holding_offset_m.copy() if tcp_hands else np.zeros(3)
        self._transfer_offset_m = (model.transfer_offset_m - np.tile(self._marker_shift, 2)).tolist()
        """(6,) the coupling's offset from the facing receiver hands, in the plan's (TCP or marker)
        coordinates: fixed by the model, so computed once rather than every step."""
        self._features = OnlineFeatures(model.layout, rate, model.dist_ref_m)
        self._forward = OnlineForward(model.hsmm.marginal(model.input_dims), rate, AffineReadout.from_model(model))
        self._meeting = MeetingHeight(rate) if meeting_height and model.meeting_height is not None else None
        super().__init__(rate, model.phase_probabilities(model.hsmm.init), limits)

    def reset(self, limits: PlanLimits | None = None) -> None:
        super().reset(limits)
        self._features.reset()
        self._forward.reset()
        if self._meeting is not None:
            self._meeting.reset()

    @property
    def state_bytes(self) -> int:
        """Memory held between steps (bounded: independent of how long it has run)."""
        return self._features.state_bytes + self._forward.state_bytes

    def _velocities(self, rl, rr, left, right, obj, obs: PlannerInput):  # type: ignore[no-untyped-def]
        x = self._features.step(rl, rr, left - self._marker_shift, right - self._marker_shift, obj)
        h, v = self._forward.step_features(x)  # GMR's velocities mixed by the forward belief
        phase = self.model.phase_probabilities(h)
        if obs.robot_holds and (self.transfer_coupling_s is not None or self._meeting is not None):
            targets = self._coupling_targets(rl, rr, obs.contact_x_m)
            plan = left.tolist() + right.tolist()
            if self.transfer_coupling_s is not None:
                v = self._coupled(v, float(phase[TRANSFER]), targets, plan)
            height_m = None if self._meeting is None else self.model.meeting_height_m(
                obs.receiver_height_m, obs.giver_height_m)
            if self._meeting is not None and height_m is not None:
                centre = [0.5 * (a + b) for a, b in zip(plan[:3], plan[3:])]
                meeting = [0.5 * (a + b) for a, b in zip(targets[:3], targets[3:])]
                # in transfer the coupling owns the hands: both hold, the receiver's hands set the place
                fade = 1.0 - float(phase[TRANSFER])
                side, rise = (fade * u for u in self._meeting.velocities(centre, meeting, height_m))
                v[1] += side  # v is this step's own array (GMR's product or the coupling's)
                v[4] += side
                v[2] += rise
                v[5] += rise
        return self._clamp(v[:3]), self._clamp(v[3:]), phase

    def _coupling_targets(self, rl: NDArray[np.float64], rr: NDArray[np.float64],
                          contact_x_m: float | None) -> list[float]:
        """(6,) where the transfer offset puts the hands next to the receiver's facing ones
        (left xyz, right xyz). Plain floats on these 6-vectors: the same operations per entry
        as on arrays, at a fifth of the cost."""
        offset = self._transfer_offset_m
        if contact_x_m is not None:
            offset = [float(contact_x_m), *offset[1:3], float(contact_x_m), *offset[4:]]
        return [f - o for f, o in zip(facing_receiver_hands(rl, rr).tolist(), offset)]

    def _coupled(self, v: NDArray[np.float64], p_transfer: float, targets: list[float],
                 plan: list[float]) -> NDArray[np.float64]:
        """``v`` plus ``p_transfer`` x (gap from the plan to the coupling's targets) /
        ``transfer_coupling_s``."""
        coupling_s = self.transfer_coupling_s
        return np.array([vi + p_transfer * (t - q) / coupling_s  # type: ignore[operator]
                         for vi, t, q in zip(v.tolist(), targets, plan)])

    def _clamp(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        speed = vector_norm(v)
        return v if speed <= self.max_speed_mps else v * (self.max_speed_mps / speed)
