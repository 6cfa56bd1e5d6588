"""The RML exoskeleton glove (the grasp-prediction paper).

frames (GloveFrame, GloveCommand), plant (GloveMujocoPlant), loop (GloveAssistLoop: predict,
Eq. 22 assist, plant), experiment (the glove recordings of Sec. III-B), env, bench, run,
stream (the stream codec and GloveReplayPlant), replay_bench (`bench glove --backend replay`:
assist modes open loop on a recorded reach).
"""
