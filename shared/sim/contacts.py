"""Contact queries on MuJoCo's contact list: they run every physics step.

One pass answers "which of these geom groups is within d of the target geom" through a
geom -> group lookup table (``np.isin`` per group would cost more than the physics). The
pass runs over the contact list as plain Python values: a few dozen contacts cost less
that way than the ten numpy calls of a vectorised pass (48 -> 30 us per step here).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np


class GeomGroups:
    """Groups of geoms (e.g. one hand each) watched for proximity to one target geom."""

    def __init__(self, ngeom: int, groups: Sequence[np.ndarray], target_geom: int) -> None:
        group_of = np.full(ngeom, -1, dtype=int)
        for group, geoms in enumerate(groups):
            group_of[np.asarray(geoms, dtype=int)] = group
        self._group_of: list[int] = group_of.tolist()
        self._n_groups = len(groups)
        self._target = int(target_geom)

    def near(self, data: mujoco.MjData, distance_m: float) -> np.ndarray:
        """bool (n_groups,): some geom of the group is within ``distance_m`` (negative = penetrating).

        MuJoCo lists a pair once its distance is below the pair's margin + gap, so
        near-contacts are visible only up to the gap set on the target geom.
        """
        found = [False] * self._n_groups
        ncon = data.ncon
        if ncon:
            contact = data.contact
            target, group_of = self._target, self._group_of
            for (first, second), dist in zip(contact.geom[:ncon].tolist(), contact.dist[:ncon].tolist()):
                if dist > distance_m:
                    continue
                partner = second if first == target else first if second == target else -1
                if partner >= 0 and group_of[partner] >= 0:
                    found[group_of[partner]] = True
        return np.array(found)
