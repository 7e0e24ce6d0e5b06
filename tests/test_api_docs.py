"""Every public function documents every parameter (numpydoc), as python-control does."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import rollover

SKIP_MODULES = {"rollover.cli", "rollover.__main__"}  # click commands document themselves through --help


def _skipped(name: str) -> bool:
    return name in SKIP_MODULES or name.startswith("rollover.cli.")


def _public_modules():
    for info in pkgutil.walk_packages(rollover.__path__, "rollover."):
        name = info.name
        if _skipped(name) or any(part.startswith("_") for part in name.split(".")[1:]):
            continue
        if ".data" in name:
            continue
        yield importlib.import_module(name)


def _public_callables():
    seen = set()
    for mod in _public_modules():
        for name, obj in vars(mod).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != mod.__name__:
                continue
            compiled = hasattr(obj, "py_func")
            if inspect.isclass(obj):
                yield f"{mod.__name__}.{name}", obj, False
                for meth_name, meth in vars(obj).items():
                    if meth_name.startswith("_") or not callable(meth) and not isinstance(meth, classmethod):
                        continue
                    func = meth.__func__ if isinstance(meth, (classmethod, staticmethod)) else meth
                    if inspect.isfunction(func):
                        yield f"{mod.__name__}.{name}.{meth_name}", func, False
            elif compiled or inspect.isfunction(obj):
                key = f"{mod.__name__}.{name}"
                if key not in seen:
                    seen.add(key)
                    yield key, obj, compiled


def _documented_parameters(doc: str) -> set[str]:
    m = re.search(
        r"Parameters\n\s*-+\n(.*?)(\n\s*\n\s*(Returns|Raises|Yields|Attributes|Notes|Examples)\n|\Z)",
        doc,
        re.S,
    )
    if not m:
        return set()
    names = set()
    for line in m.group(1).splitlines():
        hit = re.match(r"\s*(\*{0,2}\w+(?:,\s*\*{0,2}\w+)*)\s*(?::|$)", line)
        if hit and not line.startswith("        "):
            for part in hit.group(1).split(","):
                names.add(part.strip().lstrip("*"))
    return names


CALLABLES = list(_public_callables())


def test_the_walk_finds_the_api():
    names = {n for n, _, _ in CALLABLES}
    assert "rollover.simulate.simulate" in names and "rollover.vehicle.load_vehicle" in names
    assert len(CALLABLES) > 40


@pytest.mark.parametrize("name,obj,compiled", CALLABLES, ids=[c[0] for c in CALLABLES])
def test_public_callable_is_documented(name, obj, compiled):
    func = obj.py_func if compiled else obj
    doc = inspect.getdoc(func)
    assert doc and len(doc) > 10, f"{name} has no docstring"
    if compiled or inspect.isclass(obj):
        return  # compiled kernels: a docstring; their arguments are the packed layouts
    params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
    if not params:
        return
    documented = _documented_parameters(doc)
    missing = [p for p in params if p not in documented]
    assert not missing, f"{name}: undocumented parameter(s) {missing}"
