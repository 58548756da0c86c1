"""When the object counts as dropped.

A drop is an event of the handover, so the simulator latches it until the next reset:
an object that bounced back up or was caught afterwards was still dropped.
"""

from __future__ import annotations

import mujoco
import numpy as np

from shared.sim.config import SimConfig
from shared.sim.contacts import GeomGroups
from shared.sim.scene import Scene


class DropDetector:
    """Dropped = centre below ``drop_height_m``, touching the floor, or free and falling."""

    def __init__(self, scene: Scene, config: SimConfig) -> None:
        index = scene.index
        self._body = index.object_body
        self._vz_dof = index.object_dof_adr + 2  # free joint: linear velocity (world) first
        self._floor = GeomGroups(scene.model.ngeom, [np.array([index.object_geom])], index.floor_geom)
        self._height_m = config.drop_height_m
        self._speed_mps = config.drop_speed_mps

    def dropped(self, data: mujoco.MjData, *, held: bool) -> bool:
        """Whether the object is dropped *now* (the caller latches it)."""
        if data.xpos[self._body, 2] < self._height_m or self._floor.near(data, 0.0)[0]:
            return True
        return not held and data.qvel[self._vz_dof] < -self._speed_mps
