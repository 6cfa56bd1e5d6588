"""Argument types the command line and the bench systems share (argparse `type=` callables)."""

from __future__ import annotations

import argparse
from typing import Any, Callable

__all__ = ["csv_list", "positive_int"]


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
