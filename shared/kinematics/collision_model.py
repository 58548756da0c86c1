"""The IK's self-collision model: one capsule per link part, and only pairs that can meet.

Why: PlaCo's avoidance constraint computes every pair's distance each solve, and the
safety check after it computes them again. The primitive URDF (URDF has no capsule)
writes each link part as a cylinder plus a sphere of the same radius on each end,
which is exactly a capsule; three objects per part make nine pairs (and up to nine
redundant constraint rows) where one capsule pair holds the same geometry. Merging
them changes no distance.

Then a left-right pair is dropped only when its two parts provably never come within
the constraint's trigger distance, whatever the joint angles: each part's reach is
bounded by a capsule fixed in the world (``reach_bound``), and the distance between
two such bounds is a lower bound of the parts' distance. A dropped pair therefore
could never have become an active constraint nor decided the clearance check: the
minimum over the kept pairs is below the trigger exactly when the full model's is,
and then equal to it.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

_CAP_TOL_M = 1e-9
MERGE_TOL_M = 1e-3  # a sphere this close to a cylinder end is its cap
_FIXED_JOINTS = ("JointModelFreeFlyer",)  # PlaCo's floating base, masked in the IK
_REVOLUTE_JOINTS = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")
_AXIS = {f"JointModelR{name}": np.eye(3)[k] for k, name in enumerate("XYZ")}  # aligned revolute axes
_PRISMATIC_JOINTS = ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned")


@dataclass(frozen=True)
class ReachBound:
    """World capsule (segment ``a``-``b`` [m], ``radius_m``) a geometry stays inside for every q."""

    a: np.ndarray
    b: np.ndarray
    radius_m: float

    def distance_m(self, other: ReachBound) -> float:
        """Smallest distance between the two capsules (0 when they overlap)."""
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        d = coal.distance(*self.as_coal(), *other.as_coal(), req, res)
        return max(float(d), 0.0)

    def as_coal(self) -> tuple[coal.CollisionGeometry, coal.Transform3s]:
        """The capsule as a coal shape (a sphere when the segment is a point) and its pose."""
        axis = self.b - self.a
        length = float(np.linalg.norm(axis))
        centre = 0.5 * (self.a + self.b)
        if length < _CAP_TOL_M:
            return coal.Sphere(self.radius_m), coal.Transform3s(np.eye(3), centre)
        rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), axis / length).matrix()
        return coal.Capsule(self.radius_m, length), coal.Transform3s(rotation, centre)


def _segment_distance(point: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance of ``point`` from the segment a-b."""
    ab = b - a
    t = float(np.clip((point - a) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * ab)))


def _end_cap(objects: list, cylinder: pin.GeometryObject, end: np.ndarray, taken: set[str]) -> pin.GeometryObject | None:
    """The sphere of the cylinder's radius centred within ``MERGE_TOL_M`` of one of its ends."""
    for sphere in objects:
        if (
            sphere.name not in taken
            and isinstance(sphere.geometry, coal.Sphere)
            and sphere.parentJoint == cylinder.parentJoint
            and abs(sphere.geometry.radius - cylinder.geometry.radius) < _CAP_TOL_M
            and float(np.linalg.norm(sphere.placement.translation - end)) < MERGE_TOL_M
        ):
            return sphere
    return None


def merge_capsules(geometry: pin.GeometryModel) -> int:
    """Replace every cylinder whose two ends carry a sphere of its radius by one capsule
    and remove those spheres. Call before adding collision pairs. Returns the merges done.

    The capsule runs between the sphere centres; where the cylinder's axis strays from
    that segment (rounded URDF angles: tens of micrometres here) the radius grows by the
    stray, so the capsule always holds the parts it replaces and no margin shrinks.
    """
    objects = list(geometry.geometryObjects)
    taken: set[str] = set()
    merged = 0
    for cylinder in objects:
        if not isinstance(cylinder.geometry, coal.Cylinder):
            continue
        centre = cylinder.placement.translation
        half = cylinder.placement.rotation[:, 2] * cylinder.geometry.halfLength
        ends = (centre + half, centre - half)
        first = _end_cap(objects, cylinder, ends[0], taken)
        second = _end_cap(objects, cylinder, ends[1], taken | ({first.name} if first else set()))
        if first is None or second is None:
            continue
        a, b = first.placement.translation, second.placement.translation
        stray = max(_segment_distance(e, a, b) for e in ends)
        segment = ReachBound(a, b, float(cylinder.geometry.radius) + stray)
        shape, placement = segment.as_coal()
        cylinder.geometry = shape
        cylinder.placement = pin.SE3(placement.getRotation(), placement.getTranslation())
        taken |= {first.name, second.name}
        merged += 1
    for name in taken:
        geometry.removeGeometryObject(name)
    return merged


def _local_segment(obj: pin.GeometryObject) -> tuple[np.ndarray, np.ndarray, float] | None:
    """The geometry as a capsule in its parent joint's frame (ends, radius); None if unknown."""
    shape, placement = obj.geometry, obj.placement
    centre, z = placement.translation, placement.rotation[:, 2]
    if isinstance(shape, coal.Sphere):
        return centre, centre, float(shape.radius)
    if isinstance(shape, coal.Capsule):
        return centre + z * shape.halfLength, centre - z * shape.halfLength, float(shape.radius)
    if isinstance(shape, coal.Cylinder):  # the capsule around it
        return centre + z * shape.halfLength, centre - z * shape.halfLength, float(shape.radius)
    return None


def reach_bound(model: pin.Model, data: pin.Data, obj: pin.GeometryObject) -> ReachBound | None:
    """A world capsule holding ``obj`` for every q (``data`` has any forward kinematics).

    Fixed parts bound themselves. A part on the first moving joint of its chain sweeps a
    solid of revolution about that joint's axis: a capsule on the axis holds it. Deeper
    parts stay within a ball around that joint's origin whose radius sums the chain's
    link offsets (revolute joints keep distances to their origin), prismatic travel and
    the part's own extent. None when the chain holds a joint of another kind.
    """
    segment = _local_segment(obj)
    if segment is None:
        return None
    end1, end2, radius = segment
    chain = []
    joint = obj.parentJoint
    while joint > 0 and model.joints[joint].shortname() not in _FIXED_JOINTS:
        chain.append(joint)
        joint = model.parents[joint]
    placement = data.oMi[obj.parentJoint]
    if not chain:
        return ReachBound(placement.act(end1), placement.act(end2), radius)
    first = chain[-1]
    if any(model.joints[j].shortname() not in _REVOLUTE_JOINTS + _PRISMATIC_JOINTS for j in chain):
        return None
    origin = (data.oMi[model.parents[first]] * model.jointPlacements[first]).translation  # before its own motion
    if len(chain) == 1 and model.joints[first].shortname() in _AXIS:
        axis = data.oMi[first].rotation @ _AXIS[model.joints[first].shortname()]
        ends = [placement.act(e) - origin for e in (end1, end2)]
        along = [float(e @ axis) for e in ends]
        across = max(float(np.linalg.norm(e - a * axis)) for e, a in zip(ends, along))
        return ReachBound(origin + min(along) * axis, origin + max(along) * axis, across + radius)
    extent = max(float(np.linalg.norm(end1)), float(np.linalg.norm(end2))) + radius
    for j in chain:
        if j != first:
            extent += float(np.linalg.norm(model.jointPlacements[j].translation))
        if model.joints[j].shortname() in _PRISMATIC_JOINTS:
            idx = model.joints[j].idx_q
            extent += max(abs(model.lowerPositionLimit[idx]), abs(model.upperPositionLimit[idx]))
    return ReachBound(origin, origin, extent)


def prune_unreachable_pairs(model: pin.Model, geometry: pin.GeometryModel, q: np.ndarray, trigger_m: float) -> int:
    """Remove the collision pairs whose parts can never come within ``trigger_m``; returns how many.

    ``q`` is any configuration (it only places the fixed parts and the first joints'
    axes, which no joint moves). A pair with an unknown shape or joint is kept.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    bounds = [reach_bound(model, data, obj) for obj in geometry.geometryObjects]
    pairs = [(pair.first, pair.second) for pair in geometry.collisionPairs]  # copies: removal shifts the vector
    kept = [
        (i, j) for i, j in pairs
        if bounds[i] is None or bounds[j] is None or bounds[i].distance_m(bounds[j]) <= trigger_m
    ]
    geometry.removeAllCollisionPairs()
    for i, j in kept:
        geometry.addCollisionPair(pin.CollisionPair(i, j))
    return len(pairs) - len(kept)
