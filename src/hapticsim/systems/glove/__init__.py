"""The RML exoskeleton glove (the grasp-prediction paper): four-bar model, plant, experiment, env, bench."""
