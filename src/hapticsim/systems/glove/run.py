"""`hapticsim run glove`: one reach of an impaired wearer in the RML glove, metrics as JSON.

The same trial as one assist cell of `hapticsim bench glove` (`bench.run_assist_trial`, the
`GloveAssistLoop` with Eq. 22): ``--mode assisted`` (w = P(predicted grasp), K = 2.5) or
``unassisted`` (w = 0, K = 1, a glove that follows the finger), or either with another
amplification K of u_u (``assisted:K``). ``--save-stream`` writes the reach's stream
(`systems.glove.stream`).
"""

from __future__ import annotations

import argparse
import json

from hapticsim.bench.options import positive_int
from hapticsim.bench.runner import make_trials
from hapticsim.errors import ConfigError
from hapticsim.human.wearer import GLOVE_GRASP_NAMES
from hapticsim.recording import Recorder
from hapticsim.systems.glove.bench import SIGNAL_LABELS, assist_case, check_assist_options, one_blas_thread, \
    run_assist_trial
from hapticsim.systems.glove.figures import plot_reach
from hapticsim.systems.glove.specs import ASSIST_MODES, AssistSpec, parse_trial_spec


class GloveRun:
    help = "one assisted or unassisted glove reach of an impaired wearer (Eq. 22)"

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--mode", default="assisted",
                            help=f"{' | '.join(ASSIST_MODES)}, or mode:K with another gain K (default: assisted)")
        parser.add_argument("--grasp", default="tripod", help=f"{' | '.join(GLOVE_GRASP_NAMES)} (default: tripod)")
        parser.add_argument("--impairment", type=float, default=0.5,
                            help="wearer impairment in [0, 1): active torque x (1 - impairment) (default 0.5)")
        parser.add_argument("--seed", type=int, default=0)
        parser.add_argument("--episode", type=float, default=3.0, help="episode length [s] (default 3)")
        parser.add_argument("--completion-tol", type=float, default=10.0,
                            help="complete once the mean MCP error is within this [deg] (default 10)")
        parser.add_argument("--data-seed", type=int, default=0, help="seed of the predictor's training data (default 0)")
        parser.add_argument("--train-trials", type=positive_int, default=2,
                            help="recordings per object the predictor is trained on (default 2)")
        parser.add_argument("--figure", default=None, metavar="FILE.png",
                            help="save MCP angles vs target, w and the predicted grasp over time")
        parser.add_argument("--save-stream", default=None, metavar="FILE.npz",
                            help="save the reach's stream of frames, applied motor commands and loop signals "
                                 "(replay it with bench glove --backend replay --recording FILE.npz)")

    def run(self, args: argparse.Namespace) -> int:
        spec = parse_trial_spec(args.mode)
        if not isinstance(spec, AssistSpec):
            raise ConfigError(f"unknown --mode {args.mode!r}; valid: {', '.join(ASSIST_MODES)}, mode:K")
        check_assist_options([args.grasp], [args.impairment], args.episode, args.completion_tol)
        case = assist_case(args.grasp, args.impairment, args.episode, args.completion_tol, args.data_seed,
                           args.train_trials)
        trial = make_trials("glove", [str(spec)], [case], [args.seed])[0]
        with one_blas_thread():
            result = run_assist_trial(trial, spec, want_signals=True, stream_out=args.save_stream)
        predicted = GLOVE_GRASP_NAMES[int(result.signals["predicted_grasp"][-1])]
        print(json.dumps({"trial": trial.key, **result.metrics, "final_prediction": predicted}, indent=2))
        if args.save_stream:
            print(f"stream: {args.save_stream}")
        recorder = Recorder(args.rerun, spawn=args.rerun_spawn)
        recorder.send_signals(f"glove/{spec}", result.time_s, result.signals, SIGNAL_LABELS)
        recorder.close()
        if args.figure:
            title = f"{spec}, {args.grasp}, impairment {args.impairment:g}, seed {args.seed}"
            print(f"figure: {plot_reach(result.time_s, result.signals, GLOVE_GRASP_NAMES, title, args.figure)}")
        return 0


RUN = GloveRun()
