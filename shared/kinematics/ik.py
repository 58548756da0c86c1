"""Bimanual whole-body IK step over PlaCo (one QP per control cycle).

Tasks (soft, weighted): both TCP positions; each TCP's approach axis (z) along the
grip vector toward the other hand; while the robot holds an object, the pose of the
right TCP in the left TCP frame (both hands are clamped to one rigid object);
posture toward the human-like rest posture; small regularisation. Constraints
(hard): joint limits, joint velocity limits for the loop's dt, left-vs-right
self-collision margin. Fingers and the floating base are masked. After the solver,
``shared.kinematics.safety`` enforces limits, step and clearance exactly, so the
output is safe whatever arrives.

The step bound is on the *command*: consecutive commands differ by at most
v_max·dt. The position servos lag their command by ~0.1 s, so bounding the command
from the measured q instead would cap the arm at a fraction of its speed. The
command also stays within ``max_tracking_error_rad`` of the measured q.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import placo

from shared.errors import ContractError
from shared.kinematics.config import IkConfig
from shared.kinematics.placo_model import PlacoBimanual
from shared.kinematics.safety import back_off_to_clearance, command_bounds, intersect_bounds, scaled_into_bounds
from shared.robot import arm_base_positions
from shared.vectors import all_finite, any_true, vector_norm

_APPROACH_AXIS = np.array([0.0, 0.0, 1.0])
_FINGER_AXIS = np.array([0.0, 1.0, 0.0])  # the fingers close along the TCP's y axis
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
    return arr if arr.shape == (size,) and all_finite(arr) else None


class BimanualIK:
    """Stateful IK stage: remembers its previous command and, while holding, the hands' relative pose.

    Per handover: ``reset()`` then ``hold(q_measured)`` on the first measured state,
    ``release()`` once the grippers open, ``step(...)`` every cycle.
    """

    def __init__(self, config: IkConfig = IkConfig()) -> None:
        self.config = config
        self.model = PlacoBimanual(
            config.mount, with_collisions=config.self_collisions, prune_beyond_m=config.self_collision_trigger_m
        )
        self.limits = self.model.limits
        self._v_max = self.limits.velocity * config.velocity_scale
        self._bases = arm_base_positions(config.mount)
        self._rest = np.array(config.rest_posture_rad)
        self._fallback_q = self.limits.clip(self._rest)
        self._q_prev: np.ndarray | None = None
        self._prev_clearance_m = math.inf  # of ``_q_prev``, from the clearance check
        self._approach = (np.array([0.0, -1.0, 0.0]), np.array([0.0, 1.0, 0.0]))
        self._hold_tasks: list[placo.Task] = []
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
        self._avoidance = self._add_avoidance(solver) if cfg.self_collisions else None
        return solver

    def _add_avoidance(self, solver: placo.KinematicsSolver) -> placo.AvoidSelfCollisionsKinematicsConstraint:
        avoidance = solver.add_avoid_self_collisions_constraint()
        avoidance.self_collisions_margin = self.config.self_collision_margin_m
        avoidance.self_collisions_trigger = self.config.self_collision_trigger_m
        avoidance.configure("arm_vs_arm", "hard", 1.0)
        return avoidance

    def _avoid_only_when_near(self, clearance_m: float | None) -> None:
        """Keep the self-collision constraint in the QP only while some pair is within the
        trigger at the solver's state (where it linearises).

        PlaCo's constraint computes every pair's distance on each solve (half the step's
        time) and adds rows only for pairs nearer than the trigger; with none, the QP is
        the same without it. The clearance check's pinocchio query answers that question
        in microseconds (``clearance_m``: its answer for the previous command, when the
        solver starts there; None: ask it now), so the result is unchanged and far arms
        cost nothing.
        """
        if clearance_m is None:
            clearance_m = self.model.min_arm_distance_m()
        near = clearance_m < self.config.self_collision_trigger_m
        if near and self._avoidance is None:
            self._avoidance = self._add_avoidance(self.solver)
        elif not near and self._avoidance is not None:
            self.solver.remove_constraint(self._avoidance)  # the solver owns it: gone now
            self._avoidance = None

    @property
    def holding(self) -> bool:
        """Whether the relative pose of the hands is being kept (between ``hold`` and ``release``)."""
        return bool(self._hold_tasks)

    def reset(self) -> None:
        """A new handover: forget the previous command (the next step starts from the
        measured q, wherever the arm was moved in between) and stop holding."""
        self._q_prev = None
        self.release()

    def hold(self, q_measured: object) -> None:
        """Keep the right TCP's pose in the left TCP frame as it is at ``q_measured`` (14,),
        and each TCP's finger axis in its world direction (the object stays level).

        Call when both grippers hold the object (start of a handover); calling it again
        re-captures the pose. Raises ``ContractError`` unless q is 14 finite angles.
        """
        q = _finite_vec(q_measured, 14)
        if q is None:
            raise ContractError(f"BimanualIK.hold needs 14 finite joint angles, got {q_measured!r}")
        self.release()
        self.model.set_q(np.clip(q, self.limits.lower, self.limits.upper))
        left, right = self.model.tcp_frames
        robot = self.model.robot
        T_left_right = np.linalg.inv(robot.get_T_world_frame(left)) @ robot.get_T_world_frame(right)
        cfg = self.config
        if cfg.hold_orientation_weight > 0:
            task = self.solver.add_relative_orientation_task(left, right, T_left_right[:3, :3])
            task.configure("hold_orientation", "soft", cfg.hold_orientation_weight)
            self._hold_tasks.append(task)
        if cfg.hold_position_weight > 0:
            task = self.solver.add_relative_position_task(left, right, T_left_right[:3, 3])
            task.configure("hold_position", "soft", cfg.hold_position_weight)
            self._hold_tasks.append(task)
        if cfg.hold_level_weight > 0:
            for frame in (left, right):
                finger_axis_world = np.array(robot.get_T_world_frame(frame))[:3, 1]
                task = self.solver.add_axisalign_task(frame, _FINGER_AXIS, finger_axis_world)
                task.configure(f"{frame}_level", "soft", cfg.hold_level_weight)
                self._hold_tasks.append(task)

    def release(self) -> None:
        """The grippers have let go: the hands may again move relative to each other."""
        for task in self._hold_tasks:
            self.solver.remove_task(task)
        self._hold_tasks = []

    def tcp_positions(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: world TCP positions (m) of (left, right) for q (14,)."""
        self.model.set_q(np.asarray(q, dtype=float))
        return self.model.tcp_positions()

    def tcp_transforms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward kinematics: world 4x4 poses ``T_world_tcp`` of (left, right) for q (14,)."""
        self.model.set_q(np.asarray(q, dtype=float))
        return tuple(np.array(self.model.robot.get_T_world_frame(f)) for f in self.model.tcp_frames)  # type: ignore[return-value]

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
        dist = vector_norm(offset)
        if dist > self.config.max_target_distance_m:
            return base + offset * (self.config.max_target_distance_m / dist), True
        return vec, False

    def _update_approach(self, grip_vector: object) -> None:
        grip = _finite_vec(grip_vector, 3)
        if grip is None or vector_norm(grip) < 1e-6:
            return  # keep the previous approach directions
        unit = grip / vector_norm(grip)
        self._approach = (-unit, unit)

    def _start_point(self, q_meas: np.ndarray) -> np.ndarray:
        """Where the solver linearises: the previous command while the arm tracks it,
        else (first step, after a reset, a blocked or moved arm) the measured q."""
        prev = self._q_prev
        if prev is not None and float(np.max(np.abs(prev - q_meas))) <= self.config.max_tracking_error_rad:
            return prev
        return np.clip(q_meas, self.limits.lower, self.limits.upper)

    def step(
        self, left_target: object, right_target: object, grip_vector: object, q_measured: object, dt_s: float
    ) -> IkResult:
        """One control cycle; never raises on bad input, always returns a safe q.

        The result is within the joint limits and within v_max·dt_s of the previous
        command (of the measured q when there is none); see ``command_bounds``.
        """
        q_meas = _finite_vec(q_measured, 14)
        status = "ok"
        if q_meas is None:
            q_meas = self._q_prev if self._q_prev is not None else self._fallback_q
            status = "invalid_measurement"
        q_from = q_meas if self._q_prev is None else self._q_prev
        if not (isinstance(dt_s, (int, float)) and math.isfinite(dt_s) and dt_s > 0):
            return self._finish(q_from, q_from, (None, None), limited=True, status="invalid_dt")
        # hard box (step, limits); the hold point stays in it, so backing off toward it for
        # clearance keeps both. The tracking bound comes last and yields to clearance.
        lo_hard, hi_hard = command_bounds(q_from, self._v_max * float(dt_s), self.limits.lower, self.limits.upper)
        q_hold = np.clip(q_from, lo_hard, hi_hard)
        track = self.config.max_tracking_error_rad
        lo, hi = intersect_bounds(lo_hard, hi_hard, q_meas - track, q_meas + track)
        start = self._start_point(q_meas)
        current = self.tcp_positions(start)  # also puts the solver's state there
        if self.config.self_collisions:
            self._avoid_only_when_near(self._prev_clearance_m if start is self._q_prev else None)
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
        if not all_finite(q_solved):
            q_solved, status = q_hold, "solver_error"
        q_out = scaled_into_bounds(q_hold, q_solved, lo, hi)
        limited = clipped or any_true(np.abs(q_out - q_solved) > _CHANGED_TOL_RAD)
        return self._finish(q_out, q_hold, tuple(targets), limited=limited, status=status)

    def _finish(
        self,
        q_out: np.ndarray,
        q_hold: np.ndarray,
        targets: tuple[np.ndarray | None, np.ndarray | None],
        *,
        limited: bool,
        status: str,
    ) -> IkResult:
        distance = math.inf
        if self.config.self_collisions:
            margin = self.config.self_collision_margin_m
            q_safe, distance = back_off_to_clearance(q_hold, q_out, self.min_arm_distance_m, margin)
            limited |= any_true(q_safe != q_out)
            q_out = q_safe
        self._q_prev, self._prev_clearance_m = q_out.copy(), distance
        hands = self.tcp_positions(q_out)
        errors = [
            vector_norm(hand - target) if target is not None else math.inf
            for hand, target in zip(hands, targets)
        ]
        tol = self.config.reach_tol_m
        return IkResult(q_out.copy(), errors[0] < tol, errors[1] < tol, errors[0], errors[1], limited, status, distance)
