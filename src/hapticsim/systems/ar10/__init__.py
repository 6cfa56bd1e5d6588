"""The AR10 hand in tripod grasps (the AR10 paper): frames, MuJoCo plant, task, env, bench."""
