import os

# Headless rendering: EGL (osmesa crashed on this kind of machine).
os.environ.setdefault("MUJOCO_GL", "egl")

import shutil
import sys
from pathlib import Path


def rerun_cli() -> str | None:
    """The `rerun` CLI of this interpreter's environment (its bin/ may not be on PATH)."""
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else shutil.which("rerun")
