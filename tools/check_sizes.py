"""The house's size limits: no module over 600 lines, no function over 80 lines of code.

Counts every module under ``src/rollover`` (all its lines, docstrings and comments
included) and every function or method (its lines from the first statement after the
docstring to its last line: the docstring documents the parameters numpydoc asks for and
is not counted, the decorators neither). The model kernels are exempt, each named below
with its reason: a right-hand side is one equation system read against the documents
top to bottom, and splitting it would scatter the equation numbers.

Prints each breach and exits 1 when there is any (a lint step of ``.ci/run``);
``--list N`` prints the N largest modules and functions whatever their size.

Usage: ``python tools/check_sizes.py [--list N]``
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src" / "rollover"
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80

# module path (relative to src/rollover) -> why it may be longer
EXEMPT_MODULES = {
    "physics/mf61.py": "MF 6.1: the published force and moment equations, kept in their printed order",
}
# "module path:function" -> why it may be longer
EXEMPT_FUNCTIONS = {
    "models/full_car.py:full_car_rhs": "the full car's right-hand side: one equation system, read against the thesis in order",
    "models/separated.py:yaw_model_rows": "the yaw model's right-hand side rows (4.1), one equation system",
    "physics/mf61.py:mf61_forces": "MF 6.1's steady-state force and moment equations",
}


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines from the first statement after the docstring to the function's end."""
    body = node.body
    first = body[0]
    is_doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
    if is_doc and isinstance(first.value.value, str):
        if len(body) == 1:
            return 0
        first = body[1]
    return node.end_lineno - first.lineno + 1


def _functions(node: ast.AST, prefix: str) -> list[tuple[int, str]]:
    """(code lines, qualified name) of every function under ``node``, nested ones too."""
    out = []
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
            name = prefix + child.name
            out.append((_code_lines(child), name))
            out += _functions(child, name + ".")
        elif isinstance(child, ast.ClassDef):
            out += _functions(child, prefix + child.name + ".")
    return out


def sizes(root: Path = ROOT) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
    """Every module's line count and every function's code-line count, largest first.

    Parameters
    ----------
    root : Path
        The package folder to walk.

    Returns
    -------
    tuple of list
        ``(lines, "path")`` per module and ``(lines, "path:qualified.name")`` per function.
    """
    modules, functions = [], []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        text = path.read_text()
        modules.append((len(text.splitlines()), rel))

        functions += [(n, f"{rel}:{name}") for n, name in _functions(ast.parse(text), "")]
    return sorted(modules, reverse=True), sorted(functions, reverse=True)


def breaches(root: Path = ROOT) -> list[str]:
    """One line per module or function over its limit and not exempt.

    Parameters
    ----------
    root : Path
        The package folder to walk.

    Returns
    -------
    list of str
        The breaches, largest first; empty when the house keeps its limits.
    """
    modules, functions = sizes(root)
    out = [
        f"module {rel}: {n} lines (limit {MAX_MODULE_LINES})"
        for n, rel in modules
        if n > MAX_MODULE_LINES and rel not in EXEMPT_MODULES
    ]
    out += [
        f"function {name}: {n} lines of code (limit {MAX_FUNCTION_LINES})"
        for n, name in functions
        if n > MAX_FUNCTION_LINES and name not in EXEMPT_FUNCTIONS
    ]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", type=int, metavar="N", help="print the N largest of each")
    args = parser.parse_args(argv)
    if args.list:
        modules, functions = sizes()
        for n, rel in modules[: args.list]:
            print(f"{n:5d}  {rel}")
        print()
        for n, name in functions[: args.list]:
            print(f"{n:5d}  {name}")
        return 0
    found = breaches()
    for line in found:
        print(line)
    if found:
        print(f"{len(found)} over the house's limits (tools/check_sizes.py)", file=sys.stderr)
        return 1
    print("sizes: every module <= 600 lines, every function <= 80 lines of code")
    return 0


if __name__ == "__main__":
    sys.exit(main())
