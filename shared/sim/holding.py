"""A joint posture in which the two hands hold an object of a given grip width.

The simulator must be able to start a handover on its own (``reset`` without ``q0``),
so it needs the robot *already holding* the object: TCPs at ``center +- (0, w/2, 0)``,
approach axes pointing at each other and finger axes vertical (so a pinch closes on
the object's top and bottom faces). Solved per arm by damped least squares on the
simulator's own kinematics (the generated URDF), starting from the project's rest
posture, then moved along the arm's self-motion (the elbow's swing, which leaves the hold
as it is) to the posture nearest rest: the one the pipeline's IK, which pulls toward rest,
keeps. "Rest" is the one the cell's IK is configured with (``ik.rest_posture_rad``, read by
``shared.robot.posture.configured_rest_posture``), the project's by default. This is a
setup helper, not the pipeline's IK.
"""

from __future__ import annotations

import mujoco
import numpy as np

from shared.errors import ConfigError
from shared.robot import rest_posture
from shared.sim.scene import Scene

_UP = np.array([0.0, 0.0, 1.0])
_DAMPING = 1e-2
_MAX_ITERS = 1000
_POSITION_TOL_M = 1e-4
_AXIS_TOL = 1e-3
_ACCEPT_POSITION_M = 2e-3
_ACCEPT_AXIS = 0.05  # |sin| of the remaining axis misalignment (about 3 degrees)
_J7_SEEDS_RAD = (0.0, 0.5 * np.pi, -0.5 * np.pi)
_SELF_MOTION_RANK_TOL = 1e-6
_SELF_MOTION_STEP_RAD = 0.05
_SETTLED_RAD = 1e-3


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _tcp_task(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, target_m: np.ndarray, approach: np.ndarray, dofs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Stacked error and the matrix J with J dq = error for a Gauss-Newton step.

    Position error is target - p (rate -J_p dq). Axis errors are ``a x t``, whose rate
    with da = w x a is skew(t) skew(a) J_w dq, so their rows enter with a minus sign.
    The finger-axis error ``y x up`` vanishes for y = +-up: either finger order is fine.
    """
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    mujoco.mj_jacBody(model, data, jacp, jacr, body)
    rot = data.xmat[body].reshape(3, 3)
    z_axis, y_axis = rot[:, 2], rot[:, 1]
    error = np.concatenate([target_m - data.xpos[body], np.cross(z_axis, approach), np.cross(y_axis, _UP)])
    jr = jacr[:, dofs]
    jac = np.vstack([jacp[:, dofs], -_skew(approach) @ _skew(z_axis) @ jr, -_skew(_UP) @ _skew(y_axis) @ jr])
    return error, jac


def _self_motion(jac: np.ndarray) -> np.ndarray:
    """(7, n) orthonormal basis of the joint motions that leave the hold unchanged: the
    directions the task's Jacobian (rank 6: position, approach axis, finger axis) does not see."""
    _, singular, vt = np.linalg.svd(jac)
    rank = int(np.sum(singular > _SELF_MOTION_RANK_TOL * singular[0]))
    return vt[rank:].T


def _solve_arm(
    scene: Scene, data: mujoco.MjData, q_seed: np.ndarray, side: int, target_m: np.ndarray, approach: np.ndarray,
    *, settle_toward: np.ndarray | None = None,
) -> tuple[np.ndarray, float, float]:
    """Damped least squares for one arm, with ``settle_toward`` (a rest posture q (14,)) then
    along the arm's self-motion toward that posture: (q of that arm, position error m, axis error).

    Why the second part: the pipeline's IK pulls every posture toward rest within the hold
    (its posture task), so a hold that starts elsewhere on the self-motion spends the
    handover's joint speed on that drift (a folded elbow's joints 1 and 3 turning against
    each other at over 1 rad/s) instead of on the reach. Started where that pull is spent
    (the self-motion's step toward rest below ``_SETTLED_RAD``), the IK's first steps move
    the hands, not the elbow."""
    model, index = scene.model, scene.index
    cols = slice(7 * side, 7 * side + 7)
    dofs = index.arm_dof_adr[cols]
    q = q_seed.copy()
    for _ in range(_MAX_ITERS):
        data.qpos[index.arm_qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        error, jac = _tcp_task(model, data, index.tcp_bodies[side], target_m, approach, dofs)
        toward_rest = np.zeros(7)
        if settle_toward is not None:
            basis = _self_motion(jac)
            toward_rest = basis @ (basis.T @ (settle_toward[cols] - q[cols]))
        on_task = np.linalg.norm(error[:3]) < _POSITION_TOL_M and np.linalg.norm(error[3:]) < _AXIS_TOL
        if on_task and np.linalg.norm(toward_rest) < _SETTLED_RAD:
            break
        step = jac.T @ np.linalg.solve(jac @ jac.T + _DAMPING**2 * np.eye(9), error)
        if on_task:  # along the self-motion in small steps, the task re-solved after each
            step = step + toward_rest * min(1.0, _SELF_MOTION_STEP_RAD / np.linalg.norm(toward_rest))
        q[cols] = np.clip(q[cols] + step, index.arm_lower_rad[cols], index.arm_upper_rad[cols])
    return q[cols], float(np.linalg.norm(error[:3])), float(np.linalg.norm(error[3:]))


def _acceptable(solution: tuple[np.ndarray, float, float]) -> bool:
    """Whether a solved arm holds the object: TCP and axes within the acceptance bounds."""
    _, position_err_m, axis_err = solution
    return position_err_m <= _ACCEPT_POSITION_M and axis_err <= _ACCEPT_AXIS


def holding_posture(scene: Scene, *, grip_width_m: float, center_m: np.ndarray,
                    rest_rad: np.ndarray | None = None) -> np.ndarray:
    """q (14,) with the TCPs ``grip_width_m`` apart along y around ``center_m``, solved from
    and settled toward ``rest_rad`` (the cell IK's rest posture; None: the project's).

    The rest posture mirrors the left arm into the right one, and a mirrored Panda hand
    is turned 90 degrees about its approach axis; so each arm is also tried with
    joint 7 turned by +-90 degrees and the best solution is kept.
    Raises ConfigError when the hold is out of reach (the error names the residual).
    """
    data = mujoco.MjData(scene.model)
    center = np.asarray(center_m, dtype=float)
    offset = np.array([0.0, 0.5 * grip_width_m, 0.0])
    tasks = ((center + offset, np.array([0.0, -1.0, 0.0])), (center - offset, np.array([0.0, 1.0, 0.0])))
    rest = rest_posture() if rest_rad is None else np.array(rest_rad, dtype=float)
    q = rest.copy()
    for side, (target, approach) in enumerate(tasks):
        best: tuple[np.ndarray, float, float] | None = None
        for turn_rad in _J7_SEEDS_RAD:
            seed = q.copy()
            seed[7 * side + 6] += turn_rad
            found = _solve_arm(scene, data, seed, side, target, approach)
            if best is None or found[1] + 0.1 * found[2] < best[1] + 0.1 * best[2]:
                best = found
        assert best is not None
        seed = q.copy()
        seed[7 * side : 7 * side + 7] = best[0]
        settled = _solve_arm(scene, data, seed, side, target, approach, settle_toward=rest)
        if _acceptable(settled):  # else a joint limit cut the swing short of a hold: keep the plain one
            best = settled
        q_arm, position_err_m, axis_err = best
        if not _acceptable(best):
            raise ConfigError(
                f"no holding posture for grip width {grip_width_m:.3f} m at {center.round(3).tolist()}: "
                f"{('left', 'right')[side]} TCP misses by {position_err_m * 1e3:.1f} mm, "
                f"axis error {axis_err:.3f}; move SimConfig.hold_center_m closer"
            )
        q[7 * side : 7 * side + 7] = q_arm
    return q
