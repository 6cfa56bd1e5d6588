"""Figures people would rather look at than read: force tracking like Figs. 11-13 of the AR10 paper;
confusion matrices (Figs. 4, 11) and accuracy against motion completed (Fig. 6) of the grasp-prediction paper."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np


def plot_tracking(panels: Sequence[dict], path: str | Path, band_n: float = 0.03) -> Path:
    """One column per trial: |f_T| vs F_ref with the +-band (top) and sigma_input (bottom).

    Each panel is a dict with keys title, time_s, force_ref_n, thumb_n, sigma_input.
    """
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, len(panels), figsize=(4.2 * len(panels), 5.0), sharex=True,
                             squeeze=False, gridspec_kw={"height_ratios": [2, 1]})
    for column, panel in enumerate(panels):
        t = np.asarray(panel["time_s"])
        ref = np.asarray(panel["force_ref_n"])
        top, bottom = axes[0, column], axes[1, column]
        top.fill_between(t, ref - band_n, ref + band_n, color="tab:green", alpha=0.2, label=f"±{band_n} N")
        top.plot(t, ref, "k--", lw=1, label="F_ref")
        top.plot(t, panel["thumb_n"], color="tab:blue", lw=1, label="|f_T|")
        top.set_title(panel["title"], fontsize=9)
        top.set_ylabel("force [N]")
        top.grid(alpha=0.3)
        bottom.plot(t, panel["sigma_input"], color="tab:orange", lw=0.8)
        bottom.axhspan(-0.1, 0.1, color="grey", alpha=0.15)
        bottom.set_ylabel("sigma_input")
        bottom.set_xlabel("time [s]")
        bottom.set_ylim(-0.55, 0.55)
        bottom.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _pyplot():
    """pyplot on the file-only Agg backend, imported on first use: matplotlib costs about
    0.3 s to import and only runs that write figures need it (a start-up cost)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_confusions(panels: Sequence[dict], path: str | Path) -> Path:
    """Confusion matrices side by side, like Fig. 4 and Fig. 11 of the grasp-prediction paper.

    Each panel is a dict with ``title``, ``matrix`` (C, C; row = true, column = predicted),
    ``labels`` (C tick labels), optional ``cells`` (C x C strings written in the cells) and
    ``colorbar`` (its label).
    """
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    size = max(4.5, 0.22 * max(len(p["labels"]) for p in panels))
    fig, axes = plt.subplots(1, len(panels), figsize=(size * len(panels) + 1.0, size), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        matrix = np.asarray(panel["matrix"], dtype=float)
        image = ax.imshow(matrix, cmap="Blues", vmin=0.0, vmax=max(float(np.nanmax(matrix)), 1e-9))
        n = len(panel["labels"])
        small = n > 10
        ax.set_xticks(range(n), panel["labels"], fontsize=6 if small else 9, rotation=90 if small else 0)
        ax.set_yticks(range(n), panel["labels"], fontsize=6 if small else 9)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        ax.set_title(panel["title"], fontsize=9)
        cells = panel.get("cells")
        if cells is not None:
            top = float(np.nanmax(matrix)) or 1.0
            for i in range(n):
                for j in range(n):
                    ax.text(j, i, cells[i][j], ha="center", va="center", fontsize=7,
                            color="white" if matrix[i, j] > 0.6 * top else "black")
        fig.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label=panel.get("colorbar", ""))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_accuracy_vs_motion(series: Sequence[dict], path: str | Path, title: str = "") -> Path:
    """Accuracy against the percentage of motion completed, mean line and +-SD band (Fig. 6 of
    the grasp-prediction paper). Each series: ``label``, ``percent``, ``mean``, ``sd`` (arrays)."""
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for s in series:
        x, m, sd = (np.asarray(s[k], dtype=float) for k in ("percent", "mean", "sd"))
        line, = ax.plot(x, m, "--", lw=1.5, label=s["label"])
        ax.fill_between(x, m - sd, m + sd, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("motion completed [%]")
    ax.set_ylabel("accuracy [%]")
    ax.set_ylim(0, 105)
    ax.set_xlim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
