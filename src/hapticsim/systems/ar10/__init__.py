"""The AR10 hand in tripod grasps (the AR10 paper).

frames (SensorFrame, HandCommand), plant (Ar10Plant protocol, Ar10MujocoPlant and its
Ar10SimTruth), task (the closed loop of Fig. 1 and the protocol of Sec. V-A), stream
(the stream codec, Ar10ReplayPlant), env, bench, run.
"""
