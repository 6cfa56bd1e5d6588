"""Speed (and accuracy) of the exploration paper's algorithm core, measured in one run.

Reports, each as the best of `--repeats` timed batches (the machine is shared):
  * Mamdani FIS of Sec. 3.4 (Eq. 8 exact centroid): one scalar call, per input of a 1000-
    input array, one call with unequal output widths (general path), and scikit-fuzzy's
    Mamdani per call with its agreement over 200 random inputs (universe step 0.001);
  * ICS (Eq. 1): contact-point recovery error on synthetic contacts (exact and with
    torque noise) and time per call, warm-started and cold, for both LM front ends;
  * forward / inverse kinematics (Eq. 2-6) and one exploration controller step (Table 2).

Run: python benchmarks/finger_algorithms_speed.py [--repeats 5] [--no-skfuzzy]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from hapticsim.controllers.exploration import ContactReading, ExplorationController, make_force_law
from hapticsim.controllers.mamdani import INPUT_LABELS, OUTPUT_LABELS, MamdaniFis, MamdaniParams
from hapticsim.sensing.finger_kinematics import forward_kinematics, inverse_kinematics
from hapticsim.sensing.ics import SOLVERS, IntrinsicContactSensor, TipEllipsoid, wrench_from_contact


def per_call_us(fn, calls: int, repeats: int) -> float:
    """Best over repeats of the mean time of `calls` calls [us]."""
    fn()
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - start) / calls)
    return best * 1e6


def skfuzzy_sim(params: MamdaniParams, step: float = 0.001):
    import skfuzzy as fuzz
    import skfuzzy.control as ctrl

    def universe(lo, hi, h):
        return np.linspace(lo, hi, round((hi - lo) / h) + 1)

    e = ctrl.Antecedent(universe(*params.error_range_n, step), "e")
    r = ctrl.Antecedent(universe(*params.rate_range_n_per_s, 10 * step), "r")
    k = ctrl.Consequent(universe(*params.output_range, step), "k", defuzzify_method="centroid")
    for label, c, s in zip(INPUT_LABELS, params.error_centres_n, params.error_sigmas_n):
        e[label] = fuzz.gaussmf(e.universe, c, s)
    for label, c, s in zip(INPUT_LABELS, params.rate_centres_n_per_s, params.rate_sigmas_n_per_s):
        r[label] = fuzz.gaussmf(r.universe, c, s)
    for label, c, s in zip(OUTPUT_LABELS, params.output_centres, params.output_sigmas):
        k[label] = fuzz.gaussmf(k.universe, c, s)
    rules = [
        ctrl.Rule(e[INPUT_LABELS[i]] & r[INPUT_LABELS[j]], k[params.rules[i][j]])
        for i in range(3)
        for j in range(3)
    ]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)

    def call(error, rate):
        sim.input["e"] = error
        sim.input["r"] = rate
        sim.compute()
        return float(sim.output["k"])

    return call


def bench_mamdani(repeats: int, with_skfuzzy: bool) -> None:
    import warnings

    fis = MamdaniFis()
    rng = np.random.default_rng(0)
    errors, rates = rng.uniform(-0.5, 0.5, 1000), rng.uniform(-10, 10, 1000)
    scalar = per_call_us(lambda: fis(0.13, -2.7), 2000, repeats)
    batch = per_call_us(lambda: fis(errors, rates), 3, repeats) / errors.size
    general = MamdaniFis(MamdaniParams(output_sigmas=(0.10, 0.15, 0.12, 0.08, 0.20, 0.11, 0.13)))
    general_us = per_call_us(lambda: general(0.13, -2.7), 200, repeats)
    print("Mamdani FIS (Sec. 3.4, exact Eq. 8 centroid)")
    print(f"  scalar call, equal widths         {scalar:9.1f} us")
    print(f"  per input, 1000-input array       {batch:9.1f} us")
    print(f"  scalar call, unequal widths       {general_us:9.1f} us  (general breakpoint path)")
    if not with_skfuzzy:
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        ref = skfuzzy_sim(fis.params)
        sk_us = per_call_us(lambda: ref(0.13, -2.7), 10, min(repeats, 3))
        e200, r200 = rng.uniform(-0.5, 0.5, 200), rng.uniform(-10, 10, 200)
        diff = np.abs(fis(e200, r200) - np.array([ref(e, r) for e, r in zip(e200, r200)]))
    print(f"  scikit-fuzzy call (step 0.001)    {sk_us:9.1f} us  ({sk_us / scalar:.0f}x ours)")
    print(f"  |K - K_skfuzzy| over 200 inputs   max {diff.max():.2e}, mean {diff.mean():.2e}")


def _contact(rng, tip, noise_n_m: float):
    p = tip.point_at(rng.normal(size=3))
    n = tip.normal(p)
    t = rng.normal(size=3)
    t -= t.dot(n) * n
    t /= np.linalg.norm(t)
    fn = rng.uniform(0.2, 1.0)
    force, torque = wrench_from_contact(
        tip, p, -fn * n + rng.uniform(0, 0.8) * fn * t, rng.uniform(-0.3, 0.3)
    )
    return p, force, torque + rng.normal(0.0, noise_n_m, 3)


def bench_ics(repeats: int) -> None:
    tip = TipEllipsoid()
    print("ICS (Eq. 1, LM), tip 15/15/9.5 mm, centre offset", tip.centre_mm, "mm")
    for noise in (0.0, 5e-6, 1e-5):
        rng = np.random.default_rng(1)
        sensor = IntrinsicContactSensor(tip)
        err = []
        for _ in range(500):
            p, force, torque = _contact(rng, tip, noise)
            err.append(np.linalg.norm(sensor.estimate(force, torque).point_mm - p))
        err = np.array(err)
        print(
            f"  torque noise SD {noise:7.0e} N m: error mean {err.mean():.2e} mm, "
            f"max {err.max():.2e} mm (500 contacts, |f| 0.2-1 N, mu <= 0.8)"
        )
    # a contact sliding 0.05 rad per period over the tip's bottom, as in exploration
    frames = []
    for a in np.linspace(-0.5, 0.5, 21):
        p = tip.point_at(np.array([0.0, math.sin(a), math.cos(a)]))
        n = tip.normal(p)
        frames.append(wrench_from_contact(tip, p, -0.6 * n + 0.3 * np.cross(n, [1, 0, 0]), 0.05))
    for solver in SOLVERS:
        sensor = IntrinsicContactSensor(tip, solver=solver)
        state = {"i": 0}

        def warm():
            state["i"] = (state["i"] + 1) % len(frames)
            sensor.estimate(*frames[state["i"]])

        def cold():
            sensor.reset()
            sensor.estimate(*frames[7])

        print(
            f"  {solver:13s} warm-started {per_call_us(warm, 200, repeats):7.1f} us/call, "
            f"cold {per_call_us(cold, 200, repeats):7.1f} us/call"
        )


def bench_kinematics_and_step(repeats: int) -> None:
    theta, contact = np.array([-0.6, -0.9]), np.array([3.0, 9.0])
    p = forward_kinematics(theta, contact)
    print("Kinematics (Eq. 2-6) and one controller period (Table 2)")
    fk_us = per_call_us(lambda: forward_kinematics(theta, contact), 2000, repeats)
    ik_us = per_call_us(lambda: inverse_kinematics(p, contact, near_rad=theta), 2000, repeats)
    print(f"  forward kinematics                {fk_us:9.1f} us")
    print(f"  inverse kinematics (analytic)     {ik_us:9.1f} us")
    for law in ("fuzzy", "pid"):
        ctl = ExplorationController(force_law=make_force_law(law))
        t = {"n": 0}

        def step():
            t["n"] += 1
            ctl(ContactReading(0.55, 0.2, -1.4, p, t["n"] * 0.01))

        print(f"  controller step ({law:5s})           {per_call_us(step, 2000, repeats):9.1f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-skfuzzy", action="store_true", help="skip the scikit-fuzzy reference")
    args = parser.parse_args()
    bench_mamdani(args.repeats, not args.no_skfuzzy)
    bench_ics(args.repeats)
    bench_kinematics_and_step(args.repeats)


if __name__ == "__main__":
    main()
