"""Which link pairs may collide: the wheel's SRDF exclusions, per arm, plus arm-vs-arm.

MuJoCo does not filter parent/child contacts for bodies welded to the world, and
pinocchio otherwise checks every pair, so both the simulator and the IK need the
same explicit list. Link names are the generated (prefixed) ones.
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET

from shared.errors import RobotModelError
from shared.robot.assets import panda_description_dir
from shared.robot.mount import MountConfig

_ARM_LINKS = tuple(f"link{i}" for i in range(8)) + ("hand", "leftfinger", "rightfinger")


def arm_collision_links(prefix: str) -> tuple[str, ...]:
    """Links of one arm that carry collision geometry."""
    return tuple(prefix + link for link in _ARM_LINKS)


def within_arm_exclusions(config: MountConfig = MountConfig()) -> tuple[tuple[str, str], ...]:
    """Same-arm link pairs the SRDF marks as never/adjacent/default colliding."""
    path = panda_description_dir() / "srdf" / "panda.srdf"
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotModelError(f"cannot read {path}: {exc}") from exc
    pairs = []
    for prefix in (config.left_prefix, config.right_prefix):
        for node in root.findall("disable_collisions"):
            a, b = (node.get(k, "").removeprefix("panda_") for k in ("link1", "link2"))
            pairs.append((prefix + a, prefix + b))
    return tuple(pairs)


def between_arm_pairs(config: MountConfig = MountConfig()) -> tuple[tuple[str, str], ...]:
    """Every left-link vs right-link pair: what self-collision avoidance must watch."""
    return tuple(
        itertools.product(arm_collision_links(config.left_prefix), arm_collision_links(config.right_prefix))
    )
