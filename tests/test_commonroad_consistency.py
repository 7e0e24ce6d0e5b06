"""Our full car on imported CommonRoad vehicles 1-3 against CommonRoad's multibody model.

Steady cornering at 20 m/s, both models at constant road-wheel angles:
``benchmarks/commonroad_roll.py`` solves the multibody model's steady turn directly
(``vehicle_dynamics_mb`` with every derivative but the positions' and the yaw angle's zero)
and runs our full car in constant-steer holds. The script's printout is what docs/tires.md
reports; here a subset of its points, each test a few seconds.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from rollover.units import GRAVITY
from rollover.vehicle.importer import from_commonroad

pytest.importorskip("vehiclemodels")  # commonroad-vehicle-models, a test-only dependency

_SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "commonroad_roll.py"
_spec = importlib.util.spec_from_file_location("commonroad_roll", _SCRIPT)
B = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(B)

# road-wheel angles [rad]: the multibody's from 0 to about 0.6 g; ours a little further
# (our car understeers more), so that each multibody point lies inside our curve
MB_STEERS = (0.0, 0.01, 0.02, 0.03, 0.04)
OUR_STEERS = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)
VEHICLES = (1, 2, 3)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for n in VEHICLES:
        vehicle = from_commonroad(B.commonroad_file(n)).vehicle
        rigid = vehicle.with_changes(tire={"lateral_compliance": 0.0})
        out[n] = {
            "multibody": B.multibody_steady(n, B.SPEED, MB_STEERS),
            "ours": B.rollover_steady(vehicle, B.SPEED, OUR_STEERS),
            "rigid": B.rollover_steady(rigid, B.SPEED, OUR_STEERS) if n == 2 else None,
        }
    return out


@pytest.mark.parametrize("n", VEHICLES)
def test_static_wheel_loads_match(runs, n):
    mb, ours = runs[n]["multibody"][0]["fz"], runs[n]["ours"][0]["fz"]
    # CommonRoad FL, FR, RL, RR; ours FL, FR, RR, RL. Exact by the import's total-mass CG,
    # up to the two gravity constants (9.81 against 9.80665: 3.5e-4)
    for theirs, mine in ((mb[0], ours[0]), (mb[1], ours[1]), (mb[2], ours[3]), (mb[3], ours[2])):
        assert mine == pytest.approx(theirs, rel=1e-3)


@pytest.mark.parametrize("n", VEHICLES)
def test_roll_gradient_is_the_multibody_models_plus_the_axles_share(runs, n):
    theirs = B.roll_gradient(runs[n]["multibody"])
    ours = B.roll_gradient(runs[n]["ours"])
    # ours rolls more, by design of the one rigid body: its springs carry the whole load
    # transfer, including the axle masses' inertial moment m_u R_w a_y (3-7 % of the
    # multibody's sprung moment) and the compliance's moment, which in the multibody model
    # go from the axles to the tires without the springs; measured +3.8 to +6.0 %
    assert 1.0 < ours / theirs < 1.10


@pytest.mark.parametrize("n", VEHICLES)
def test_load_transfer_matches_at_the_same_lateral_acceleration(runs, n):
    ours = runs[n]["ours"]
    for q in runs[n]["multibody"][1:]:
        mine = B.ltr_at(ours, q["ay"])
        # 0.015: what the one rigid body leaves out (the axles' own roll on their tires,
        # about 1 % of the moment, and our larger roll's weight shift); the measured gap is
        # at most 0.008 up to 0.7 g, the compliance's own effect 0.07 there, and the import
        # before it (no compliance, mount h_cg - R_w) fell short by 0.057-0.079
        assert mine == pytest.approx(abs(q["ltr"]), abs=0.015), q["ay"] / GRAVITY


def test_without_the_compliance_the_load_transfer_falls_short(runs):
    # vehicle 2 (K_lt = 1.6e-5 m/N): dropping the compliance loses the narrowed track
    rigid = runs[2]["rigid"]
    top = runs[2]["multibody"][-1]
    assert abs(top["ay"]) / GRAVITY > 0.6
    assert abs(top["ltr"]) - B.ltr_at(rigid, top["ay"]) > 0.04


@pytest.mark.parametrize("n", VEHICLES)
def test_the_multibody_models_weight_arm_is_h_s_minus_r_w(n):
    # the import's mount_below_cg = m_s (h_s - R_w) / m rests on this: with K_lt = 0 the
    # multibody's steady load-transfer moment is (m_s h_s + m_u R_w) a_y + m_s g (h_s - R_w) phi
    # within 2 % (the axles' own roll on their tires: measured -0.2 to +1.7 %), while a roll
    # axis at the ground for the sprung weight (arm h_s) is 4.9-9.5 % high
    for row in B.weight_arm_residuals(n):
        assert abs(row["h_s_minus_R_w"]) < 0.02, row
        assert row["h_s"] > 0.04, row
