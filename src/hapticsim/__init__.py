"""hapticsim: MuJoCo + Gymnasium testbed for force-regulated robotic hands with a human in the loop.

Importing the package registers its environments under the ``hapticsim/`` namespace.
"""

from hapticsim._version import __version__
from hapticsim.assets import asset_path
from hapticsim.registry import register_envs

register_envs()

__all__ = ["__version__", "asset_path", "register_envs"]
