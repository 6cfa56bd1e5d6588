"""The benchmark framework: protocols of the papers run as grids of trials (see `runner`).

Each system's bench module (e.g. `hapticsim.systems.ar10.bench`, listed in
`hapticsim.registry.SYSTEMS`) exposes a `BENCH` object with `add_arguments(parser)`,
`build(args) -> (trials, trial_fn)` and `summarize(records, args) -> str`. This package
knows no system: it holds the runner, the report helpers, options and figures.
"""
