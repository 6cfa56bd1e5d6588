"""The 2-DoF contact-sensing finger (the exploration paper): frames, plant, ICS truth, env, bench."""
