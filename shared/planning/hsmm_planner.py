"""The learned planner: the HSMM's phase belief and GMR's velocities from the receiver's motion."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.learning.features import OnlineFeatures
from shared.learning.forward import OnlineForward
from shared.learning.gmr import GmrRegressor
from shared.learning.model import TrainedModel
from shared.planning.base import IntegratingPlanner
from shared.planning.limits import PlanLimits


class HsmmPlanner(IntegratingPlanner):
    """Features -> online HSMM forward over the input marginal -> GMR velocities -> clamp."""

    def __init__(self, model: TrainedModel, rate_hz: float | None = None, max_speed_mps: float = 1.2, *,
                 limits: PlanLimits = PlanLimits()) -> None:
        self.model = model
        rate = model.rate_hz if rate_hz is None else rate_hz
        self.max_speed_mps = max_speed_mps
        self._features = OnlineFeatures(model.layout, rate, model.dist_ref_m)
        self._forward = OnlineForward(model.hsmm.marginal(model.input_dims), rate)
        self._gmr = GmrRegressor.from_joint(model.hsmm.means, model.hsmm.covs, model.input_dims, model.output_dims)
        super().__init__(rate, model.hsmm.init, limits)

    def reset(self, limits: PlanLimits | None = None) -> None:
        super().reset(limits)
        self._features.reset()
        self._forward.reset()

    @property
    def state_bytes(self) -> int:
        """Memory held between steps (bounded: independent of how long it has run)."""
        return self._features.state_bytes + self._forward.state_bytes

    def _velocities(self, rl, rr, left, right, obj, robot_holds):  # type: ignore[no-untyped-def]
        x = self._features.step(rl, rr, left, right, obj)
        z = self.model.normaliser.apply(x, self.model.input_dims)
        h = self._forward.step(self._forward.params.log_emission(z))
        v = self.model.normaliser.invert(self._gmr.predict(z, h), self.model.output_dims)
        return self._clamp(v[:3]), self._clamp(v[3:]), h

    def _clamp(self, v: NDArray[np.float64]) -> NDArray[np.float64]:
        speed = float(np.linalg.norm(v))
        return v if speed <= self.max_speed_mps else v * (self.max_speed_mps / speed)
