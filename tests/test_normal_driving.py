"""Normal-driving scenarios reach their lateral acceleration and stay safe (the truth never lifts)."""

from __future__ import annotations

import numpy as np
import pytest

from rollover import load_vehicle, simulate
from rollover.evaluation.normal_driving import build, scenarios, sine_steer
from rollover.units import GRAVITY


@pytest.mark.parametrize("vehicle_name", ["tall_suv", "thesis"])
def test_every_scenario_reaches_its_target_and_never_lifts(vehicle_name):
    vehicle = load_vehicle(vehicle_name)
    kinds = set()
    for sc in scenarios():
        kinds.add(sc.kind)
        res = simulate(
            vehicle, build(vehicle, sc), sc.speed, sc.road, duration=sc.duration, dt=1e-3, record_every=10
        )
        peak_ay = float(np.max(np.abs(res.table["ay"])))
        if sc.kind in ("double lane change", "slalom"):
            assert peak_ay == pytest.approx(sc.target_ay, rel=0.03), sc.name
        assert peak_ay <= 0.65 * GRAVITY, sc.name  # hard but safe: up to about 0.6 g
        assert res.events["two_wheel_lift"] is None, sc.name
        assert float(np.max(np.abs(res.table["ltr"]))) < 0.8, sc.name
    assert kinds == {"double lane change", "slalom", "highway curve", "brake in curve"}


def test_lane_change_steers_out_and_back():
    man = sine_steer(0.5, 2.0, pause=1.0)
    t = np.linspace(0, man.duration, 2001)
    hw = man.handwheel(t)
    assert hw.max() == pytest.approx(0.5, rel=1e-3) and hw.min() == pytest.approx(-0.5, rel=1e-3)
    assert abs(hw[-1]) < 1e-12
    # the first lane change's net steer is zero (a full sine), as is the second's
    assert abs(np.trapezoid(hw, t)) < 1e-4  # (the test grid does not hit every table point)
    assert np.all(hw[(t > 3.0) & (t < 4.0)] == pytest.approx(0.0, abs=1e-12))  # straight in the pause
