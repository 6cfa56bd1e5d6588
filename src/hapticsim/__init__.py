"""hapticsim: MuJoCo + Gymnasium testbed for force-regulated robotic hands with a human in the loop.

Importing the package registers its environments under the ``hapticsim/`` namespace.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hapticsim")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"

from hapticsim.assets import asset_path  # noqa: E402
from hapticsim.registry import register_envs  # noqa: E402

register_envs()

__all__ = ["__version__", "asset_path", "register_envs"]
