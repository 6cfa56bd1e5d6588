"""RML glove model checks: Eq. 21 coupling in simulation, constraint residual, step rate, robustness.

    .venv/bin/python benchmarks/glove_model_checks.py [--resynthesize]

Prints, for each digit, the coupling ratios at 10 MCP angles measured in MuJoCo while the
motors ramp slowly through their ranges, beside the closed-form synthesis
(`hapticsim.systems.glove.linkage_design`); the largest equality residual over that motion; the raw
``mj_step`` rate; and 1e5 steps of random motor commands (NaN and MuJoCo warnings).
``--resynthesize`` also re-runs the optimiser (~3 min) and checks it reproduces `DESIGN_MM`.
"""

from __future__ import annotations

import sys
import time

import mujoco
import numpy as np

from hapticsim.assets import asset_path
from hapticsim.systems.glove import linkage_design as ld

DIGITS = ("thumb", "index", "middle", "ring", "little")


def _q(model, data, joint):
    return float(data.qpos[model.jnt_qposadr[model.joint(joint).id]])


def _residual(data):
    return float(np.abs(data.efc_pos[:data.ne]).max()) if data.ne else 0.0


def coupling_in_sim(duration_s: float = 8.0) -> tuple[dict, float]:
    """Ramp every motor 0 -> top of its ctrlrange over ``duration_s``; log angles at each step."""
    model = mujoco.MjModel.from_xml_path(str(asset_path("rml_glove", "scene.xml")))
    data = mujoco.MjData(model)
    steps = int(duration_s / model.opt.timestep)
    log = {d: [] for d in DIGITS}
    worst = 0.0
    for i in range(steps):
        data.ctrl[:] = min(1.0, i / (0.95 * steps)) * model.actuator_ctrlrange[:, 1]
        mujoco.mj_step(model, data)
        worst = max(worst, _residual(data))
        for d in DIGITS:
            joints = ("mcp", "ip") if d == "thumb" else ("mcp", "pip", "dip")
            log[d].append([np.degrees(_q(model, data, f"{d}_{j}")) for j in joints])
    return {d: np.array(v) for d, v in log.items()}, worst


def print_coupling(log: dict) -> None:
    linkages = ld.design()
    print("Coupling: sim (MuJoCo, slow ramp) vs synthesis (closed form); Eq. 21: "
          f"MCP/PIP = {ld.EQ21_MCP_PIP}, MCP/DIP = {ld.EQ21_MCP_DIP}; thumb MCP/IP = {ld.THUMB_MCP_IP:.3f} (ours)")
    for d in DIGITS:
        arr = log[d]
        top = ld.DESIGN_RANGE_DEG["thumb" if d == "thumb" else "finger"]
        targets = np.linspace(8.0, min(top, arr[:, 0].max()), 10)
        idx = [int(np.argmin(np.abs(arr[:, 0] - t))) for t in targets]
        rows = arr[idx]
        syn = linkages[d].coupled_deg(rows[:, 0])
        print(f"\n{d}")
        if d == "thumb":
            print("   MCP     IP  MCP/IP  synth MCP/IP")
            for r, s in zip(rows, syn["ip"]):
                print(f"{r[0]:6.1f} {r[1]:6.1f} {r[0] / r[1]:7.3f} {r[0] / s:12.3f}")
            dev = np.abs(arr[:, 1] - arr[:, 0] / ld.THUMB_MCP_IP).max()
            print(f"max |IP - MCP/{ld.THUMB_MCP_IP:.3f}| over the ramp: {dev:.2f} deg")
            continue
        print("   MCP    PIP    DIP  MCP/PIP  MCP/DIP | synth MCP/PIP  MCP/DIP")
        for r, sp, sd in zip(rows, syn["pip"], syn["dip"]):
            print(f"{r[0]:6.1f} {r[1]:6.1f} {r[2]:6.1f} {r[0] / r[1]:8.3f} {r[0] / r[2]:8.3f} | "
                  f"{r[0] / sp:13.3f} {r[0] / sd:8.3f}")
        sel = arr[:, 0] <= 80.0
        dp = np.abs(arr[sel, 1] - arr[sel, 0] / ld.EQ21_MCP_PIP).max()
        dd = np.abs(arr[sel, 2] - arr[sel, 0] / ld.EQ21_MCP_DIP).max()
        r_p = rows[:, 0] / rows[:, 1]
        r_d = rows[:, 0] / rows[:, 2]
        print(f"max |PIP - MCP/1.02| {dp:.2f} deg, max |DIP - MCP/1.15| {dd:.2f} deg (MCP 0..80); "
              f"ratio max rel. dev. at the 10 points: MCP/PIP {np.abs(r_p / ld.EQ21_MCP_PIP - 1).max():.1%}, "
              f"MCP/DIP {np.abs(r_d / ld.EQ21_MCP_DIP - 1).max():.1%}")


def step_rate(n: int = 20000) -> float:
    model = mujoco.MjModel.from_xml_path(str(asset_path("rml_glove", "scene.xml")))
    data = mujoco.MjData(model)
    data.ctrl[:] = 0.5 * model.actuator_ctrlrange[:, 1]
    mujoco.mj_step(model, data, nstep=100)
    t = time.perf_counter()
    mujoco.mj_step(model, data, nstep=n)
    return n / (time.perf_counter() - t)


def random_commands(n_steps: int = 100_000, hold: int = 20, seed: int = 0) -> None:
    model = mujoco.MjModel.from_xml_path(str(asset_path("rml_glove", "scene.xml")))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange.T
    worst = 0.0
    nan = False
    for _ in range(n_steps // hold):
        data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data, nstep=hold)
        worst = max(worst, _residual(data))
        nan |= not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel)))
    warn = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
    print(f"\nRandom motor commands: {n_steps} steps ({n_steps * model.opt.timestep:.0f} s sim), new "
          f"uniform command every {hold} steps: NaN {nan}, warnings {warn or 'none'}, "
          f"max equality residual (sampled every {hold} steps) {worst * 1e3:.3f} mm")


def main() -> None:
    if "--resynthesize" in sys.argv:
        t = time.perf_counter()
        fresh = ld.synthesize()
        same = all(fresh[d].bars[k].ground == tuple(g) and fresh[d].bars[k].follower == tuple(f)
                   for d, bars in ld.DESIGN_MM.items() for k, (g, f) in bars.items())
        print(f"re-synthesis ({time.perf_counter() - t:.0f} s) reproduces DESIGN_MM: {same}")
    log, worst = coupling_in_sim()
    print_coupling(log)
    print(f"\nMax equality (connect) residual over the 8 s ramp: {worst * 1e3:.4f} mm")
    print(f"Raw mj_step rate (scene.xml, dt 1 ms, nstep loop in C): {step_rate():.0f} steps/s")
    random_commands()


if __name__ == "__main__":
    main()
