"""The tilt table's lip (SAE J2180): every preset tips at its quasi-static angle, none slides.

Before the lip a car whose tip angle is above its tires' friction angle slid off the table
(the rajamani_suv reached 41 m/s sideways) and the report called it "not reached by 60 deg".
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover.maneuvers.record import Maneuver
from rollover.models.tilt_table import LIP_GAP
from rollover.physics.road import Road
from rollover.sim.simulate import simulate
from rollover.standards.report import tilt_table_prediction
from rollover.vehicle.record import load_vehicle, preset_names

RATE_DEG_S = 2.0


def tilt(vehicle, lip: bool = True):
    road = Road.tilt_table(rate=math.radians(RATE_DEG_S), max_bank=math.radians(60), start=0.5, lip=lip)
    return simulate(vehicle, Maneuver("tilt-table", duration=0.5 + 58 / RATE_DEG_S), 0.0, road, dt=1e-3)


def _commonroad(n: int):
    """CommonRoad's vehicle n as ``rollover vehicle import --from commonroad`` makes it."""
    pytest.importorskip("vehiclemodels")  # commonroad-vehicle-models (the test extra)
    from importlib import resources

    from rollover.vehicle.importer import from_commonroad

    return from_commonroad(
        resources.files("vehiclemodels") / "parameters" / f"parameters_vehicle{n}.yaml"
    ).vehicle


@pytest.mark.parametrize("name", [*preset_names(), "commonroad1", "commonroad2", "commonroad3"])
def test_every_preset_tips_at_its_quasi_static_angle_without_sliding(name):
    """Every preset and the CommonRoad imports (issue 26's must-show), within 2 deg."""
    vehicle = _commonroad(int(name[-1])) if name.startswith("commonroad") else load_vehicle(name)
    run = tilt(vehicle)
    df = run.table
    t2 = run.events["two_wheel_lift"]
    assert t2 is not None, f"{name} did not tip by 58 deg"
    tip = abs(float(np.interp(t2, df["t"], df["bank"])))
    # the compliance roll when the first high-side wheel lifts
    t1 = min(run.events[f"wheel_lift_{w}"] for w in ("fl", "fr", "rr", "rl") if run.events[f"wheel_lift_{w}"])
    phi = float(np.interp(t1, df["t"], df["roll"]))
    predicted = tilt_table_prediction(vehicle, phi)
    assert abs(math.degrees(tip) - predicted) < 2.0, (name, math.degrees(tip), predicted)
    # and below the rigid car's angle: the compliance roll only ever lowers it
    assert math.degrees(tip) < math.degrees(math.atan(vehicle.track / (2 * vehicle.body.cg_height)))
    # no sliding: until the tip the car moved the gap and the lip's give, a few mm
    before = df["t"] <= t2
    assert np.abs(df.loc[before, "y"]).max() < LIP_GAP + 0.005
    assert np.abs(df.loc[before, "vy_road"]).max() < 0.05


def test_without_the_lip_a_high_ssf_car_slides_off():
    vehicle = load_vehicle("rajamani_suv")
    run = tilt(vehicle, lip=False)
    assert np.abs(run.table["y"]).max() > 1.0  # metres sideways: it slid
    assert run.events["two_wheel_lift"] is None


def test_the_lip_exists_only_on_a_tilt_table():
    assert Road.tilt_table(rate=0.1).lip
    assert not Road.flat().lip
    assert not Road.constant(bank=0.1).lip


def test_prediction_is_the_rigid_angle_without_compliance():
    vehicle = load_vehicle("thesis")
    rigid = math.degrees(math.atan(vehicle.track / (2 * vehicle.body.cg_height)))
    assert tilt_table_prediction(vehicle, 0.0) == pytest.approx(rigid)
    assert tilt_table_prediction(vehicle, math.radians(5)) < rigid
