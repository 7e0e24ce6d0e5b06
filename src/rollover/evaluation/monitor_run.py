"""One run of our truth (:func:`run_one`): simulated, sensed, replayed through the monitor
beside two oracles, and judged."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..estimation import signals as S
from ..models import full_car as FC
from ..monitor import SENSOR_SETS, CgHeightPrior, MonitorSettings, RolloverMonitor, not_fitted
from ..monitor.inputs import log_inputs
from ..physics.sensors import with_measurements
from ..sim.fast_predictor import FastPredictor
from ..sim.handwheel_tables import N_STEER_BREAKS
from ..sim.simulate import simulate
from ..units import DEG, KMH
from .battery import Battery
from .commonroad_run import run_one_commonroad
from .judging import (
    HORIZONS,
    LEVEL_RANK,
    _AlertSides,
    _calibration_samples,
    _family_columns,
    _roll_errors,
    alert_columns,
    lift_probability,
    near_threshold,
)
from .lead_in import lead_in_prior
from .plan import RunSpec
from .truth import RunTruth, run_truth


def simplify_profile(times: np.ndarray, values: np.ndarray, breaks: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ``breaks`` breakpoints of a sampled profile, chosen greedily: each added
    point is the sample farthest from the piecewise-linear profile through the points so far.

    Parameters
    ----------
    times : numpy.ndarray
        Increasing sample times.
    values : numpy.ndarray
        The profile at those times.
    breaks : int
        Most breakpoints kept (at least 2: the two ends).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The kept times and values, in time order.
    """
    keep = [0, len(times) - 1] if len(times) > 1 else [0]
    while len(keep) < breaks:
        idx = sorted(keep)
        error = np.abs(values - np.interp(times, times[idx], values[idx]))
        worst = int(np.argmax(error))
        if error[worst] <= 1e-9:
            break
        keep.append(worst)
    idx = sorted(keep)
    return times[idx], values[idx]


def _informed_prediction(predictor, state, hw_t, hw, t_now, horizon, bank) -> bool:
    """Whether the nominal model, started from the true state and told the driver's actual
    handwheel over the horizon, predicts a two-wheel lift within it (its roll trajectory
    stays in the predictor)."""
    sel = (hw_t >= t_now - 1e-9) & (hw_t <= t_now + horizon + 1e-9)
    times, angles = simplify_profile(hw_t[sel] - t_now, hw[sel], N_STEER_BREAKS)
    times[0] = 0.0
    _, t_lift, _ = predictor.predict_profile(state, times, angles, bank)
    return math.isfinite(t_lift)


def run_one(spec: RunSpec, battery: Battery) -> tuple[dict, pd.DataFrame]:
    """Simulate, sense and monitor one run, and judge it.

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Duration, monitor settings and mismatch ranges.

    Returns
    -------
    (dict, pandas.DataFrame)
        The run's row (events, alerts, verdicts, scores, prediction errors, the drawn
        mismatch) and its calibration samples (``t``, the probabilities of lift and of
        rollover within the horizon, and whether each happened within the horizon).
    """
    if spec.truth == "commonroad":
        return run_one_commonroad(spec, battery)
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0})
    truth = run_truth(spec, battery)
    res = simulate(
        truth.vehicle, truth.maneuver, spec.speed, truth.road, duration=truth.duration, record_interval=0.01
    )
    draw = truth.draw
    log = with_measurements(res.table, seed=spec.seed, mounting=None if draw.is_nominal else draw.mounting())
    # a car without some sensors: their columns are not in its log (issue 15, the production set)
    log = log.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
    lead = lead_in_prior(spec, battery) if battery.lead_in != "none" and settings.cg_height_online else None
    mon = RolloverMonitor(truth.nominal, settings, cg_height_prior=lead)
    start_cg_height = mon.cg_height  # what the predictors take at the run's start
    replay = _replay(mon, log, truth, res.events, settings, spec.bank)
    row = _row(spec, truth, res, log, replay)
    if battery.lead_in != "none":
        row.update(_lead_in_columns(truth, lead, start_cg_height))
    lift, roll_t = res.events["two_wheel_lift"], res.events["rollover"]
    samples = _calibration_samples(
        replay.t, replay.p_lift, replay.p_roll, lift, roll_t, settings.horizon, spec.index
    )
    return row, samples


@dataclass
class _Replay:
    """The monitor and the two oracles over a run's log, sample by sample."""

    t: np.ndarray
    p_roll: np.ndarray
    p_lift: np.ndarray
    levels: np.ndarray
    est_roll: np.ndarray
    predicted: dict
    informed_roll: dict
    oracle_first: float | None
    informed_first: float | None
    alert_side: _AlertSides


def _replay(mon, log: pd.DataFrame, truth: RunTruth, events: dict, settings, bank: float) -> _Replay:
    """Replay the monitor over the log; beside it the oracle (the nominal model from the true
    state, the handwheel held) and the informed oracle (the true state and the driver's actual
    future handwheel, the nominal model: what no predictor on the nominal vehicle can beat)."""
    nominal = truth.nominal
    t = log["t"].to_numpy()
    z_all = S.measurement_matrix(log)
    n = len(t)
    steps = {h: int(round(h / settings.dt)) for h in HORIZONS}
    rp = _Replay(
        t=t,
        p_roll=np.zeros(n),
        p_lift=np.zeros(n),
        levels=np.zeros(n, dtype=np.int8),
        est_roll=np.zeros(n),
        predicted={h: np.full(n, np.nan) for h in HORIZONS},
        informed_roll={h: np.full(n, np.nan) for h in HORIZONS},
        oracle_first=None,
        informed_first=None,
        alert_side=_AlertSides(events["two_wheel_lift"]),
    )
    oracle = FastPredictor(nominal, settings.horizon, settings.dt, settings.method, settings.model)
    true_states = log[list(FC.STATE_NAMES)].to_numpy()
    true_handwheel = log["handwheel"].to_numpy()
    informed = FastPredictor(nominal, settings.horizon, settings.dt, settings.method, settings.model)
    hw_t = np.arange(0.0, t[-1] + settings.horizon + 0.01, 0.01)
    hw = truth.maneuver.handwheel(hw_t, events.get("countersteer"))
    for k, inputs in zip(range(n), log_inputs(log), strict=True):
        s = mon.update(float(t[k]), z_all[k], inputs)
        rp.alert_side.see(s)
        rp.p_roll[k] = s.probability
        rp.p_lift[k] = lift_probability(s)
        rp.levels[k] = LEVEL_RANK[s.level]
        rp.est_roll[k] = s.roll
        if rp.oracle_first is None:
            ttr, _, _ = oracle.predict(true_states[k], float(true_handwheel[k]), bank)
            if math.isfinite(ttr):
                rp.oracle_first = float(t[k])
        lifts = _informed_prediction(informed, true_states[k], hw_t, hw, float(t[k]), settings.horizon, bank)
        if rp.informed_first is None and lifts:
            rp.informed_first = float(t[k])
        for h, i in steps.items():
            rp.informed_roll[h][k] = informed.roll[min(i, informed.rows - 1)]
        pred = mon.predictor
        for h, i in steps.items():
            rp.predicted[h][k] = pred.roll[min(i, pred.rows - 1)]
    return rp


def _row(spec: RunSpec, truth: RunTruth, res, log: pd.DataFrame, rp: _Replay) -> dict:
    """The run's row: the run, the truth's events, the monitor's alerts and verdicts, the
    oracles, the prediction errors and the drawn mismatch."""
    t = rp.t
    roll = log["roll"].to_numpy()
    lift, roll_t = res.events["two_wheel_lift"], res.events["rollover"]
    alerts, judged, first_warning = alert_columns(t, rp.levels, rp.p_lift, rp.p_roll, lift, roll_t)
    peak = float(np.max(np.abs(roll)))
    sample_dt = float(np.median(np.diff(t)))
    errors = _roll_errors(rp.predicted, roll, peak, sample_dt)
    informed_errors = _roll_errors(rp.informed_roll, roll, peak, sample_dt)
    handwheel = log["handwheel"].to_numpy()
    return {
        "index": spec.index,
        "kind": spec.kind,
        "vehicle": truth.nominal.name,
        "maneuver": spec.maneuver,
        "bank_deg": spec.bank / DEG,
        "speed_kmh": spec.speed / KMH,
        "speed_factor": spec.speed_factor,
        "near_threshold": near_threshold(spec.speed_factor),
        "seed": spec.seed,
        "mismatched": spec.mismatched,
        "two_wheel_lift": lift,
        "rollover": roll_t,
        "peak_abs_ltr": float(np.max(np.abs(res.table["ltr"].to_numpy()))),
        "peak_roll_deg": peak / DEG,
        **alerts,
        "oracle_first_prediction": rp.oracle_first,
        "informed_oracle_first_lift": rp.informed_first,
        **{f"roll_error_{h:g}s": errors[h] for h in HORIZONS},
        **{f"informed_oracle_roll_error_{h:g}s": informed_errors[h] for h in HORIZONS},
        "roll_estimate_rms_deg": float(np.sqrt(np.mean((rp.est_roll - roll) ** 2))) / DEG,
        **_family_columns(
            spec, t, roll, rp.est_roll, handwheel, log["ltr"].to_numpy(), lift, judged, first_warning
        ),
        "first_alert_side": rp.alert_side.first,
        "alert_side_at_lift": rp.alert_side.at_lift,
        **truth.draw.as_dict(),
    }


def _lead_in_columns(truth: RunTruth, lead: CgHeightPrior | None, start_cg_height: float) -> dict:
    """The lead-in's CG-height and mass estimates beside the truth's (a battery with a lead-in)."""
    pitch = lead.pitch_cg_height if lead is not None else None
    mass = lead.mass if lead is not None else None
    return {
        "truth_cg_height_m": truth.vehicle.body.cg_height,
        "lead_in_cg_height_m": lead.cg_height if lead is not None else math.nan,
        "lead_in_cg_height_sigma_m": lead.sigma if lead is not None else math.nan,
        "lead_in_updates": lead.updates if lead is not None else 0,
        "lead_in_pitch_cg_height_m": math.nan if pitch is None else pitch,
        "lead_in_mass_kg": math.nan if mass is None else mass,
        "truth_mass_kg": truth.vehicle.body.mass,
        "start_cg_height_m": start_cg_height,
    }
