"""The demo's PNG report: hands, their speed, grip width and phase belief over the whole run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shared.contract import PHASES, HandoverEnd, HandoverStart, HandsPlan, ReceiverHands, RobotState
from shared.monitoring.monitor import Trace


def _speeds_mps(samples: list, position, breaks_s: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Speed between successive samples by their own stamps: (sample index, m/s). Pairs
    that straddle a handover start are left out: there the cell resets, nothing moves."""
    if len(samples) < 2:
        return np.arange(0), np.zeros(0)
    stamps = np.array([s.message.stamp for s in samples])
    received = np.array([s.received_s for s in samples])
    positions = np.array([position(s.message) for s in samples], dtype=float)
    dt_s = np.diff(stamps)
    keep = dt_s > 0
    for break_s in breaks_s:
        keep &= ~((received[:-1] <= break_s) & (received[1:] > break_s))
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=1)[keep] / dt_s[keep]
    return np.flatnonzero(keep) + 1, speed


def write_report(trace: Trace, path: Path, *, title: str) -> Path | None:
    """Five stacked panels sharing the time axis; None when nothing was recorded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    states, receivers, plans = trace.of(RobotState), trace.of(ReceiverHands), trace.of(HandsPlan)
    if not states:
        return None
    t0 = states[0].received_s
    figure, axes = plt.subplots(5, 1, figsize=(11, 13), sharex=True)
    state_t = np.array([s.received_s - t0 for s in states])
    receiver_t = np.array([s.received_s - t0 for s in receivers])
    for axis_index, (axis, label) in enumerate(zip(axes[:2], ("x [m] (toward the receiver)", "z [m] (height)"))):
        coordinate = 0 if axis_index == 0 else 2
        for side, style in (("left", "-"), ("right", "--")):
            axis.plot(state_t, [getattr(s.message.hands, side)[coordinate] for s in states], style,
                      color="tab:blue", label=f"robot {side}")
            if receivers:
                axis.plot(receiver_t, [getattr(s.message, side)[coordinate] for s in receivers], style,
                          color="tab:orange", label=f"receiver {side}")
        axis.set_ylabel(label)
    axes[0].legend(loc="upper right", ncol=4, fontsize=8)
    starts_s = [e.received_s for e in trace.of(HandoverStart)]
    for samples, sample_t, hands, colour, who in (
        (states, state_t, lambda m, side: getattr(m.hands, side), "tab:blue", "robot"),
        (receivers, receiver_t, lambda m, side: getattr(m, side), "tab:orange", "receiver"),
    ):
        for side, style in (("left", "-"), ("right", "--")):
            index, speed = _speeds_mps(samples, lambda m, side=side: hands(m, side), starts_s)
            axes[2].plot(sample_t[index], speed, style, color=colour, label=f"{who} {side}")
    axes[2].set_ylabel("hand speed [m/s]")
    axes[2].legend(loc="upper right", ncol=4, fontsize=8)
    widths = [np.linalg.norm(np.subtract(s.message.hands.left, s.message.hands.right)) for s in states]
    axes[3].plot(state_t, widths, color="tab:green")
    axes[3].set_ylabel("grip width [m]\n(robot TCP distance)")
    if plans:
        plan_t = [s.received_s - t0 for s in plans]
        for index, phase in enumerate(PHASES):
            axes[4].plot(plan_t, [s.message.phase[index] for s in plans], label=phase)
        axes[4].legend(loc="upper right", ncol=3, fontsize=8)
    axes[4].set_ylabel("phase probability")
    axes[4].set_xlabel("time [s]")
    marks = [(s.received_s, "grey") for s in trace.of(HandoverStart)] + [
        (s.received_s, "tab:green" if s.message.detail.succeeded else "tab:red") for s in trace.of(HandoverEnd)]
    for received_s, colour in marks:
        for axis in axes:
            axis.axvline(received_s - t0, color=colour, linestyle=":", linewidth=1)
    axes[0].set_title(title)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return path
