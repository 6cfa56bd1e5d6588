"""Packaged model files (MJCF), found through importlib.resources so installed wheels work."""

from __future__ import annotations

from importlib.resources import as_file, files
from pathlib import Path


def asset_path(*parts: str) -> Path:
    """Filesystem path of a packaged asset, e.g. ``asset_path("ar10_mjcf", "scene_sphere.xml")``.

    Raises FileNotFoundError naming the folder's contents when the asset is missing.
    """
    resource = files("hapticsim.assets").joinpath(*parts)
    with as_file(resource) as path:  # a real file for regular (non-zip) installs
        path = Path(path)
    if not path.exists():
        folder = path.parent
        available = sorted(p.name for p in folder.iterdir()) if folder.is_dir() else []
        raise FileNotFoundError(f"asset {'/'.join(parts)!r} not found in {folder}; available: {available}")
    return path
