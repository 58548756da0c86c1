"""The bimanual model loaded into PlaCo, with the project's joint order and pairs.

Self-collision pairs are only left-vs-right (each arm's own links are the arm
maker's problem and are mostly excluded by the SRDF anyway). Loading with
``ignore_collisions`` and then our pair list also keeps PlaCo from printing its
neutral-pose collision report on stdout, which services reserve for JSON.
The pairs are then trimmed (``shared.kinematics.collision_model``): one capsule per
link part, and only the pairs that can come within ``prune_beyond_m``.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import placo

from shared.errors import RobotModelError
from shared.kinematics.collision_model import merge_capsules, prune_unreachable_pairs
from shared.robot import (
    MountConfig,
    arm_joint_limits,
    arm_joint_names,
    between_arm_pairs,
    bimanual_urdf,
    finger_joint_names,
    tcp_frame_names,
)


class PlacoBimanual:
    """A PlaCo RobotWrapper plus index maps between q (14,) and PlaCo's state."""

    def __init__(self, mount: MountConfig, *, with_collisions: bool, prune_beyond_m: float | None = None) -> None:
        """``prune_beyond_m``: drop the pairs that can never come this close (None keeps all)."""
        self.urdf_path = bimanual_urdf(mount)
        self.joint_names = arm_joint_names(mount)
        self.finger_names = finger_joint_names(mount) + tuple(
            n.replace("finger_joint1", "finger_joint2") for n in finger_joint_names(mount)
        )
        self.tcp_frames = tcp_frame_names(mount)
        self.limits = arm_joint_limits(self.urdf_path, mount)
        try:
            self.robot = placo.RobotWrapper(str(self.urdf_path), placo.Flags.ignore_collisions)
        except RuntimeError as exc:
            raise RobotModelError(f"PlaCo cannot load {self.urdf_path}: {exc}") from exc
        if with_collisions:
            self._load_pairs(mount, prune_beyond_m)
        # the clearance check reuses its own buffers: PlaCo's distances() allocates them per call
        self._pin_data = self.robot.model.createData()
        self._geometry_data = pin.GeometryData(self.robot.collision_model)
        self.q_index = np.array([self.robot.get_joint_offset(n) for n in self.joint_names])
        self.set_q(np.clip(np.zeros(14), self.limits.lower, self.limits.upper))

    def _load_pairs(self, mount: MountConfig, prune_beyond_m: float | None) -> None:
        merge_capsules(self.robot.collision_model)
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "pairs.json"
            path.write_text(json.dumps([list(pair) for pair in between_arm_pairs(mount)]))
            self.robot.load_collision_pairs(str(path))
        if prune_beyond_m is not None:
            prune_unreachable_pairs(self.robot.model, self.robot.collision_model, self.robot.state.q, prune_beyond_m)

    @property
    def collision_pair_count(self) -> int:
        """How many geometry pairs the distance queries check."""
        return len(self.robot.collision_model.collisionPairs)

    def set_q(self, q: np.ndarray) -> None:
        """Write arm angles (14,) into PlaCo's state and refresh kinematics."""
        state_q = self.robot.state.q.copy()
        state_q[self.q_index] = q
        self.robot.state.q = state_q
        self.robot.update_kinematics()

    def get_q(self) -> np.ndarray:
        return np.array(self.robot.state.q[self.q_index])

    def tcp_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """World TCP positions (m) of the current state."""
        return tuple(np.array(self.robot.get_T_world_frame(f)[:3, 3]) for f in self.tcp_frames)  # type: ignore[return-value]

    def min_arm_distance_m(self) -> float:
        """Smallest left-vs-right geometry distance of the current state (inf without pairs)."""
        geometry = self.robot.collision_model
        if not geometry.collisionPairs:
            return float("inf")
        nearest = pin.computeDistances(
            self.robot.model, self._pin_data, geometry, self._geometry_data, self.robot.state.q
        )
        return float(self._geometry_data.distanceResults[nearest].min_distance)
