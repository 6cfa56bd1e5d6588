"""The installed version of hapticsim, importable without the package root (which registers envs)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("hapticsim")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"
