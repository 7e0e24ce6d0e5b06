"""Lint: every public function, class and method of a package has a numpydoc docstring that
documents every parameter.

Run: python tools/check_docstrings.py [PACKAGE ...]     (default: rollover)

Exit status 0 when all is documented, 1 with one line a problem otherwise. CI runs it in its
style step (.ci/run); tests/test_api_docs.py runs it once and on a toy package. Public means
a name without a leading underscore, in a module whose dotted path has none, defined in that
module (not imported into it). The command line (click commands document themselves through
``--help``) and bundled data are left out. Compiled kernels (numba, with ``py_func``) and
classes need a docstring; their parameters are not checked (the kernels' arguments are the
packed layouts, a dataclass lists its fields under Attributes).
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import re
import sys
from collections.abc import Callable, Iterator
from types import ModuleType

# click commands document themselves through --help
SKIP_MODULES = ("rollover.cli", "rollover.__main__")
_SECTION = re.compile(
    r"Parameters\n\s*-+\n(.*?)(\n\s*\n\s*(Returns|Raises|Yields|Attributes|Notes|Examples)\n|\Z)", re.S
)
_NAMES = re.compile(r"\s*(\*{0,2}\w+(?:,\s*\*{0,2}\w+)*)\s*(?::|$)")


def _skipped(name: str) -> bool:
    if any(name == s or name.startswith(s + ".") for s in SKIP_MODULES):
        return True
    parts = name.split(".")[1:]
    return any(p.startswith("_") for p in parts) or "data" in parts


def public_modules(package: str) -> Iterator[ModuleType]:
    """The package and its public modules, imported.

    Parameters
    ----------
    package : str
        Importable package name.

    Yields
    ------
    module
    """
    root = importlib.import_module(package)
    yield root
    for info in pkgutil.walk_packages(getattr(root, "__path__", []), package + "."):
        if not _skipped(info.name):
            yield importlib.import_module(info.name)


def public_callables(package: str) -> Iterator[tuple[str, Callable, bool]]:
    """Every public function, class and method the package defines, once.

    Parameters
    ----------
    package : str
        Importable package name.

    Yields
    ------
    (str, callable, bool)
        Dotted name, the object, and whether it is a compiled kernel (its ``py_func`` holds
        the docstring).
    """
    seen = set()
    for mod in public_modules(package):
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            key = f"{mod.__name__}.{name}"
            if key in seen:
                continue
            seen.add(key)
            if inspect.isclass(obj):
                yield key, obj, False
                for meth_name, meth in vars(obj).items():
                    if meth_name.startswith("_") or not callable(meth) and not isinstance(meth, classmethod):
                        continue
                    func = meth.__func__ if isinstance(meth, (classmethod, staticmethod)) else meth
                    if inspect.isfunction(func):
                        yield f"{key}.{meth_name}", func, False
            elif hasattr(obj, "py_func") or inspect.isfunction(obj):
                yield key, obj, hasattr(obj, "py_func")


def documented_parameters(doc: str) -> set[str]:
    """The names a docstring's numpydoc ``Parameters`` section documents.

    Parameters
    ----------
    doc : str
        The cleaned docstring (``inspect.getdoc``).

    Returns
    -------
    set of str
        Names without their ``*``/``**``; ``a, b : float`` documents both.
    """
    m = _SECTION.search(doc)
    if not m:
        return set()
    names = set()
    for line in m.group(1).splitlines():
        hit = _NAMES.match(line)
        # a deeper indent is a description, not a parameter line
        if hit and not line.startswith("        "):
            names.update(part.strip().lstrip("*") for part in hit.group(1).split(","))
    return names


def problem(name: str, obj: Callable, compiled: bool) -> str | None:
    """What is wrong with one callable's docstring, or None.

    Parameters
    ----------
    name : str
        Its dotted name, for the message.
    obj : callable
        The function, class or compiled kernel.
    compiled : bool
        A compiled kernel: its ``py_func`` holds the docstring.

    Returns
    -------
    str or None
        ``"<name> has no docstring"`` or ``"<name>: undocumented parameter(s) [...]"``.
    """
    func = obj.py_func if compiled else obj
    doc = inspect.getdoc(func)
    if not doc or len(doc) <= 10:
        return f"{name} has no docstring"
    if compiled or inspect.isclass(obj):
        return None
    params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
    documented = documented_parameters(doc)
    missing = [p for p in params if p not in documented]
    return f"{name}: undocumented parameter(s) {missing}" if missing else None


def check(package: str = "rollover") -> tuple[int, list[str]]:
    """Check a package's public API.

    Parameters
    ----------
    package : str
        Importable package name.

    Returns
    -------
    (int, list of str)
        How many callables were checked, and one message a problem.
    """
    found = list(public_callables(package))
    problems = [p for p in (problem(*c) for c in found) if p is not None]
    return len(found), problems


def main(argv: list[str] | None = None) -> int:
    """Check the packages named, print the problems, return the exit status.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        0 all documented, 1 a problem found.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("packages", nargs="*", default=["rollover"], help="packages to check")
    args = ap.parse_args(argv)
    status = 0
    for package in args.packages:
        count, problems = check(package)
        for line in problems:
            print(line)
        if problems:
            status = 1
        print(f"{package}: {count} public callables, {len(problems)} with an undocumented parameter")
    return status


if __name__ == "__main__":
    sys.exit(main())
