"""One error base (issue 27): every library error is a RolloverError, and the CLI prints only those.

A user's mistake (a bad file, option value, log) prints one ``Error: ...`` line and exits 1;
any other exception is a bug and must keep its traceback, not hide behind ``Error:``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import pytest
from click.testing import CliRunner

import rollover
import rollover.vehicle.record
from rollover.cli import main
from rollover.cli._common import user_errors
from rollover.errors import InputError, RolloverError


def _modules():
    for info in pkgutil.walk_packages(rollover.__path__, prefix="rollover."):
        if info.name.endswith("__main__"):
            continue  # running it starts the command line
        yield importlib.import_module(info.name)


def test_every_exception_class_derives_from_rollover_error():
    found = []
    for module in _modules():
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if obj.__module__ == module.__name__ and issubclass(obj, BaseException):
                found.append(obj)
    assert len(found) >= 24  # the walk saw the package's error classes
    strays = [f"{c.__module__}.{c.__qualname__}" for c in found if not issubclass(c, RolloverError)]
    assert not strays, f"not a RolloverError: {', '.join(strays)}"


def test_errors_keep_their_builtin_bases():
    # callers and tests that catch ValueError / KeyError / OSError still catch them
    from rollover.io.tables import OutputError
    from rollover.sim.model_specs import UnknownModelError
    from rollover.sim.simulate import SimulationError
    from rollover.vehicle.record import VehicleError

    assert issubclass(VehicleError, ValueError)
    assert issubclass(InputError, ValueError)
    assert issubclass(UnknownModelError, KeyError) and issubclass(UnknownModelError, ValueError)
    assert issubclass(OutputError, OSError)
    assert issubclass(SimulationError, RuntimeError)


def test_user_errors_are_the_base_and_os_errors_only():
    assert set(user_errors()) == {RolloverError, OSError}


def _raising(exc: BaseException):
    def load_vehicle(source):
        raise exc

    return load_vehicle


def test_a_user_error_prints_one_line(monkeypatch):
    monkeypatch.setattr(rollover.vehicle.record, "load_vehicle", _raising(InputError("bad value")))
    res = CliRunner().invoke(main, ["vehicle", "show", "thesis"])
    assert res.exit_code == 1
    assert "Error: bad value" in res.output
    assert isinstance(res.exception, SystemExit)


@pytest.mark.parametrize("exc", [ValueError("bug"), KeyError("bug"), TypeError("bug")])
def test_a_bug_is_not_swallowed(monkeypatch, exc):
    monkeypatch.setattr(rollover.vehicle.record, "load_vehicle", _raising(exc))
    res = CliRunner().invoke(main, ["vehicle", "show", "thesis"])
    # the exception itself reaches the caller (a traceback), not a click "Error: bug" exit
    assert res.exception is exc
    assert "Error: bug" not in res.output
