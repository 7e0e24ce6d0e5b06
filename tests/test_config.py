"""The configuration schemas (rollover.config): frozen, no unknown keys, one-line errors.

Each converted loader gets a property test: a random unknown key, or a value out of its range,
is one line that names the source and the field, never a traceback.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import pydantic
import pytest
import tomli_w
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover.config import ConfigModel
from rollover.control.esc_settings import EscSettings, EscSettingsError, _EscSchema
from rollover.errors import RolloverError
from rollover.evaluation.battery import Battery, BatteryError, _BatteryFile
from rollover.io.logs import LogError
from rollover.io.readers.mounting import MountingTable
from rollover.io.readers.signal_map import _ClockTable, _FrameTable, _SignalMapFile, load_signal_map
from rollover.jobs.log_run import monitor_settings
from rollover.jobs.sweep import SweepError, _Distribution, _DistributionsFile, read_distributions
from rollover.monitor import MonitorError
from rollover.monitor.nested_settings import _SCHEMAS, _RangesSchema
from rollover.monitor.settings import MonitorSettings, _MonitorSchema
from rollover.monitor.settings_toml import _defaults
from rollover.physics.mismatch import MismatchError, MismatchSpec, _MismatchRanges, _MismatchTable
from rollover.physics.sensors import SensorError, _MountingSchema, _SensorTable, load_sensor_config
from rollover.vehicle.record import _SCHEMAS as _VEHICLE_SCHEMAS
from rollover.vehicle.record import VehicleError, load_vehicle
from rollover.vehicle.schema import _VehicleFile

# a vehicle file as its TOML layout: every section table filled
_CAR = tomllib.loads(load_vehicle("thesis").to_toml())

# every schema a loader validates through, with a valid table for each
MODELS = {
    _MismatchRanges: {},
    _MismatchTable: {},
    _MountingSchema: {},
    _SensorTable: {},
    MountingTable: {"calibrate": True},
    _FrameTable: {},
    _ClockTable: {},
    _SignalMapFile: {},
    _Distribution: {"distribution": "fixed", "value": 1.0},
    _DistributionsFile: {"speed": {"distribution": "fixed", "value": 50.0}},
    _MonitorSchema: _defaults(MonitorSettings),
    _RangesSchema: {},
    **{schema: _defaults(record) for record, schema in _SCHEMAS.items()},
    _VehicleFile: _CAR,
    _BatteryFile: {},
    _EscSchema: EscSettings().to_dict(),
    **{schema: _CAR[record.__name__.lower()] for record, schema in _VEHICLE_SCHEMAS.items()},
}

# a key no schema knows: lower-case words that are no field name
unknown_keys = st.from_regex(r"\Azz_[a-z]{1,8}\Z", fullmatch=True)


def _one_line(exc: BaseException, *words: str) -> None:
    text = str(exc)
    assert isinstance(exc, RolloverError)
    assert "\n" not in text and "Traceback" not in text and "pydantic" not in text
    for word in words:
        assert word in text, (word, text)


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.__name__)
def test_every_schema_is_frozen_and_forbids_extra_keys(model):
    assert issubclass(model, ConfigModel)
    assert model.model_config["frozen"] is True and model.model_config["extra"] == "forbid"
    with pytest.raises(pydantic.ValidationError, match="Extra inputs"):
        model.model_validate({**MODELS[model], "zz_unknown": 1})
    instance = model.model_validate(MODELS[model])
    name = next(iter(model.model_fields))
    with pytest.raises(pydantic.ValidationError, match="frozen"):
        setattr(instance, name, getattr(instance, name))


# --- mismatch ---------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(unknown_keys, st.floats(0.0, 0.1))
def test_an_unknown_mismatch_key_is_one_line(key, value):
    with pytest.raises(MismatchError) as info:
        MismatchSpec.from_dict({"mass": 0.05, key: value})
    _one_line(info.value, "mismatch: ", key, "unknown key(s)", "known: accel_scale")


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from(["mass", "cg_height", "roll_inertia", "accel_scale", "mount_roll_deg"]),
    st.one_of(st.floats(-1e6, -1e-3), st.floats(11.0, 1e6), st.text(max_size=3), st.booleans()),
)
def test_a_bad_mismatch_value_is_one_line(key, value):
    if value is False:  # false switches a factor off: valid
        return
    with pytest.raises(MismatchError) as info:
        MismatchSpec.from_dict({key: value})
    _one_line(info.value, "mismatch: ", key.removesuffix("_deg"), "must be")


# --- sensors ----------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(unknown_keys, st.sampled_from(["ay", "sensors.ay"]))
def test_an_unknown_sensor_key_is_one_line(tmp_path_factory, key, table):
    path = tmp_path_factory.mktemp("s") / "sensors.toml"
    path.write_text(f"[{table}]\n{key} = 1\n")
    with pytest.raises(SensorError) as info:
        load_sensor_config(path)
    _one_line(info.value, f"{path}: [{table}]: unknown key(s) {key}; known: bias")


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(["rate", "noise", "bias", "lag", "saturation"]),
    st.one_of(st.floats(-1e6, -1e-3), st.just(20000.0), st.just("fast"), st.booleans()),
)
def test_a_bad_sensor_value_is_one_line(tmp_path_factory, key, value):
    if value == 20000.0 and key != "rate":
        return  # only the rate has an upper bound
    path = tmp_path_factory.mktemp("s") / "sensors.toml"
    shown = (
        {True: "true", False: "false"}.get(value, repr(value)) if not isinstance(value, str) else f'"{value}"'
    )
    path.write_text(f"[yaw_rate]\n{key} = {shown}\n")
    with pytest.raises(SensorError) as info:
        load_sensor_config(path)
    _one_line(info.value, f"{path}: [yaw_rate] {key} must be ", "got ")


# --- signal map -------------------------------------------------------------------------------

_MAP = '[signals.meas_ay]\nchannel = "A"\n'


@settings(max_examples=25, deadline=None)
@given(unknown_keys, st.sampled_from(["", "signals.meas_ay", "clock", "frame", "mounting"]))
def test_an_unknown_signal_map_key_is_one_line(tmp_path_factory, key, table):
    path = tmp_path_factory.mktemp("m") / "map.toml"
    if table == "signals.meas_ay":
        path.write_text(f"{_MAP}{key} = 1\n")
    elif table:
        path.write_text(f"{_MAP}[{table}]\n{key} = 1\n")
    else:
        path.write_text(f"{key} = 1\n{_MAP}")
    with pytest.raises(LogError) as info:
        load_signal_map(path)
    where = f"[{table}]: " if table else ""
    _one_line(info.value, f"{path}: {where}unknown key(s) {key}; known: ")


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(
        [
            ("[clock]", "rate_hz", "[clock] rate_hz must be a positive number"),
            ("[clock]", "align", "[clock] align must be interpolate or hold"),
            ("[frame]", "imu", "[frame] imu must be one of"),
            ("[signals.meas_ay]", "sign", "[signals.meas_ay] sign must be 1 or -1"),
            ("[signals.meas_ay]", "max_gap_s", "[signals.meas_ay] max_gap_s must be a positive number"),
            ("[mounting]", "lever_arm_m", "[mounting] lever_arm_m must be three finite numbers within +-10"),
        ]
    ),
    st.one_of(st.integers(-1000, -2), st.just('"x"'), st.just("true"), st.just("[1e3, 0, 0]")),
)
def test_a_bad_signal_map_value_is_one_line(tmp_path_factory, case, value):
    table, key, words = case
    path = tmp_path_factory.mktemp("m") / "map.toml"
    head = "" if table == "[signals.meas_ay]" else f"{table}\n{key} = {value}\n"
    body = f"{_MAP}{key} = {value}\n" if table == "[signals.meas_ay]" else _MAP
    path.write_text(head + body)
    with pytest.raises(LogError) as info:
        load_signal_map(path)
    _one_line(info.value, f"{path}: {words}", ", got ")


# --- sweep distributions ----------------------------------------------------------------------

_SPEED = '[speed]\ndistribution = "fixed"\nvalue = 50\n'


@settings(max_examples=25, deadline=None)
@given(unknown_keys, st.booleans())
def test_an_unknown_distributions_key_is_one_line(tmp_path_factory, key, in_table):
    path = tmp_path_factory.mktemp("d") / "mc.toml"
    path.write_text(f"{_SPEED}{key} = 1\n" if in_table else f"{key} = 1\n{_SPEED}")
    with pytest.raises(SweepError) as info:
        read_distributions(path)
    where = "[speed]: " if in_table else ""
    _one_line(info.value, f"{path}: {where}unknown key(s) {key}; known: ")


@settings(max_examples=25, deadline=None)
@given(
    st.sampled_from(["seed", "value", "distribution"]),
    st.one_of(st.integers(-1000, -1), st.just('"gamma"'), st.just("nan"), st.just("true")),
)
def test_a_bad_distributions_value_is_one_line(tmp_path_factory, key, value):
    if key == "value" and isinstance(value, int):
        return  # any finite number is a fixed value
    path = tmp_path_factory.mktemp("d") / "mc.toml"
    if key == "seed":
        path.write_text(f"seed = {value}\n{_SPEED}")
        words = "seed must be a non-negative integer"
    else:
        lines = {"distribution": '"fixed"', "value": "50", key: str(value)}
        path.write_text("[speed]\n" + "".join(f"{k} = {v}\n" for k, v in lines.items()))
        words = f"[speed] {key} must be "
    with pytest.raises(SweepError) as info:
        read_distributions(path)
    _one_line(info.value, f"{path}: {words}", ", got ")


# --- monitor settings -------------------------------------------------------------------------

_NESTED = ["", "bank_estimate", "handwheel", "driver_model", "reachable", "cg_height_estimate", "health"]


@settings(max_examples=25, deadline=None)
@given(unknown_keys, st.sampled_from([*_NESTED, "health.ranges", "noise"]))
def test_an_unknown_monitor_settings_key_is_one_line(tmp_path_factory, key, table):
    path = tmp_path_factory.mktemp("s") / "settings.toml"
    name = f"monitor.{table}" if table else "monitor"
    path.write_text(f"[{name}]\n{key} = 1\n")
    with pytest.raises(MonitorError) as info:
        monitor_settings(path)
    _one_line(info.value, f"{path}: [{name}]: unknown key(s) {key}; known: ")


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(
        [
            ("", "horizon"),
            ("", "sigma_per_update"),
            ("", "alert_hold"),
            ("", "continuations"),
            ("", "method"),
            ("bank_estimate", "limit"),
            ("handwheel", "hold_after"),
            ("driver_model", "reverse_weight"),
            ("reachable", "per_update"),
            ("reachable", "switch_times"),
            ("cg_height_estimate", "margin_sigmas"),
            ("health", "never_stuck"),
        ]
    ),
    st.one_of(st.integers(-1000, -1), st.just('"x"'), st.just("nan"), st.just("[1e3, -1]")),
)
def test_a_bad_monitor_settings_value_is_one_line(tmp_path_factory, case, value):
    table, key = case
    path = tmp_path_factory.mktemp("s") / "settings.toml"
    name = f"monitor.{table}" if table else "monitor"
    path.write_text(f"[{name}]\n{key} = {value}\n")
    with pytest.raises(MonitorError) as info:
        monitor_settings(path)
    _one_line(info.value, f"{path}: [{name}] {key} must be ", ", got ")


# --- vehicle files ----------------------------------------------------------------------------


@pytest.mark.parametrize("record", _VEHICLE_SCHEMAS, ids=lambda r: r.__name__)
def test_a_vehicle_schema_has_its_records_fields_and_defaults(record):
    schema = _VEHICLE_SCHEMAS[record]
    assert list(schema.model_fields) == [f.name for f in dataclasses.fields(record)]
    for f in dataclasses.fields(record):
        info = schema.model_fields[f.name]
        assert info.is_required() == (f.default is dataclasses.MISSING), f.name
        if not info.is_required():
            assert info.default == f.default, f.name


def _write_car(path, data):
    path.write_text(tomli_w.dumps(data))
    return path


@settings(max_examples=25, deadline=None)
@given(unknown_keys, st.sampled_from(["", "body", "suspension", "tire", "steering", "drivetrain"]))
def test_an_unknown_vehicle_key_is_one_line(tmp_path_factory, key, table):
    data = {name: dict(value) if isinstance(value, dict) else value for name, value in _CAR.items()}
    (data[table] if table else data)[key] = 1.0
    path = _write_car(tmp_path_factory.mktemp("v") / "car.toml", data)
    with pytest.raises(VehicleError) as info:
        load_vehicle(path)
    where = f"[{table}]: " if table else ""
    _one_line(info.value, f"{path}: {where}unknown key(s) {key}; known: ")


_VEHICLE_FIELDS = [(sec, key) for sec, table in _CAR.items() if isinstance(table, dict) for key in table]


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(_VEHICLE_FIELDS),
    st.one_of(st.just(1e12), st.just(-1e12), st.just("x"), st.just(True), st.just(math.nan), st.just([1.0])),
)
def test_a_bad_vehicle_value_is_one_line(tmp_path_factory, field, value):
    sec, key = field
    if isinstance(_CAR[sec][key], bool) and isinstance(value, bool):
        return  # true is a valid switch
    data = {name: dict(table) if isinstance(table, dict) else table for name, table in _CAR.items()}
    data[sec][key] = value
    path = _write_car(tmp_path_factory.mktemp("v") / "car.toml", data)
    with pytest.raises(VehicleError) as info:
        load_vehicle(path)
    _one_line(info.value, f"{path}: [{sec}] {key} must be ", ", got ")


# --- battery ----------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(unknown_keys)
def test_an_unknown_battery_key_is_one_line(tmp_path_factory, key):
    path = tmp_path_factory.mktemp("b") / "battery.toml"
    path.write_text(tomli_w.dumps({"seeds": [1], key: 1.0}))
    with pytest.raises(BatteryError) as info:
        Battery.from_toml(path)
    _one_line(info.value, f"{path}: unknown key(s) {key}; known: amplitudes_a, banks, ")


@settings(max_examples=40, deadline=None)
@given(
    st.sampled_from(sorted(_BatteryFile.model_fields)),
    # each the wrong kind for every key (true is only a switch's)
    st.sampled_from(["x", True, math.nan, [{"a": 1}]]),
)
def test_a_bad_battery_value_is_one_line(tmp_path_factory, key, value):
    if key == "normal_driving" and value is True:
        return  # a valid switch
    path = tmp_path_factory.mktemp("b") / "battery.toml"
    path.write_text(tomli_w.dumps({key: value}))
    with pytest.raises(BatteryError) as info:
        Battery.from_toml(path)
    table = key in ("monitor", "mismatch_factors")
    _one_line(info.value, f"{path}: {f'[{key}]' if table else key} must be ", ", got ")


# --- ESC settings -----------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(key=unknown_keys)
def test_an_unknown_esc_settings_key_is_one_line(tmp_path_factory, key):
    path = tmp_path_factory.mktemp("esc") / "esc.toml"
    path.write_text(tomli_w.dumps({"esc": {key: 1.0}}))
    with pytest.raises(EscSettingsError) as err:
        EscSettings.from_toml(path)
    _one_line(err.value, str(path), "[esc]", f"unknown key(s) {key}", "known:", "yaw_rate_threshold")


@settings(max_examples=30, deadline=None)
@given(
    case=st.sampled_from(
        [
            ("response_time", -0.1),
            ("exit_fraction", 1.0),
            ("yaw_rate_threshold_share", 2.0),
            ("friction_cap", 1),
            ("max_torque", "3000"),
            ("side_slip_limit", math.nan),
        ]
    )
)
def test_a_bad_esc_settings_value_is_one_line(tmp_path_factory, case):
    key, value = case
    path = tmp_path_factory.mktemp("esc") / "esc.toml"
    path.write_text(f"[esc]\n{key} = {tomli_w.dumps({'v': value}).split('=', 1)[1].strip()}\n")
    with pytest.raises(EscSettingsError) as err:
        EscSettings.from_toml(path)
    _one_line(err.value, str(path), f"[esc] {key}")
