"""The cell's model for the driver: TCP poses of measured joints and the holding postures.

Both come from the same generated bimanual model the IK and the simulator use (for
the configured ``robot.model``), so the TCPs the driver publishes are the IK's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from shared.objects import HandoverObject
from shared.robot import MountConfig


def tcp_poses(mount: MountConfig) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Forward kinematics q (14,) -> world ``T_world_tcp`` 4x4 of (left, right)."""
    from shared.kinematics.placo_model import PlacoBimanual

    model = PlacoBimanual(mount, with_collisions=False)

    def poses(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        model.set_q(np.asarray(q, dtype=float))
        left, right = (np.array(model.robot.get_T_world_frame(frame)) for frame in model.tcp_frames)
        return left, right

    return poses


def holding_postures(tree: dict[str, Any], mount: MountConfig) -> Callable[[HandoverObject], np.ndarray]:
    """q (14,) in which the hands hold each object as the simulated cell starts it
    (``sim.hold_center_m``, settled toward the IK's rest posture), computed once per object."""
    from shared.config import section
    from shared.robot.posture import configured_rest_posture
    from shared.sim import SimConfig
    from shared.sim.holding import holding_posture
    from shared.sim.scene import build_scene

    sim = dataclasses.replace(section(tree, "sim", SimConfig), mount=dataclasses.replace(mount, collision="mesh"))
    rest = configured_rest_posture(tree)
    cache: dict[str, np.ndarray] = {}

    def posture(obj: HandoverObject) -> np.ndarray:
        if obj.name not in cache:
            scene = build_scene(sim, obj)
            cache[obj.name] = holding_posture(scene, grip_width_m=obj.grip_width_m,
                                              center_m=np.array(sim.hold_center_m), rest_rad=rest)
        return cache[obj.name].copy()

    return posture
