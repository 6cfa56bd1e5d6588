import os

# Headless rendering: EGL (osmesa crashed on this kind of machine).
os.environ.setdefault("MUJOCO_GL", "egl")
