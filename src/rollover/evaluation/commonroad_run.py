"""One run of the commonroad truth (:func:`run_one_commonroad`): CommonRoad's multibody model,
its production-sensor log and the monitor on our importer's vehicle."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..estimation import signals as S
from ..maneuvers import standard as M
from ..monitor import MonitorSettings, RolloverMonitor
from ..sim import commonroad as CR
from ..units import DEG, KMH, MPH
from .battery import Battery
from .judging import (
    HORIZONS,
    LEVEL_RANK,
    STEER_START,
    _AlertSides,
    _calibration_samples,
    _family_columns,
    _roll_errors,
    alert_columns,
    lift_probability,
)
from .normal_driving import build as build_normal
from .plan import RunSpec, _scenario


def run_one_commonroad(spec: RunSpec, battery: Battery) -> tuple[dict, pd.DataFrame]:
    """One run of the commonroad truth: CommonRoad's multibody model through the maneuver, its
    production-sensor log, the monitor on our importer's vehicle, judged as :func:`run_one`.

    No oracle columns: the oracles start our model from the truth's state, which the
    multibody model's 29 states are not.

    Parameters
    ----------
    spec : RunSpec
        The run (``truth = "commonroad"``).
    battery : Battery
        Duration and monitor settings.

    Returns
    -------
    (dict, pandas.DataFrame)
        The run's row and its calibration samples, as :func:`run_one`.
    """
    number = spec.commonroad_vehicle
    vehicle = CR.monitor_vehicle(number)
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0})
    man, duration = _maneuver(spec, vehicle, battery)
    run = CR.simulate_commonroad(number, man, spec.speed, duration=duration)
    log = CR.sensor_log(run, seed=spec.seed)
    mon = RolloverMonitor(vehicle, settings)
    t = log["t"].to_numpy()
    truth = log["roll"].to_numpy()
    alert_side = _AlertSides(run.events["two_wheel_lift"])
    predicted, p_roll, p_lift, levels, est_roll, est_ltr = _replay(mon, log, settings, alert_side)
    lift = run.events["two_wheel_lift"]
    alerts, judged, first_warning = alert_columns(t, levels, p_lift, p_roll, lift, None)
    peak = float(np.max(np.abs(truth)))
    errors = _roll_errors(predicted, truth, peak, float(np.median(np.diff(t))))
    row = {
        "index": spec.index,
        "kind": spec.kind,
        "vehicle": vehicle.name,
        "maneuver": spec.maneuver,
        "direction": spec.direction,
        "amplitude_a": spec.amplitude,
        "reference_angle_deg": CR.reference_handwheel_angle(number) / DEG,
        "bank_deg": 0.0,
        "speed_kmh": spec.speed / KMH,
        "speed_mph": spec.speed / MPH,
        "speed_factor": math.nan,
        "near_threshold": False,
        "seed": spec.seed,
        "mismatched": False,
        "two_wheel_lift": lift,
        "rollover": None,
        "countersteer": run.events["countersteer"],
        "truth_completed": run.completed,
        "peak_abs_ltr": float(np.max(np.abs(run.table["ltr"].to_numpy()))),
        "peak_roll_deg": peak / DEG,
        **alerts,
        **{f"roll_error_{h:g}s": errors[h] for h in HORIZONS},
        "roll_estimate_rms_deg": float(np.sqrt(np.mean((est_roll - truth) ** 2))) / DEG,
        **_family_columns(
            spec,
            t,
            truth,
            est_roll,
            log["handwheel"].to_numpy(),
            log["ltr"].to_numpy(),
            lift,
            judged,
            first_warning,
        ),
        "first_alert_side": alert_side.first,
        "alert_side_at_lift": alert_side.at_lift,
        # our model's |LTR| at the monitor's estimate when the truth lifts (the spread of the
        # truth families the lift margin is calibrated on, ``MonitorSettings.lift_margin``)
        "monitor_ltr_at_lift": float(abs(np.interp(lift, t, est_ltr))) if lift is not None else math.nan,
        "monitor_peak_ltr": float(np.max(np.abs(est_ltr))),
    }
    samples = _calibration_samples(t, p_lift, p_roll, lift, None, settings.horizon, spec.index)
    return row, samples


def _maneuver(spec: RunSpec, vehicle, battery: Battery) -> tuple:
    """The run's maneuver and duration: a normal-driving scenario steered for the vehicle file
    (as in our family's normal driving), or the fishhook or J-turn at the run's multiple of the
    truth's 0.3 g angle."""
    if spec.kind == "normal":
        sc = _scenario(spec.maneuver)
        return build_normal(vehicle, sc), sc.duration
    amplitude = spec.amplitude * CR.reference_handwheel_angle(spec.commonroad_vehicle)
    if spec.maneuver == "fishhook":
        man = M.fishhook(amplitude, start=STEER_START, direction=spec.direction)
    else:
        man = M.j_turn(amplitude, start=STEER_START, direction=spec.direction)
    return man, battery.duration


def _replay(mon, log: pd.DataFrame, settings, alert_side: _AlertSides) -> tuple:
    """The monitor over the log (no inputs: the multibody model's log has none): the
    predicted roll at each horizon, the probabilities, levels, roll and LTR estimates."""
    t = log["t"].to_numpy()
    z_all = S.measurement_matrix(log)
    n = len(t)
    steps = {h: int(round(h / settings.dt)) for h in HORIZONS}
    predicted = {h: np.full(n, np.nan) for h in HORIZONS}
    p_roll, p_lift = np.zeros(n), np.zeros(n)
    levels = np.zeros(n, dtype=np.int8)
    est_roll = np.zeros(n)
    est_ltr = np.zeros(n)
    for k in range(n):
        s = mon.update(float(t[k]), z_all[k], None)
        alert_side.see(s)
        est_ltr[k] = s.ltr
        p_roll[k] = s.probability
        p_lift[k] = lift_probability(s)
        levels[k] = LEVEL_RANK[s.level]
        est_roll[k] = s.roll
        for h, i in steps.items():
            predicted[h][k] = mon.predictor.roll[min(i, mon.predictor.rows - 1)]
    return predicted, p_roll, p_lift, levels, est_roll, est_ltr
