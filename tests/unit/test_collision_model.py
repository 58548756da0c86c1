"""The IK's trimmed self-collision model decides clearance exactly as the full URDF model does."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from shared.kinematics import IkConfig, PlacoBimanual
from shared.kinematics.collision_model import reach_bound
from shared.robot import MountConfig, between_arm_pairs

TRIGGER_M = IkConfig().self_collision_trigger_m


class _FullModel:
    """Every left-right pair of the URDF's cylinders and spheres, as PlaCo loads them untouched."""

    def __init__(self, robot: PlacoBimanual) -> None:
        self.model = robot.robot.model
        self.geometry = robot.robot.collision_model.copy()
        self.geometry.removeAllCollisionPairs()
        names = [obj.name for obj in self.geometry.geometryObjects]
        link_of = [self.model.frames[obj.parentFrame].name for obj in self.geometry.geometryObjects]
        for a, b in between_arm_pairs(MountConfig()):
            for i, name_i in enumerate(names):
                for j, name_j in enumerate(names):
                    if link_of[i] == a and link_of[j] == b:
                        self.geometry.addCollisionPair(pin.CollisionPair(i, j))
        self.data = self.model.createData()
        self.geometry_data = pin.GeometryData(self.geometry)

    def min_distance_m(self, q: np.ndarray) -> float:
        nearest = pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return float(self.geometry_data.distanceResults[nearest].min_distance)


@pytest.fixture(scope="module")
def models() -> tuple[PlacoBimanual, _FullModel]:
    full = PlacoBimanual(MountConfig(), with_collisions=False)  # geometry as the URDF has it
    trimmed = PlacoBimanual(MountConfig(), with_collisions=True, prune_beyond_m=TRIGGER_M)
    return trimmed, _FullModel(full)


def _random_configurations(robot: PlacoBimanual, count: int, seed: int) -> list[np.ndarray]:
    """Configurations within the joint limits, biased toward the arms reaching for each other."""
    rng = np.random.default_rng(seed)
    lim = robot.limits
    rest = np.clip(np.array(IkConfig().rest_posture_rad), lim.lower, lim.upper)
    out = []
    for k in range(count):
        spread = (0.3, 0.8, 1.5)[k % 3]
        q = np.clip(rest + rng.normal(0, spread, 14), lim.lower, lim.upper)
        state = robot.robot.state.q.copy()
        state[robot.q_index] = q
        out.append(state)
    return out


def test_trimmed_model_checks_a_tenth_of_the_pairs(models: tuple[PlacoBimanual, _FullModel]) -> None:
    trimmed, full = models
    assert len(full.geometry.collisionPairs) == 39 * 39
    assert trimmed.collision_pair_count <= 169  # one capsule per part: at most 13 x 13


def test_minimum_distance_matches_the_full_model_below_the_trigger(models: tuple[PlacoBimanual, _FullModel]) -> None:
    """Where any pair is within the trigger (the constraint and the margin check act), the
    trimmed model reports the full model's clearance, never more (capsules only grow by the
    URDF's rounding, under a millimetre); above it, it also stays above."""
    trimmed, full = models
    close = 0
    for q in _random_configurations(trimmed, 600, seed=3):
        expected = full.min_distance_m(q)
        trimmed.robot.state.q = q
        got = trimmed.min_arm_distance_m()
        if 0.0 <= expected < TRIGGER_M:
            close += 1
            assert expected - 1e-3 <= got <= expected + 1e-9
        elif expected >= TRIGGER_M:
            assert got >= TRIGGER_M - 1e-3
        else:  # interpenetrating: both say so
            assert got < 1e-9
    assert close >= 20  # the comparison above is not vacuous


def test_every_part_stays_inside_its_reach_bound(models: tuple[PlacoBimanual, _FullModel]) -> None:
    trimmed, _ = models
    model, geometry = trimmed.robot.model, trimmed.robot.collision_model
    data = model.createData()
    pin.forwardKinematics(model, data, trimmed.robot.state.q)
    bounds = [reach_bound(model, data, obj) for obj in geometry.geometryObjects]
    assert all(b is not None for b in bounds)
    for q in _random_configurations(trimmed, 200, seed=4):
        pin.forwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data := pin.GeometryData(geometry))
        for obj, bound, placement in zip(geometry.geometryObjects, bounds, geometry_data.oMg):
            shape = obj.geometry
            half = getattr(shape, "halfLength", 0.0)
            for end in (placement.act(np.array([0.0, 0.0, half])), placement.act(np.array([0.0, 0.0, -half]))):
                assert _distance_to_segment(end, bound.a, bound.b) + shape.radius <= bound.radius_m + 1e-9


def _distance_to_segment(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip((point - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * ab)))
