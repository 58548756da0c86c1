"""Contact queries on MuJoCo's contact list, vectorised: they run every physics step.

One pass answers "which of these geom groups is within d of the target geom" through a
geom -> group lookup table (``np.isin`` per group would cost more than the physics).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np


class GeomGroups:
    """Groups of geoms (e.g. one hand each) watched for proximity to one target geom."""

    def __init__(self, ngeom: int, groups: Sequence[np.ndarray], target_geom: int) -> None:
        self._group_of = np.full(ngeom, -1, dtype=int)
        for group, geoms in enumerate(groups):
            self._group_of[np.asarray(geoms, dtype=int)] = group
        self._n_groups = len(groups)
        self._target = target_geom

    def near(self, data: mujoco.MjData, distance_m: float) -> np.ndarray:
        """bool (n_groups,): some geom of the group is within ``distance_m`` (negative = penetrating).

        MuJoCo lists a pair once its distance is below the pair's margin + gap, so
        near-contacts are visible only up to the gap set on the target geom.
        """
        found = np.zeros(self._n_groups, dtype=bool)
        ncon = data.ncon
        if ncon == 0:
            return found
        contact = data.contact
        pairs = contact.geom[:ncon]
        first_is_target = pairs[:, 0] == self._target
        involved = (first_is_target | (pairs[:, 1] == self._target)) & (contact.dist[:ncon] <= distance_m)
        partners = np.where(first_is_target, pairs[:, 1], pairs[:, 0])[involved]
        groups = self._group_of[partners]
        found[groups[groups >= 0]] = True
        return found
