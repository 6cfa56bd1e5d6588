"""The figure of one glove reach (`hapticsim run glove --figure`): MCP angles against the
wearer's target per digit, and the Eq. 22 authority w with the predicted grasp over time."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hapticsim.systems.glove.frames import GLOVE_DIGITS


def plot_reach(time_s: np.ndarray, signals: dict[str, np.ndarray], grasps: Sequence[str], title: str,
               path: str | Path) -> Path:
    """Top: per digit the potentiometer MCP angle, the true one (when ``signals`` has
    ``mcp_deg``) and the target [deg]; bottom: w and the predicted grasp (index into ``grasps``)."""
    # pyplot is imported here, not at module level: it costs ~0.7 s of start-up (measured),
    # paid only when a figure is asked for.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for d, digit in enumerate(GLOVE_DIGITS):
        c = colors[d % len(colors)]
        top.plot(time_s, signals["mcp_pot_deg"][:, d], color=c, lw=0.6, alpha=0.5)
        if "mcp_deg" in signals:
            top.plot(time_s, signals["mcp_deg"][:, d], color=c, lw=1.4, label=digit)
        top.plot(time_s, signals["target_deg"][:, d], color=c, ls="--", lw=1.0)
    top.set_ylabel("MCP [deg]  (thin: potentiometer, dashed: target)")
    top.set_title(title, fontsize=9)
    top.legend(fontsize=7, loc="upper left")
    top.grid(alpha=0.3)
    bottom.plot(time_s, signals["w"], color="k", lw=1.2, label="w (Eq. 22)")
    bottom.set_ylim(-0.05, 1.05)
    bottom.set_ylabel("w")
    bottom.set_xlabel("time [s]")
    bottom.grid(alpha=0.3)
    right = bottom.twinx()
    right.step(time_s, signals["predicted_grasp"], where="post", color="tab:red", lw=1.0)
    right.set_yticks(range(len(grasps)), list(grasps), fontsize=7)
    right.set_ylim(-0.5, len(grasps) - 0.5)
    right.set_ylabel("predicted grasp", color="tab:red")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
