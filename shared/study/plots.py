"""Box plots of the Godspeed scale scores: one panel per scale, one box per condition."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shared.study.godspeed import SCALE_MAX, SCALE_MIN, SCALES, Answers


def plot_scales(answers: Answers, conditions: Sequence[str], path: Path) -> Path:
    """Write ``path`` (PNG): the scores of every scale per condition, boxes at the quartiles
    (the same linear-interpolation quartiles the report gives), each participant a dot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, len(SCALES), figsize=(3.0 * len(SCALES), 3.6), sharey=True)
    seen = np.array(answers.conditions)
    for axis, scale in zip(axes, SCALES):
        scores = answers.scores(scale)
        groups = [scores[seen == c] for c in conditions]
        axis.boxplot(groups, tick_labels=list(conditions), widths=0.5)
        for position, group in enumerate(groups, start=1):
            jitter = np.linspace(-0.08, 0.08, group.size) if group.size > 1 else np.zeros(group.size)
            axis.plot(position + jitter, group, "o", markersize=3, alpha=0.6)
        axis.set_title(scale)
        axis.set_ylim(SCALE_MIN - 0.2, SCALE_MAX + 0.2)
        axis.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel(f"scale score ({SCALE_MIN}-{SCALE_MAX})")
    figure.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return path
