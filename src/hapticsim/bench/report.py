"""Summary tables: aggregate result records and print ours beside the paper's figure."""

from __future__ import annotations

from collections import defaultdict
from typing import Any, Callable, Iterable, Sequence

import numpy as np


def group(records: Iterable[dict[str, Any]], by: Callable[[dict], Any]) -> dict[Any, list[dict]]:
    """Records with status ok, grouped by `by(record)`, in first-seen order."""
    groups: dict[Any, list[dict]] = defaultdict(list)
    for record in records:
        if record.get("status") == "ok":
            groups[by(record)].append(record)
    return dict(groups)


def metric_values(records: Sequence[dict], metric: str) -> np.ndarray:
    """The finite values of one metric across records."""
    values = np.array([r["metrics"].get(metric, np.nan) for r in records], dtype=float)
    return values[np.isfinite(values)]


def mean_sd(values: np.ndarray, digits: int = 4) -> str:
    """'mean ± SD (n)' or '-' when there are no values."""
    if values.size == 0:
        return "-"
    if values.size == 1:
        return f"{values[0]:.{digits}f} (n=1)"
    return f"{values.mean():.{digits}f} ± {values.std(ddof=1):.{digits}f} (n={values.size})"


def format_table(header: Sequence[str], rows: Sequence[Sequence[Any]], title: str = "") -> str:
    """A plain-text table with aligned columns (GitHub-markdown compatible)."""
    cells = [[str(c) for c in header]] + [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(header))]
    lines = []
    if title:
        lines.append(title)
    fmt = lambda row: "| " + " | ".join(c.ljust(w) for c, w in zip(row, widths)) + " |"
    lines.append(fmt(cells[0]))
    lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    lines.extend(fmt(row) for row in cells[1:])
    return "\n".join(lines)
