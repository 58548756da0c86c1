"""The demo's PNG report: hands, grip width and phase belief over the whole run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shared.contract import PHASES, Event, HandsPlan, ReceiverHands, RobotState
from shared.demo.monitor import Trace


def write_report(trace: Trace, path: Path, *, title: str) -> Path | None:
    """Four stacked panels sharing the time axis; None when nothing was recorded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    states, receivers, plans = trace.of(RobotState), trace.of(ReceiverHands), trace.of(HandsPlan)
    if not states:
        return None
    t0 = states[0].received_s
    figure, axes = plt.subplots(4, 1, figsize=(11, 11), sharex=True)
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
    widths = [np.linalg.norm(np.subtract(s.message.hands.left, s.message.hands.right)) for s in states]
    axes[2].plot(state_t, widths, color="tab:green")
    axes[2].set_ylabel("grip width [m]\n(robot TCP distance)")
    if plans:
        plan_t = [s.received_s - t0 for s in plans]
        for index, phase in enumerate(PHASES):
            axes[3].plot(plan_t, [s.message.phase[index] for s in plans], label=phase)
        axes[3].legend(loc="upper right", ncol=3, fontsize=8)
    axes[3].set_ylabel("phase probability")
    axes[3].set_xlabel("time [s]")
    for seen in trace.of(Event):
        detail = seen.message.detail or {}
        colour = "grey" if seen.message.kind == "handover_start" else (
            "tab:green" if detail.get("succeeded") else "tab:red")
        for axis in axes:
            axis.axvline(seen.received_s - t0, color=colour, linestyle=":", linewidth=1)
    axes[0].set_title(title)
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return path
