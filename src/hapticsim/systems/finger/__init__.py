"""The 2-DoF contact-sensing finger (the exploration paper).

frames (FingerFrame, FingerCommand, FingerStart) -> plant (FingerMujocoPlant, a
`Plant[FingerFrame, FingerCommand]`, with FingerSimTruth apart; truth: MuJoCo's contact
reference) -> task (ExplorationTask: the one control loop of Algorithm 2) -> env
(FingerExplore-v0), protocol (Algorithms 2 and 3 with ExplorationController), specs (the
bench's typed controller specs), bench (`hapticsim bench finger`), run (`hapticsim run
finger`), fidelity (the simulator's own sliding fidelity), stream (the stream codec and
FingerReplayPlant), replay_bench (`bench finger --backend replay`: force laws open loop on
a recorded exploration).
"""
