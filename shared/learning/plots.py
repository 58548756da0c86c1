"""PNG plots of evaluation runs (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from shared.learning.model import PHASE_NAMES  # noqa: E402


def plot_run(path: Path, title: str, time_s: NDArray[np.float64], human: NDArray[np.float64],
             hsmm: NDArray[np.float64], baseline: NDArray[np.float64], phase_prob: NDArray[np.float64],
             labels: NDArray[np.int64]) -> Path:
    """Hand x/y/z of human, HSMM and baseline (left solid, right dashed) and HSMM phase
    probabilities over the labelled phases."""
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for axis, ax in enumerate(axes[:3]):
        for traj, colour, name in ((human, "k", "human"), (hsmm, "tab:blue", "HSMM"), (baseline, "tab:orange", "baseline")):
            ax.plot(time_s, traj[:, axis], colour, label=f"{name} left")
            ax.plot(time_s, traj[:, 3 + axis], colour, linestyle="--", label=f"{name} right")
        ax.set_ylabel(f"{'xyz'[axis]} [m]")
    axes[0].legend(ncol=3, fontsize=7)
    axes[0].set_title(title)
    for k in range(phase_prob.shape[1]):
        axes[3].plot(time_s, phase_prob[:, k], label=PHASE_NAMES[k])
    axes[3].plot(time_s, labels / 2.0, "k:", label="label (0/0.5/1)")
    axes[3].set_ylabel("phase prob.")
    axes[3].set_xlabel("time [s]")
    axes[3].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
