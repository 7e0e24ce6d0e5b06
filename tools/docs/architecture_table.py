"""Write the layer tables of docs/architecture.md from pyproject.toml's import-linter contracts.

    python tools/docs/architecture_table.py            # rewrites the tables in docs/architecture.md
    python tools/docs/architecture_table.py --check    # exits 1 when the page's tables are stale

One table a ``layers`` contract of ``[tool.importlinter]`` (the package's and the monitor's),
written between the page's ``<!-- layers:CONTAINER:begin -->`` and ``<!-- layers:CONTAINER:end -->``
markers: a row a module, highest layer first, with the layer's number (``data``, outside the
contract, is the lowest), whether its siblings are independent (``|``) or may import each other
(``:``), its count of Python modules and of the modules of its container it imports (from grimp,
the graph import-linter checks, function-local imports included) and the first paragraph of its
docstring. Below the package's table, the totals and the checks of ``tools/docs/import_graph.py``.
Each block opens with its stamp (``tools/docs/stamp.py``: this command and the commit); a block
whose tables have not changed keeps the stamp it has.
tests/test_architecture_table.py fails when the page differs from what this script writes.
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
import tomllib
from pathlib import Path

import grimp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import import_graph  # noqa: E402  (tools/docs/import_graph.py)
import stamp  # noqa: E402  (tools/docs/stamp.py)

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "src"
PAGE = ROOT / "docs" / "architecture.md"
PACKAGE = "rollover"
COMMAND = "python tools/docs/architecture_table.py"
# a module without a docstring of its own (data packages hold no code)
NO_DOCSTRING = {"rollover.data": "Bundled data: the vehicle files and the sample log (no code)."}


def contracts() -> list[dict]:
    """The ``layers`` contracts of pyproject.toml, in file order."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    return [c for c in config["contracts"] if c["type"] == "layers"]


def summary(module: str) -> str:
    """The first paragraph of a module's docstring, on one line, in markdown."""
    parts = module.split(".")
    base = SRC.joinpath(*parts)
    path = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
    doc = ast.get_docstring(ast.parse(path.read_text()))
    if not doc:
        if module not in NO_DOCSTRING:
            raise SystemExit(
                f"{path.relative_to(ROOT)}: no docstring (its first paragraph is the table's row)"
            )
        return NO_DOCSTRING[module]
    text = " ".join(doc.split("\n\n")[0].split())
    # Sphinx roles as Sphinx shows them: :func:`~a.b` as `b`, :mod:`a.b` as `a.b`
    text = re.sub(
        r":\w+:`(~?)([^`]+)`", lambda m: f"`{m.group(2).split('.')[-1] if m.group(1) else m.group(2)}`", text
    )
    text = text.replace("``", "`")
    return text.replace("|", "\\|")


def container_graph(graph, container: str) -> tuple[dict[str, int], dict[str, set[str]]]:
    """For each child of ``container`` (a module or a sub-package): how many Python modules it
    holds, and which other children it imports (directly, from any of its modules)."""
    depth = container.count(".") + 1
    child = lambda m: m.split(".")[depth] if m.startswith(container + ".") else None  # noqa: E731
    sizes: dict[str, int] = {}
    imports: dict[str, set[str]] = {}
    for module in graph.modules:
        src = child(module)
        if src is None:
            continue
        sizes[src] = sizes.get(src, 0) + 1
        targets = imports.setdefault(src, set())
        for imported in graph.find_modules_directly_imported_by(module):
            dst = child(imported)
            if dst is not None and dst != src:
                targets.add(dst)
    return sizes, imports


def table(contract: dict, graph) -> str:
    """The markdown table of one contract."""
    container = contract["containers"][0]
    layers = list(contract["layers"]) + list(contract.get("exhaustive_ignores", []))
    sizes, imports = container_graph(graph, container)
    lines = [
        "| layer | siblings | module | modules | imports | what it is |",
        "|---:|---|---|---:|---:|---|",
    ]
    for i, layer in enumerate(layers):
        names = [m.strip() for m in layer.replace(":", "|").split("|")]
        kind = "" if len(names) == 1 else ("may import each other" if ":" in layer else "independent")
        for j, name in enumerate(names):
            first = j == 0
            lines.append(
                f"| {len(layers) - i if first else ''} | {kind if first else ''} | `{name}` "
                f"| {sizes.get(name, 0)} | {len(imports.get(name, ()))} "
                f"| {summary(f'{container}.{name}')} |"
            )
    return "\n".join(lines)


def totals(graph) -> str:
    """The package's counts and the import graph's checks, one paragraph."""
    report = import_graph.check()
    n_modules = len([m for m in graph.modules if m.startswith(PACKAGE + ".")])
    n_top = len(report.edges)
    n_collapsed = sum(len(t) for t in report.edges.values())
    n_direct = sum(len(t) for t in import_graph.module_graph().values())
    checks = [
        f"{len(report.bad)} pointing up or sideways",
        f"{len(report.cycles)} cycles",
        f"{len(report.missing)} top-level modules in no layer",
    ]
    return (
        f"{len(report.rows)} layers; {n_top} top-level modules and packages holding {n_modules} "
        f"Python modules; {n_collapsed} imports between the top-level modules, {n_direct} between "
        f"Python modules (grimp, function-local imports included); {', '.join(checks)}."
    )


def blocks() -> dict[str, str]:
    """What goes between each pair of markers, by container."""
    graph = grimp.build_graph(PACKAGE)
    out = {}
    for contract in contracts():
        container = contract["containers"][0]
        text = [*stamp.stamp_lines(COMMAND), ""]
        text.append(table(contract, graph))
        if container == PACKAGE:
            text += ["", totals(graph)]
        out[container] = "\n".join(text)
    return out


def markers(container: str) -> tuple[str, str]:
    return f"<!-- layers:{container}:begin -->", f"<!-- layers:{container}:end -->"


def render(page: str) -> str:
    """``page`` with every table block replaced by what the contracts and the code give today.

    A block whose tables are unchanged keeps its stamp (tools/docs/stamp.py): the commit it
    names is the one its content was generated at, and ``--check`` compares the tables only.
    """
    for container, block in blocks().items():
        begin, end = markers(container)
        if page.count(begin) != 1 or page.count(end) != 1:
            raise SystemExit(f"{PAGE.name}: expected one {begin} and one {end}")
        head, rest = page.split(begin)
        old, tail = rest.split(end)
        new = f"\n{block}\n\n"
        if stamp.strip_stamps(old) == stamp.strip_stamps(new) and stamp.stamps(old):
            new = old
        page = f"{head}{begin}{new}{end}{tail}"
    return page


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when the page is stale; write nothing")
    args = parser.parse_args()
    old = PAGE.read_text()
    new = render(old)
    if args.check:
        if new != old:
            print(f"{PAGE.relative_to(ROOT)} is stale: run {COMMAND}")
            return 1
        print(f"{PAGE.relative_to(ROOT)} is current")
        return 0
    PAGE.write_text(new)
    print(f"{PAGE.relative_to(ROOT)}: tables {'rewritten' if new != old else 'unchanged'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
