"""Bimanual whole-body IK step over PlaCo (one QP per control cycle).

Tasks (soft, weighted): both TCP positions; each TCP's approach axis (z) along the
grip vector toward the other hand; posture toward the human-like rest posture;
small regularisation. Constraints (hard): joint limits, joint velocity limits for
the loop's dt, left-vs-right self-collision margin. Fingers and the floating base
are masked. After the solver, ``shared.kinematics.safety`` enforces limits, step
and clearance exactly, so the output is safe whatever arrives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import placo

from shared.kinematics.config import IkConfig
from shared.kinematics.placo_model import PlacoBimanual
from shared.kinematics.safety import back_off_to_clearance, clamp_joint_step
from shared.robot import arm_base_positions

_APPROACH_AXIS = np.array([0.0, 0.0, 1.0])
_CHANGED_TOL_RAD = 1e-9


@dataclass(frozen=True)
class IkResult:
    """Commanded q (14,), per-hand reach flags and errors (m), and whether safety limited it."""

    q: np.ndarray
    reached_left: bool
    reached_right: bool
    error_left_m: float
    error_right_m: float
    limited: bool
    status: str = "ok"
    min_arm_distance_m: float = math.inf


def _finite_vec(value: object, size: int) -> np.ndarray | None:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return arr if arr.shape == (size,) and np.all(np.isfinite(arr)) else None


class BimanualIK:
    """Stateful IK stage: warm-started from the measured q each cycle."""

    def __init__(self, config: IkConfig = IkConfig()) -> None:
        self.config = config
        self.model = PlacoBimanual(config.mount, with_collisions=config.self_collisions)
        self.limits = self.model.limits
        self._v_max = self.limits.velocity * config.velocity_scale
        self._bases = arm_base_positions(config.mount)
        self._rest = np.array(config.rest_posture_rad)
        self._last_q = self.limits.clip(self._rest)
        self._approach = (np.array([0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.0]))
        self.solver = self._build_solver()

    def _build_solver(self) -> placo.KinematicsSolver:
        cfg, robot = self.config, self.model.robot
        for name, v in zip(self.model.joint_names, self._v_max):
            robot.set_velocity_limit(name, float(v))
        solver = placo.KinematicsSolver(robot)
        solver.mask_fbase(True)
        for name in self.model.finger_names:
            solver.mask_dof(name)
        solver.enable_joint_limits(True)
        solver.enable_velocity_limits(True)
        self._position_tasks = []
        self._axis_tasks = []
        for frame, approach in zip(self.model.tcp_frames, self._approach):
            task = solver.add_position_task(frame, np.zeros(3))
            task.configure(f"{frame}_position", "soft", cfg.position_weight)
            self._position_tasks.append(task)
            axis = solver.add_axisalign_task(frame, _APPROACH_AXIS, approach)
            axis.configure(f"{frame}_approach", "soft", max(cfg.orientation_weight, 1e-12))
            self._axis_tasks.append(axis)
        posture = solver.add_joints_task()
        posture.set_joints(dict(zip(self.model.joint_names, map(float, self._rest))))
        posture.configure("posture", "soft", max(cfg.posture_weight, 1e-12))
        solver.add_regularization_task(cfg.regularization_weight)
        if cfg.self_collisions:
            avoid = solver.add_avoid_self_collisions_constraint()
            avoid.self_collisions_margin = cfg.self_collision_margin_m
            avoid.self_collisions_trigger = cfg.self_collision_trigger_m
            avoid.configure("arm_vs_arm", "hard", 1.0)
        return solver

    def tcp_positions(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: world TCP positions (m) of (left, right) for q (14,)."""
        self.model.set_q(np.asarray(q, dtype=float))
        return self.model.tcp_positions()

    def min_arm_distance_m(self, q: np.ndarray) -> float:
        """Smallest left-vs-right collision-geometry distance at q (inf without pairs)."""
        self.model.set_q(np.asarray(q, dtype=float))
        return self.model.min_arm_distance_m()

    def _sanitise_target(self, target: object, current: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, bool]:
        """Finite target within reach distance of the base; bad input holds the hand."""
        vec = _finite_vec(target, 3)
        if vec is None:
            return current, True
        offset = vec - base
        dist = float(np.linalg.norm(offset))
        if dist > self.config.max_target_distance_m:
            return base + offset * (self.config.max_target_distance_m / dist), True
        return vec, False

    def _update_approach(self, grip_vector: object) -> None:
        grip = _finite_vec(grip_vector, 3)
        if grip is None or float(np.linalg.norm(grip)) < 1e-6:
            return  # keep the previous approach directions
        unit = grip / np.linalg.norm(grip)
        self._approach = (-unit, unit)

    def step(
        self, left_target: object, right_target: object, grip_vector: object, q_measured: object, dt_s: float
    ) -> IkResult:
        """One control cycle; never raises on bad input, always returns a safe q."""
        q_meas = _finite_vec(q_measured, 14)
        status = "ok"
        if q_meas is None:
            q_meas, status = self._last_q, "invalid_measurement"
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
            return self._finish(q_meas, q_meas, 0.0, (None, None), limited=True, status="invalid_dt")
        max_step = self._v_max * float(dt_s)
        q_hold = clamp_joint_step(q_meas, q_meas, self.limits.lower, self.limits.upper, max_step)
        start = np.clip(q_meas, self.limits.lower, self.limits.upper)
        current = self.tcp_positions(start)
        targets, clipped = [], False
        for target, now, base in zip((left_target, right_target), current, self._bases):
            sane, was_clipped = self._sanitise_target(target, now, base)
            targets.append(sane)
            clipped |= was_clipped
        self._update_approach(grip_vector)
        for task, axis, target, approach in zip(self._position_tasks, self._axis_tasks, targets, self._approach):
            task.target_world = target
            axis.targetAxis_world = approach
        self.solver.dt = float(dt_s)
        try:
            self.solver.solve(True)
            q_solved = self.model.get_q()
        except RuntimeError:
            q_solved, status = q_hold, "solver_error"
        if not np.all(np.isfinite(q_solved)):
            q_solved, status = q_hold, "solver_error"
        q_out = clamp_joint_step(q_solved, q_meas, self.limits.lower, self.limits.upper, max_step)
        limited = clipped or bool(np.any(np.abs(q_out - q_solved) > _CHANGED_TOL_RAD))
        return self._finish(q_out, q_hold, dt_s, tuple(targets), limited=limited, status=status)

    def _finish(
        self,
        q_out: np.ndarray,
        q_hold: np.ndarray,
        dt_s: float,
        targets: tuple[np.ndarray | None, np.ndarray | None],
        *,
        limited: bool,
        status: str,
    ) -> IkResult:
        distance = math.inf
        if self.config.self_collisions:
            margin = self.config.self_collision_margin_m
            q_safe, distance = back_off_to_clearance(q_hold, q_out, self.min_arm_distance_m, margin)
            limited |= bool(np.any(q_safe != q_out))
            q_out = q_safe
        self._last_q = q_out
        hands = self.tcp_positions(q_out)
        errors = [
            float(np.linalg.norm(hand - target)) if target is not None else math.inf
            for hand, target in zip(hands, targets)
        ]
        tol = self.config.reach_tol_m
        return IkResult(q_out.copy(), errors[0] < tol, errors[1] < tol, errors[0], errors[1], limited, status, distance)
