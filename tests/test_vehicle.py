"""Vehicle records: presets, TOML round trip, validation of bad input."""

from __future__ import annotations

import math
import re
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import Vehicle, VehicleError, load_vehicle, preset_names
from rollover.vehicle.record import GRAVITY, spring_force, vehicle_from_dict


def test_presets_present():
    names = preset_names()
    for required in ("thesis", "thesis_as_printed", "rajamani_suv", "tall_suv"):
        assert required in names


@pytest.mark.parametrize("name", preset_names())
def test_preset_round_trips_through_toml(name, tmp_path):
    v = load_vehicle(name)
    path = tmp_path / f"{name}.toml"
    v.save(path)
    again = load_vehicle(path)
    assert again == v
    assert again.to_toml() == v.to_toml()


@pytest.mark.parametrize("name", preset_names())
def test_static_equilibrium_of_preset(name):
    """Loads carry the weight, balance pitch about the CG, springs carry the sprung share."""
    v = load_vehicle(name)
    b = v.body
    loads = v.static_loads
    assert sum(loads) == pytest.approx(b.mass * GRAVITY, rel=1e-12)
    pitch_moment = (loads[0] + loads[1]) * b.cg_to_front_axle - (loads[2] + loads[3]) * b.cg_to_rear_axle
    assert pitch_moment == pytest.approx(0.0, abs=1e-6)
    for i, (h, load) in enumerate(zip(v.static_compressions, loads, strict=True)):
        spring = v.suspension.spring_front if i < 2 else v.suspension.spring_rear
        unsprung = b.unsprung_mass_front if i < 2 else b.unsprung_mass_rear
        assert spring_force(spring, h) == pytest.approx(load - unsprung * GRAVITY, rel=1e-12)


def test_thesis_as_printed_matches_appendix_b():
    v = load_vehicle("thesis_as_printed")
    b = v.body
    assert (b.mass, b.sprung_mass, b.roll_inertia, b.pitch_inertia, b.yaw_inertia) == (
        1740,
        1600,
        420,
        2594,
        3214,
    )
    assert (b.cg_to_front_axle, b.cg_to_rear_axle, b.track_front, b.cg_height) == (1.05, 1.4, 1.45, 0.7)
    assert v.suspension.spring_front == (34000.0, 300.0, 0.21)
    # Table B.5 as printed: B_y = 2.2 + (5200 - Fz)/4000 at Fz = 4000 N
    c = v.tire.lateral_b
    assert c[0] + c[1] * 4000 == pytest.approx(2.2 + 1200 / 4000)
    # Table B.4 tracking D_x = 2000 + (Fz - 1940)/0.956 at Fz = 3000 N
    d = v.tire.tracking_d
    assert d[0] + d[1] * 3000 == pytest.approx(2000 + 1060 / 0.956)


def test_static_compression_repair_matches_design_note():
    """The design notes: C2 = 300 gives ~0.208 m and >1 MN/m; C2 = 3 gives ~0.155 m and ~42 kN/m."""
    printed = load_vehicle("thesis_as_printed")
    repaired = load_vehicle("thesis")
    assert printed.static_compressions[0] == pytest.approx(0.208, abs=0.002)
    assert repaired.static_compressions[0] == pytest.approx(0.155, abs=0.002)

    def rate(spring, h):
        return (spring_force(spring, h + 1e-6) - spring_force(spring, h - 1e-6)) / 2e-6

    assert rate(printed.suspension.spring_front, printed.static_compressions[0]) > 1.0e6
    assert 35e3 < rate(repaired.suspension.spring_front, repaired.static_compressions[0]) < 50e3


def _data(name="thesis"):
    return tomllib.loads(load_vehicle(name).to_toml())


@pytest.mark.parametrize(
    "section,key,value,message",
    [
        ("body", "mass", -100.0, "[body] mass must be a number in [100, 60000], got -100.0"),
        ("body", "track_front", 0.0, "[body] track_front must be a number in [0.5, 3.5], got 0.0"),
        ("body", "cg_height", 12.0, "[body] cg_height must be a number in [0.15, 3], got 12.0"),
        ("body", "cg_height", float("nan"), "[body] cg_height must be a number in [0.15, 3], got nan"),
        ("body", "roll_inertia", "heavy", "[body] roll_inertia must be a number in [10, 1e+06], got 'heavy'"),
        (
            "body",
            "sprung_mass",
            1000.0,
            "body.mass = 1740 kg differs by more than 1 % from sprung_mass + 4 unsprung masses = 1140 kg",
        ),
        ("tire", "radius", 30.0, "[tire] radius must be a number in [0.1, 2], got 30.0"),
        (
            "suspension",
            "damping_front",
            0.0,
            "[suspension] damping_front must be a number in [1, 1e+06], got 0.0",
        ),
        (
            "drivetrain",
            "driven_axle",
            "middle",
            "[drivetrain] driven_axle must be one of 'front', 'rear', 'all', got 'middle'",
        ),
        ("tire", "lateral_d", [0.0, "x"], "[tire] lateral_d must be a list of 3 numbers, got [0.0, 'x']"),
        (
            "tire",
            "lateral_d",
            [0.0, -1.0, 0.0],
            "tire.lateral_d gives a peak force of -3658 N at the static load 3658 N;"
            " expected between 0 and 5 x the load",
        ),
    ],
)
def test_invalid_values_are_named(section, key, value, message):
    data = _data()
    data[section][key] = value
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data)
    assert str(info.value) == message


def test_missing_and_unknown_keys(tmp_path):
    data = _data()
    del data["body"]["yaw_inertia"]
    with pytest.raises(VehicleError, match=r"^\[body\] yaw_inertia is required$"):
        vehicle_from_dict(data)
    data = _data()
    data["suspension"]["antiroll"] = 1.0
    with pytest.raises(
        VehicleError, match=r"^\[suspension\]: unknown key\(s\) antiroll; known: anti_roll_front, "
    ):
        vehicle_from_dict(data)
    data = _data()
    del data["tire"]
    with pytest.raises(VehicleError, match=r"^\[tire\] is required$"):
        vehicle_from_dict(data)
    data = _data()
    data["colour"] = "red"
    with pytest.raises(VehicleError, match=r"^unknown key\(s\) colour; known: body, description, "):
        vehicle_from_dict(data)
    # a file's error names the file first
    path = tmp_path / "car.toml"
    path.write_text(load_vehicle("thesis").to_toml().replace("[body]\n", "[body]\ncolour = 1\n"))
    with pytest.raises(
        VehicleError, match=rf"^{re.escape(str(path))}: \[body\]: unknown key\(s\) colour; known: "
    ):
        load_vehicle(path)


def test_a_record_built_in_code_is_checked_by_the_same_schema(sedan):
    with pytest.raises(VehicleError) as info:
        sedan.with_changes(tire={"radius": 30.0})
    assert str(info.value) == "[tire] radius must be a number in [0.1, 2], got 30.0"
    # a record holds tuples; a list is the TOML spelling only
    with pytest.raises(VehicleError) as info:
        sedan.with_changes(tire={"lateral_d": [1.0, 2.0, 3.0]})
    assert str(info.value) == "[tire] lateral_d must be a tuple of 3 numbers, got [1.0, 2.0, 3.0]"


def test_unknown_preset_and_bad_toml(tmp_path):
    with pytest.raises(VehicleError, match="no preset or file named"):
        load_vehicle("no_such_car")
    bad = tmp_path / "bad.toml"
    bad.write_text("[body\nmass = 1")
    with pytest.raises(VehicleError, match="not valid TOML"):
        load_vehicle(bad)


def test_with_changes_validates(sedan):
    taller = sedan.with_changes(body={"cg_height": 0.9})
    assert taller.body.cg_height == 0.9
    assert taller.static_stability_factor < sedan.static_stability_factor
    with pytest.raises(VehicleError):
        sedan.with_changes(body={"cg_height": -1.0})


_NUMERIC_FIELDS = [
    (sec, key)
    for sec, table in _data().items()
    if isinstance(table, dict)
    for key, val in table.items()
    if isinstance(val, float)
]


@settings(max_examples=150, deadline=None)
@given(
    field=st.sampled_from(_NUMERIC_FIELDS),
    value=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers(-(10**9), 10**9),
        st.text(max_size=5),
        st.booleans(),
        st.none(),
    ),
)
def test_any_single_field_change_loads_or_raises_vehicle_error(field, value):
    """Whatever a user writes in one field: a valid vehicle or a VehicleError, nothing else."""
    data = _data()
    sec, key = field
    data[sec][key] = value
    try:
        v = vehicle_from_dict(data)
    except VehicleError as exc:
        assert sec in str(exc) or "mass" in str(exc) or "spring" in str(exc) or "tire" in str(exc)
        return
    assert isinstance(v, Vehicle)
    assert all(math.isfinite(h) for h in v.static_compressions)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=200))
def test_arbitrary_text_is_rejected_cleanly(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("toml") / "v.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(VehicleError):
        load_vehicle(path)
