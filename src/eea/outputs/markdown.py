"""Small Markdown formatters shared by the report and the comparison."""

from __future__ import annotations

import math

import numpy as np

from eea.study.stats import mean_sd


def fmt(x: float | None, digits: int = 2) -> str:
    """A number, or n/a for None and NaN."""
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def ratio(a: float, b: float) -> str:
    """A / b to two decimals, n/a where b is 0."""
    return "n/a" if b == 0 else f"{a / b:.2f}"


def p_value(x: float) -> str:
    """A p-value: three decimals, or scientific below 0.001."""
    return "n/a" if math.isnan(x) else (f"{x:.3f}" if x >= 0.001 else f"{x:.1e}")


def pm(x: np.ndarray) -> str:
    """Mean ± sample SD of (runs,) values."""
    m, sd = mean_sd(np.asarray(x, dtype=float)[:, None])
    return f"{m[0]:.2f} ± {sd[0]:.2f}"


def table(head: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])
