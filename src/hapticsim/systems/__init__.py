"""One package per testbed: frames, plants, task, control loop, env, bench (see registry)."""
