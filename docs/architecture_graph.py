"""Draw eea's layers from its import graph: docs/architecture.png.

    python docs/architecture_graph.py            # writes docs/architecture.png

Each box is a layer (a subpackage of ``eea``, lowest at the bottom) with its modules; each
arrow is "imports", labelled with the number of module-to-module imports behind it (every
import, those inside functions included, as grimp finds them). An arrow pointing up would be
an upward import: tests/test_architecture.py refuses those.
"""

from __future__ import annotations

import sys
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

LAYERS = ("cli", "outputs", "study", "runs", "cycle", "config", "search", "rollout", "robot")
BASE = ("errors", "version")


def layer_of(module: str) -> str | None:
    """The layer a module of eea belongs to (None for the facade and __main__)."""
    parts = module.split(".")
    if len(parts) < 2:
        return None
    return parts[1] if parts[1] in LAYERS or parts[1] in BASE else None


def edges(graph: grimp.ImportGraph) -> dict[tuple[str, str], int]:
    """(importer layer, imported layer) -> number of direct module imports."""
    counts: dict[tuple[str, str], int] = {}
    for module in graph.modules:
        a = layer_of(module)
        if a is None:
            continue
        for imported in graph.find_modules_directly_imported_by(module):
            b = layer_of(imported)
            if b is not None and b != a:
                key = (a, "base" if b in BASE else b)
                counts[key] = counts.get(key, 0) + 1
    return counts


def modules(graph: grimp.ImportGraph, layer: str) -> list[str]:
    """The modules of a layer, without the package prefix."""
    prefix = f"eea.{layer}."
    return sorted(m[len(prefix) :] for m in graph.modules if m.startswith(prefix))


def draw(out: Path) -> None:
    """Draw the layer picture into ``out`` (PNG)."""
    graph = grimp.build_graph("eea")
    rows = [*LAYERS, "base"]
    n = len(rows)
    fig, ax = plt.subplots(figsize=(11, 13))
    ax.set_xlim(0, 10)
    ax.set_ylim(-0.5, n * 1.3)
    ax.axis("off")
    y = {name: (n - 1 - i) * 1.3 for i, name in enumerate(rows)}
    for name in rows:
        mods = list(BASE) if name == "base" else modules(graph, name)
        box = FancyBboxPatch(
            (2.6, y[name]), 7.0, 0.9, boxstyle="round,pad=0.02", fc="#eef3fb", ec="#34568b"
        )
        ax.add_patch(box)
        title = "errors, version" if name == "base" else f"eea.{name}"
        ax.text(2.75, y[name] + 0.62, title, fontsize=11, weight="bold", color="#1f3763")
        text = ", ".join(mods)
        lines, line = [], ""
        for word in text.split(" "):
            if len(line) + len(word) > 78:
                lines.append(line)
                line = ""
            line += word + " "
        lines.append(line)
        ax.text(2.75, y[name] + 0.15, "\n".join(lines[:2]), fontsize=7.5, color="#333333")
    counts = edges(graph)
    for (a, b), k in sorted(counts.items(), key=lambda e: (rows.index(e[0][0]), e[0][1])):
        ia, ib = rows.index(a), rows.index(b)
        up = ib < ia
        span = abs(ib - ia)
        start = (2.6, y[a] + 0.45)
        end = (2.6, y[b] + 0.45)
        arrow = FancyArrowPatch(
            start,
            end,
            connectionstyle=f"arc3,rad={0.08 + 0.05 * span}",
            arrowstyle="-|>",
            mutation_scale=9,
            lw=0.6 + 0.15 * min(k, 10),
            color="red" if up else "#7a7a7a",
            alpha=0.8,
        )
        ax.add_patch(arrow)
    ax.text(
        0.1,
        n * 1.3 - 0.6,
        "eea's layers (top imports down)\narrows: imports between layers,\nwidth: how many",
        fontsize=10,
        va="top",
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    target = (
        Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("architecture.png")
    )
    draw(target)
    print(f"written to {target}")
