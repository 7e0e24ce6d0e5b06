"""No user waits on a compiler for help (issue 28): ``rollover --help`` and every command's and
group's ``--help`` import neither numba, scipy, pandas, matplotlib nor a log reader, and the
choices they list are the registries' own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

# what --help must not load: the compiler, the numeric stack beyond numpy, the figures, the
# log readers and the optional extras
HEAVY = (
    "numba",
    "llvmlite",
    "scipy",
    "pandas",
    "matplotlib",
    "asammdf",
    "can",
    "cantools",
    "rosbags",
    "pyarrow",
    "yaml",
    "dask",
    "distributed",
    "vehiclemodels",
    "pydantic",
)

# every command path of the tree (walked by click), its --help run in this process, then the
# heavy modules found loaded, as JSON
_PROBE = textwrap.dedent(
    """
    import json, sys
    from click.testing import CliRunner
    import click
    from rollover.cli import main

    def paths(command, prefix=()):
        yield prefix
        if isinstance(command, click.Group):
            for name in command.list_commands(None):
                yield from paths(command.get_command(None, name), (*prefix, name))

    runner = CliRunner()
    helps = {}
    for path in paths(main):
        result = runner.invoke(main, [*path, "--help"], prog_name="rollover")
        helps[" ".join(path)] = [result.exit_code, result.output]
    heavy = sorted({m.split(".")[0] for m in sys.modules} & set(sys.argv[1:]))
    print(json.dumps({"helps": helps, "heavy": heavy}))
    """
)


@pytest.fixture(scope="module")
def probe() -> dict:
    """Every --help of the command tree in one fresh interpreter: outputs and loaded modules."""
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *HEAVY], capture_output=True, text=True, env=env, timeout=300
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_of_every_command_imports_nothing_heavy(probe):
    assert {"", "vehicle", "vehicle show", "sensors", "sensors rank", "simulate", "run"} <= set(
        probe["helps"]
    )
    for path, (code, output) in probe["helps"].items():
        assert code == 0, (path, output)
        assert "Usage: rollover" in output, path
    assert probe["heavy"] == [], f"--help imported {', '.join(probe['heavy'])}"


def test_import_rollover_is_light():
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    code = "import sys, rollover; print(sorted({m.split('.')[0] for m in sys.modules} & set(sys.argv[1:])))"
    done = subprocess.run([sys.executable, "-c", code, *HEAVY], capture_output=True, text=True, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_help_lists_every_registered_choice(probe):
    """The choices --help shows (rollover.names) are the registries' names, in their order."""
    from rollover import names
    from rollover.control.controllers import CONTROLLERS
    from rollover.estimation.runner import OBSERVER_BUILDERS
    from rollover.sim.model_specs import MODELS
    from rollover.standards import PROCEDURES
    from rollover.standards.procedures import MANEUVERS

    assert MANEUVERS.names() == names.MANEUVERS
    assert MODELS.names() == names.MODELS
    assert PROCEDURES.names() == names.PROCEDURES
    assert CONTROLLERS.names() == names.CONTROLLERS
    assert OBSERVER_BUILDERS.names() == names.OBSERVERS
    flat = " ".join(probe["helps"]["simulate"][1].split())
    assert "[" + "|".join(MODELS.names()) + "]" in flat
    assert "|".join(MANEUVERS.names()) + "|tilt-table]" in flat
    assert "|".join(PROCEDURES.names()) in " ".join(probe["helps"]["test"][1].split())


def test_public_names_load_on_first_use():
    import rollover

    assert set(rollover.__all__) <= set(dir(rollover))
    for name in rollover.__all__:
        assert getattr(rollover, name) is not None
    # the function, not the module, even after the module that defines it was imported
    import rollover.sim.simulate as _module  # noqa: F401

    assert callable(rollover.simulate) and rollover.simulate.__name__ == "simulate"
    assert rollover.DEFAULT_VEHICLE == "thesis"
    with pytest.raises(AttributeError):
        rollover.no_such_name  # noqa: B018


def test_a_plugin_registered_later_is_a_choice():
    from click.testing import CliRunner

    from rollover.cli import main
    from rollover.standards.procedures import MANEUVERS

    with MANEUVERS.registered("toy-maneuver", MANEUVERS["step"]):
        result = CliRunner().invoke(main, ["simulate", "--help"])
        assert "toy-maneuver" in result.output
    result = CliRunner().invoke(main, ["simulate", "--maneuver", "no-such", "--json"])
    assert result.exit_code == 2 and "'no-such' is not one of" in result.output
