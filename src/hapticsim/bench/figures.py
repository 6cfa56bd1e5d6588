"""Figures people would rather look at than read: force tracking like Figs. 11-13 of the AR10 paper."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np


def plot_tracking(panels: Sequence[dict], path: str | Path, band_n: float = 0.03) -> Path:
    """One column per trial: |f_T| vs F_ref with the +-band (top) and sigma_input (bottom).

    Each panel is a dict with keys title, time_s, force_ref_n, thumb_n, sigma_input.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
