"""Argument types the command line and the bench systems share (argparse `type=` callables)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any, Callable

from hapticsim.errors import ConfigError

__all__ = ["check_output_file", "check_output_folder", "csv_list", "figure_path", "positive_int"]


def positive_int(text: str) -> int:
    """An int >= 1, or an argparse error naming the bad text."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


def csv_list(kind: Callable[[str], Any]) -> Callable[[str], list]:
    """A parser of 'a,b,c' into [kind(a), kind(b), kind(c)]; empty lists and bad items are errors."""

    def parse(text: str) -> list:
        items = [t.strip() for t in text.split(",") if t.strip()]
        if not items:
            raise argparse.ArgumentTypeError("expected a comma-separated list")
        try:
            return [kind(t) for t in items]
        except ValueError:
            raise argparse.ArgumentTypeError(f"bad value in {text!r}") from None

    return parse


def check_output_file(option: str, path: str | Path, must_be_new: bool = False) -> Path:
    """`path` as an output file that can be written now, or a ConfigError naming `option` and it.

    Checked before any work starts: not a folder or device, its folder exists and is
    writable, and an existing file is writable. Nothing is created.
    """
    path = Path(path)
    shown = f"{option} {str(path)!r}"
    if path.exists():
        if path.is_dir():
            raise ConfigError(f"{shown} is a folder; give a file name")
        if not path.is_file():
            raise ConfigError(f"{shown} is not a regular file (a device or a pipe?)")
        if must_be_new:
            raise ConfigError(f"{shown} exists; choose another name")
        if not os.access(path, os.W_OK):
            raise ConfigError(f"{shown} is not writable")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{shown}: folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{shown}: folder {str(parent)!r} is not writable")
    return path


def figure_path(option: str, path: str | Path) -> Path:
    """The file matplotlib will write for `path` (``fig`` -> ``fig.png``), checked as an output.

    A format matplotlib cannot write (``fig.xyz``) is a ConfigError listing those it can.
    """
    path = Path(path)
    if not path.suffix:
        path = path.with_name(path.name + ".png")  # what savefig writes without a suffix
    from matplotlib.backend_bases import FigureCanvasBase  # optional: only runs with a figure

    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix[1:].lower() not in formats:
        raise ConfigError(f"{option} {str(path)!r}: matplotlib cannot write {path.suffix!r} files; "
                          f"valid: {', '.join(sorted(formats))}")
    return check_output_file(option, path)



def check_output_folder(option: str, path: str | Path) -> Path:
    """`path` as a folder outputs can go into (existing, or creatable in a writable folder)."""
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise ConfigError(f"{option} {str(path)!r} exists and is not a folder")
        if not os.access(path, os.W_OK | os.X_OK):
            raise ConfigError(f"{option} {str(path)!r} is not writable")
        return path
    check_output_file(option, path)  # a new folder: its parent must exist and be writable
    return path
