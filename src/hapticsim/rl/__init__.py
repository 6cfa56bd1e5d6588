"""Reinforcement-learning baselines: `hapticsim train rl` (stable-baselines3) and the
export of a trained actor to the pickle-free policy files of `controllers.policy`.

Sits between `commands` and `systems` in the layers contract: it makes envs by id
through gymnasium after `hapticsim.registry.register_envs()`, and reads each system's
env constants (action mappings) to write them into the policy metadata.
"""
