"""Every public function documents every parameter (numpydoc), as python-control does.

The check is a lint step, tools/check_docstrings.py (CI runs it after ruff); the suite runs it
once over the package and proves on a toy package that it fails where it should.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "check_docstrings.py"


@pytest.fixture(scope="module")
def lint():
    spec = importlib.util.spec_from_file_location("check_docstrings", TOOL)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """A package ``toy_api`` written from ``{module: source}``, importable from tmp_path."""

    def write(files: dict[str, str]) -> str:
        pkg = tmp_path / "toy_api"
        pkg.mkdir()
        (pkg / "__init__.py").write_text('"""A toy package."""\n')
        for name, source in files.items():
            (pkg / f"{name}.py").write_text(textwrap.dedent(source))
        monkeypatch.syspath_prepend(str(tmp_path))
        for name in [m for m in sys.modules if m == "toy_api" or m.startswith("toy_api.")]:
            monkeypatch.delitem(sys.modules, name)
        return "toy_api"

    return write


GOOD = '''
    """A module."""


    def scale(x, factor=2.0, *args, **kwargs):
        """Scale a number.

        Parameters
        ----------
        x, factor : float
            The number and the factor.
        *args, **kwargs
            Passed on.

        Returns
        -------
        float
        """
        return x * factor


    def _private(y):
        return y
'''


def test_the_public_api_documents_every_parameter(lint):
    count, problems = lint.check("rollover")
    assert count > 600  # the walk reaches the whole API, not an empty corner of it
    assert problems == []


def test_the_walk_finds_the_api_and_leaves_out_the_command_line(lint):
    names = {n for n, _, _ in lint.public_callables("rollover")}
    assert {"rollover.sim.simulate.simulate", "rollover.vehicle.record.load_vehicle"} <= names
    assert "rollover.plotting.runs.response_figure" in names
    assert not any(n.startswith("rollover.cli.") for n in names)


def test_a_documented_toy_passes_and_private_names_are_left_out(lint, toy):
    package = toy({"good": GOOD})
    count, problems = lint.check(package)
    assert (count, problems) == (1, [])


def test_an_undocumented_parameter_fails_the_check(lint, toy, capsys):
    package = toy(
        {
            "good": GOOD,
            "bad": '''
                """A module."""


                def lift(load, side):
                    """Lift a side.

                    Parameters
                    ----------
                    load : float
                        The load [N].
                    """


                class Car:
                    """A car with a method that forgets a parameter."""

                    def turn(self, angle):
                        """Turn the wheel by some amount, documented nowhere."""


                def bare(a):
                    pass
            ''',
        }
    )
    count, problems = lint.check(package)
    assert count == 5
    assert sorted(problems) == [
        "toy_api.bad.Car.turn: undocumented parameter(s) ['angle']",
        "toy_api.bad.bare has no docstring",
        "toy_api.bad.lift: undocumented parameter(s) ['side']",
    ]
    assert lint.main([package]) == 1
    assert "undocumented parameter(s) ['side']" in capsys.readouterr().out


def test_the_script_exits_1_on_a_problem(toy, tmp_path):
    package = toy({"bad": '"""A module."""\n\n\ndef f(a):\n    """No parameters section."""\n'})
    done = subprocess.run(
        [sys.executable, str(TOOL), package],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={"PYTHONPATH": str(tmp_path)},
        timeout=60,
    )
    assert done.returncode == 1, done.stdout + done.stderr
    assert "toy_api.bad.f: undocumented parameter(s) ['a']" in done.stdout
