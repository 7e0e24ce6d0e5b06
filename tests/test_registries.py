"""One Registry type (issue 27): models, observers, controllers, procedures and maneuvers.

An entry registered for the length of a ``with`` block is a CLI choice and a factory's name
inside it and gone after; an unknown name raises a RolloverError naming the known ones.
"""

from __future__ import annotations

import pytest
from click.testing import CliRunner

import _test_models as TM
from rollover.cli import main
from rollover.control.controllers import CONTROLLERS, NoControl, make_controller
from rollover.errors import InputError, RolloverError
from rollover.estimation.complementary import GyroIntegrator
from rollover.estimation.runner import OBSERVER_BUILDERS, OBSERVERS, EstimationError, make_observer
from rollover.maneuvers import standard as M
from rollover.maneuvers.standard import ManeuverError
from rollover.monitor.observer import OBSERVER_KINDS
from rollover.registries import NameTakenError, Registry, UnknownNameError
from rollover.sim.model_specs import MODELS, UnknownModelError, get_model, registered
from rollover.standards import PROCEDURES, run_procedure
from rollover.standards.procedures import MANEUVERS, build


def _help(*command: str) -> str:
    res = CliRunner().invoke(main, [*command, "--help"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    return res.output


def test_a_registry_reads_like_a_mapping_in_registration_order():
    reg: Registry[int] = Registry("gadget")
    reg.register("b", 2)
    reg.register("a", 1)
    assert reg.names() == ("b", "a") and list(reg) == ["b", "a"] and len(reg) == 2
    assert reg["a"] == 1 and "a" in reg and "c" not in reg and [] not in reg
    assert dict(reg.items()) == {"b": 2, "a": 1} and reg.get("c") is None and reg.get("a") == 1
    with pytest.raises(UnknownNameError, match=r"^unknown gadget 'c'; known: b, a$") as err:
        reg["c"]
    assert isinstance(err.value, RolloverError) and isinstance(err.value, KeyError)
    assert str(err.value) == "unknown gadget 'c'; known: b, a"  # not quoted like a KeyError
    with pytest.raises(NameTakenError, match="a gadget named 'a' is already registered"):
        reg.register("a", 3)
    reg.register("a", 3, replace=True)
    assert reg["a"] == 3 and reg.names() == ("b", "a")  # a replaced entry keeps its place
    assert reg.unregister("b") == 2 and reg.names() == ("a",)
    del reg["a"]
    assert reg.names() == ()


def test_registered_removes_the_entry_even_when_the_block_fails():
    reg: Registry[str] = Registry("gadget", InputError)
    with pytest.raises(RuntimeError), reg.registered("toy", "item") as item:
        assert item == "item" and reg["toy"] == "item"
        raise RuntimeError
    assert "toy" not in reg
    with pytest.raises(InputError, match="unknown gadget 'toy'; known: $"):
        reg["toy"]


def test_the_builtin_names_keep_their_order_and_spelling():
    assert MODELS.names() == ("full", "yaw-roll", "separated", "separated-pitch", "roll-plane")
    assert OBSERVERS == ("kinematic", "dynamic", "integrator", "ekf", "iekf", "ukf", "ekf-full", "thesis")
    assert OBSERVER_BUILDERS.names() == OBSERVERS
    assert OBSERVER_KINDS.names() == ("full", "separated")
    assert CONTROLLERS.names() == ("none", "rsc", "reactive", "esc", "esc+rsc")
    assert PROCEDURES.names() == ("ncap-fishhook", "fmvss126", "iso3888-2", "iso4138")
    assert MANEUVERS.names() == M.MANEUVER_NAMES
    assert "[none|rsc|reactive|esc|esc+rsc]" in _help("simulate")
    assert "[full|yaw-roll|separated|separated-pitch|roll-plane]" in _help("simulate")
    assert (
        "[straight|step|constant|ramp|swept|j-turn|sine-with-dwell|fishhook|double-lane-change|table|tilt-table]"
        in (_help("simulate"))
    )
    assert "[kinematic|dynamic|integrator|ekf|iekf|ukf|ekf-full|thesis]" in _help("estimate")
    assert "{ncap-fishhook|fmvss126|iso3888-2|iso4138}" in _help("test")


def test_unknown_names_raise_the_errors_callers_catch():
    with pytest.raises(UnknownModelError, match="unknown model 'bicycle'; known: full, yaw-roll"):
        get_model("bicycle")
    with pytest.raises(EstimationError, match="unknown observer 'toy'; known: kinematic, dynamic"):
        make_observer("toy", None)
    with pytest.raises(InputError, match=r"unknown controller .toy.; known: none, rsc, reactive, esc, esc"):
        make_controller("toy")
    with pytest.raises(InputError, match="unknown procedure 'toy'; known: ncap-fishhook, fmvss126"):
        run_procedure("toy", None)
    with pytest.raises(ManeuverError, match="unknown maneuver 'toy'; known: straight, step"):
        build("toy", None, 10.0)


def test_a_toy_model_is_a_cli_choice_inside_the_block_only():
    spec = TM.roll_pendulum_spec()
    with registered(spec):
        assert get_model(spec.name) is spec
        assert f"roll-plane|{spec.name}]" in _help("simulate")
    assert spec.name not in MODELS and f"|{spec.name}]" not in _help("simulate")


def test_a_toy_observer_is_a_choice_and_a_factory_inside_the_block_only(sedan):
    def toy(vehicle, **options):
        return GyroIntegrator(**options)

    with OBSERVER_BUILDERS.registered("toy", toy):
        assert isinstance(make_observer("toy", sedan), GyroIntegrator)
        assert "|thesis|toy]" in _help("estimate")
    assert "toy" not in OBSERVER_BUILDERS and "|toy]" not in _help("estimate")
    with pytest.raises(EstimationError):
        make_observer("toy", sedan)


def test_a_toy_controller_is_a_choice_and_a_factory_inside_the_block_only():
    with CONTROLLERS.registered("toy", NoControl):
        assert isinstance(make_controller("toy"), NoControl)
        for command in ("simulate", "evaluate", "test"):
            assert "[none|rsc|reactive|esc|esc+rsc|toy]" in _help(command)
    assert "[none|rsc|reactive|esc|esc+rsc]" in _help("simulate")
    res = CliRunner().invoke(main, ["simulate", "--controller", "toy"])
    assert res.exit_code == 2
    assert "'toy' is not one of 'none', 'rsc', 'reactive', 'esc', 'esc+rsc'" in res.output


def test_a_toy_procedure_runs_by_name_inside_the_block_only():
    calls = []

    def toy(vehicle, runner, **options):
        calls.append((vehicle, options))
        return "result"

    with PROCEDURES.registered("toy", toy):
        assert run_procedure("toy", "vehicle", speed=1.0) == "result"
        assert "{ncap-fishhook|fmvss126|iso3888-2|iso4138|toy}" in _help("test")
    assert calls == [("vehicle", {"speed": 1.0})]
    assert "toy" not in PROCEDURES
    res = CliRunner().invoke(main, ["test", "toy"])
    assert res.exit_code == 2


def test_a_toy_maneuver_builds_by_name_inside_the_block_only():
    def toy(vehicle, speed, amplitude, direction, start, rate, table):
        return M.constant_steer(amplitude or 0.1, start, direction=direction)

    with MANEUVERS.registered("toy", toy):
        man = build("toy", None, 10.0, start=0.5)
        assert man.name == M.constant_steer(0.1, 0.5).name
        assert "|table|toy|tilt-table]" in _help("simulate")
    assert "toy" not in MANEUVERS and "|toy|" not in _help("simulate")
