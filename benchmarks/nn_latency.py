"""Per-call latency of the NN force controller of Sec. IV of the AR10 paper.

One call = one control period for three fingers: X = [F_ref, f_T, f_I, f_M] in, the
clipped gains K_T, K_I, K_M out, with the input and output standardisation included.
Compared: `NnForceController` (numpy, preallocated), the same network as a torch
module under `torch.no_grad()`, and the torch module with autograd on (what a naive
controller that calls the training model would pay). The fuzzy controller is listed
for reference. Best of `--repeats` runs of `--calls` calls each, in microseconds; the
machine is shared, so compare the rows of one run, not runs.

Run: python benchmarks/nn_latency.py [--model FILE.npz] [--calls 5000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from hapticsim.controllers import FuzzyController, NnForceController, NnModel
from hapticsim.controllers.nn import default_model_path


def best_per_call_us(fn, calls: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, time.perf_counter() - start)
    return best / calls * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=None, help="model file (default: the packaged one)")
    parser.add_argument("--calls", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    model = NnModel.load(args.model or default_model_path())
    controller = NnForceController(model, 0.02)
    reference = np.full(3, 1.0)
    force = np.array([0.95, 0.48, 0.47])

    net = model.to_torch(torch.float32)
    tensors = {name: torch.tensor(np.array(getattr(model, name)), dtype=torch.float32)
               for name in ("x_mean", "x_scale", "y_mean", "y_scale", "gain_min", "gain_max")}

    def torch_call() -> np.ndarray:
        x = torch.tensor([reference[0], *force], dtype=torch.float32)
        y = net((x - tensors["x_mean"]) / tensors["x_scale"]) * tensors["y_scale"] + tensors["y_mean"]
        return torch.clamp(y, tensors["gain_min"], tensors["gain_max"]).detach().numpy()

    def torch_no_grad() -> np.ndarray:
        with torch.no_grad():
            return torch_call()

    fuzzy = FuzzyController(dt_s=0.02)
    rows = [
        ("NnForceController (numpy, preallocated)", lambda: controller(reference, force)),
        ("torch forward, no_grad", torch_no_grad),
        ("torch forward, autograd on", torch_call),
        ("FuzzyController (reference)", lambda: fuzzy(reference, force)),
    ]
    np.testing.assert_allclose(controller(reference, force), torch_no_grad(), atol=1e-5)
    results = [(label, best_per_call_us(fn, args.calls, args.repeats)) for label, fn in rows]
    base = results[0][1]
    print(f"NN controller latency, one 3-finger call (best of {args.repeats} x {args.calls} calls; "
          f"torch {torch.__version__}, {torch.get_num_threads()} threads)\n")
    print("| implementation | per call [us] | vs numpy |")
    print("|---|---:|---:|")
    for label, us in results:
        print(f"| {label} | {us:.1f} | {us / base:.1f}x |")


if __name__ == "__main__":
    main()
