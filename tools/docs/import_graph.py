"""Draw the package's import graph by layer and check that every import points down.

The layers are read from the ``layers`` contract in ``pyproject.toml`` (the one
``lint-imports`` enforces); the graph comes from grimp, the import-linter's own graph
builder, so the figure shows exactly what the linter checked. Each box is a top-level module
or sub-package of ``rollover``; an arrow goes from the importer to the imported module.

    python tools/docs/import_graph.py                 # writes docs/figures/import_graph.png
    python tools/docs/import_graph.py --out graph.png
    python tools/docs/import_graph.py --check         # the checks only, no figure (.ci/run)

Exits 1 when an import points up or sideways between independent modules, when two
modules import each other through any chain (a cycle), function-local imports included, or
when a top-level module is in no layer; 0 otherwise.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path
from typing import NamedTuple

import grimp

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = "rollover"


def layers() -> tuple[list[list[str]], list[bool]]:
    """The contract's layers, highest first, each a list of module tails, and whether the
    modules of each layer are independent (``|``: they may not import each other) or not (``:``)."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    contract = next(c for c in config["contracts"] if c["type"] == "layers")
    rows = [[m.strip() for m in layer.replace(":", "|").split("|")] for layer in contract["layers"]]
    rows.append(list(contract.get("exhaustive_ignores", [])))  # data packages: below everything
    return rows, [":" not in layer for layer in contract["layers"]] + [True]


def module_graph() -> dict[str, set[str]]:
    """Imports between every module of the package (the package's own ``__init__`` left out:
    it re-exports from every layer by design)."""
    graph = grimp.build_graph(PACKAGE)
    return {
        m: {i for i in graph.find_modules_directly_imported_by(m) if i != PACKAGE}
        for m in graph.modules
        if m != PACKAGE
    }


def collapsed_graph() -> dict[str, set[str]]:
    """Imports between the package's top-level modules (sub-packages collapsed)."""
    graph = grimp.build_graph(PACKAGE)
    top = lambda m: m.split(".")[1] if m.count(".") else None  # noqa: E731
    edges: dict[str, set[str]] = {}
    for module in graph.modules:
        src = top(module)
        if src is None:
            continue
        edges.setdefault(src, set())
        for imported in graph.find_modules_directly_imported_by(module):
            dst = top(imported)
            if dst is not None and dst != src:
                edges[src].add(dst)
    return edges


def strongly_connected(edges: dict[str, set[str]]) -> list[set[str]]:
    """The graph's strongly connected components (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[set[str]] = []
    nodes = sorted(set(edges) | {b for targets in edges.values() for b in targets})
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(sorted(edges.get(root, ()))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    parent = work[-1][0]
                    low[parent] = min(low[parent], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.add(member)
                        if member == node:
                            break
                    components.append(component)
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(edges.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return components


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Every elementary cycle, each once, starting at its smallest module.

    A cycle lies inside one strongly connected component, so the depth-first search runs
    only inside the components with more than one module (or a self-import): on a graph
    without cycles that is none, and the check stays instant however many paths the graph
    has (a search over the whole graph enumerates every path and took minutes).
    """
    found: list[list[str]] = []
    for component in strongly_connected(edges):
        inner = {a: edges.get(a, set()) & component for a in component}
        if len(component) == 1 and not any(a in inner[a] for a in component):
            continue
        for start in sorted(component):
            stack = [(start, [start])]
            while stack:
                node, path = stack.pop()
                for nxt in sorted(inner[node]):
                    if nxt == start:
                        found.append(path)
                    elif nxt not in path and nxt > start:
                        stack.append((nxt, [*path, nxt]))
    return sorted(found)


def draw(
    rows: list[list[str]],
    edges: dict[str, set[str]],
    bad: list[tuple[str, str]],
    found: list[list[str]],
    out: str,
) -> None:
    """The figure: one row of boxes a layer, grey arrows down, red ones up or sideways."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pos = {}
    for i, row in enumerate(rows):
        for j, m in enumerate(row):
            pos[m] = ((j + 1) / (len(row) + 1), -i)
    fig, ax = plt.subplots(figsize=(11, 0.75 * len(rows) + 1))
    for a, targets in edges.items():
        for b in targets:
            if a in pos and b in pos:
                colour = "tab:red" if (a, b) in bad else "0.75"
                ax.annotate(
                    "",
                    xy=pos[b],
                    xytext=pos[a],
                    arrowprops={
                        "arrowstyle": "-|>",
                        "color": colour,
                        "lw": 0.6,
                        "shrinkA": 9,
                        "shrinkB": 9,
                        "connectionstyle": "arc3,rad=0.06",
                    },
                )
    for m, (x, y) in pos.items():
        ax.text(
            x,
            y,
            m,
            ha="center",
            va="center",
            fontsize=8,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.3"},
        )
    for i in range(len(rows)):
        ax.text(-0.02, -i, f"layer {len(rows) - i}", ha="right", va="center", fontsize=7, color="0.4")
    ax.set_xlim(-0.12, 1.02)
    ax.set_ylim(-len(rows) + 0.4, 0.6)
    ax.axis("off")
    ax.set_title(
        f"rollover: imports between modules by layer (grimp); {len(bad)} upward, {len(found)} cycles"
    )
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130, bbox_inches="tight")


class Report(NamedTuple):
    """What the checks found: the layers (highest first, the data packages last), the imports
    between top-level modules, those that point up or sideways, the cycles between modules and
    the top-level modules in no layer."""

    rows: list[list[str]]
    edges: dict[str, set[str]]
    bad: list[tuple[str, str]]
    cycles: list[list[str]]
    missing: list[str]


def check() -> Report:
    """Read the layers and grimp's graph and run every check."""
    rows, independent = layers()
    level = {m: i for i, row in enumerate(rows) for m in row}
    edges = collapsed_graph()
    missing = sorted(set(edges) - set(level))

    def points_down(a: str, b: str) -> bool:
        return level[b] > level[a] or (level[b] == level[a] and not independent[level[a]])

    bad = [
        (a, b)
        for a, targets in edges.items()
        for b in targets
        if a in level and b in level and not points_down(a, b)
    ]
    return Report(rows, edges, bad, cycles(module_graph()), missing)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures" / "import_graph.png"))
    parser.add_argument("--check", action="store_true", help="check only: do not draw the figure")
    args = parser.parse_args()
    rows, edges, bad, found, missing = check()
    level = {m: i for i, row in enumerate(rows) for m in row}
    if not args.check:
        draw(rows, edges, bad, found, args.out)
    n_edges = sum(len(t) for t in edges.values())
    target = "checked" if args.check else f"-> {args.out}"
    print(f"{len(edges)} modules, {n_edges} imports between them, {len(rows)} layers {target}")
    for m in missing:
        print(f"not in any layer: {m}")
    for a, b in sorted(bad):
        print(f"points up or sideways: {a} -> {b} (layer {len(rows) - level[a]} -> {len(rows) - level[b]})")
    for c in found:
        print("cycle: " + " -> ".join([*c, c[0]]))
    return 1 if (bad or found or missing) else 0


if __name__ == "__main__":
    import stamp  # tools/docs/stamp.py: the figure's command and commit

    with stamp.stamped_figures(stamp.invocation()):
        sys.exit(main())
