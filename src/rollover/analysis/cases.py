"""Thesis chapter 5, Cases I-V, as set up there -- and the same cases with our improvements.

Set-up (thesis ch. 5): 90 km/h, coasting; the turn starts at 4 s; the sensors (longitudinal
speed, lateral acceleration, suspension deflections) are on from 0 to 5 s and off after;
from 5 s the predictor runs alone from the estimate at 5 s with the handwheel held; the
driver holds the handwheel from 5 to 8 s and changes it at 8 s (back to straight over
0.5 s), which the predictor cannot know. Ten seconds in all. The truth is the integrated
yaw-roll model (Cases I-IV) or the full car (Case V).

- Case I: smooth turn on a flat road (4 A at 100 deg/s, A the 0.3 g reference angle);
- Case II: quick turn on a flat road (6 A at 720 deg/s, countersteered 0.6 s later, so the
  steering is settled before the sensors go off);
- Case III: Case I's turn on a road banked -25 deg, the bank known to the system;
- Case IV: Case III with the bank left out of the estimator and predictor;
- Case V: Case I with the full car as truth.

The turn is to the right, towards the high side of the -25 deg bank. The amplitudes are
ours (the thesis does not print them) and were chosen so that the repaired thesis sedan
gives the thesis's outcomes: docs/errata.md, C1.

*Thesis* system: the switching observer (yaw EKF + roll EKF) and the integrated yaw-roll
predictor. *Ours*: the monitor (full-car EKF with all the default sensors and the online
bank estimate, no map) and the full-car predictor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..estimation import signals as S
from ..estimation.model_observers import ThesisSwitchingObserver
from ..maneuvers import standard as M
from ..models import full_car as FC
from ..models import separated as SEP
from ..physics.params import pack
from ..physics.road import Road
from ..physics.sensors import with_measurements
from ..sim.prediction import full_state_from_separated
from ..sim.simulate import simulate
from ..standards.procedures import reference_steer_angle
from ..units import DEG, KMH
from ..vehicle.record import Vehicle

SPEED = 90 * KMH
SENSORS_OFF = 5.0
STEER_CHANGE = 8.0
DURATION = 10.0
TURN = 4.0


@dataclass(frozen=True)
class Case:
    """One thesis case.

    Parameters
    ----------
    name : str
        Roman numeral.
    description : str
        One line.
    amplitude : float
        Handwheel amplitude in multiples of the 0.3 g reference angle.
    rate : float
        Handwheel rate [deg/s].
    countersteer_after : float or None
        Countersteer to the same amplitude this long after the turn starts [s].
    bank : float
        Road bank [deg].
    truth : str
        Truth model.
    bank_modelled : bool
        Whether the thesis system knows the bank.
    thesis_outcome : str
        What the thesis reports.
    """

    name: str
    description: str
    amplitude: float
    rate: float
    countersteer_after: float | None
    bank: float
    truth: str
    bank_modelled: bool
    thesis_outcome: str


CASES = (
    Case(
        "I", "smooth turn, flat road", 4.0, 100.0, None, 0.0, "yaw-roll", True, "no rollover; predicted well"
    ),
    Case("II", "quick turn, flat road", 6.0, 720.0, 0.6, 0.0, "yaw-roll", True, "rollover; predicted"),
    Case(
        "III", "smooth turn, -25 deg bank", 4.0, 100.0, None, -25.0, "yaw-roll", True, "rollover; predicted"
    ),
    Case(
        "IV",
        "smooth turn, -25 deg bank, bank not modelled",
        4.0,
        100.0,
        None,
        -25.0,
        "yaw-roll",
        False,
        "rollover; prediction fails",
    ),
    Case(
        "V",
        "Case I with the full car as truth",
        4.0,
        100.0,
        None,
        0.0,
        "full",
        True,
        "yaw-roll system fails to estimate",
    ),
)


def case_maneuver(case: Case, reference: float) -> M.Maneuver:
    """The case's handwheel profile (to the right).

    Parameters
    ----------
    case : Case
        The case.
    reference : float
        The vehicle's 0.3 g reference handwheel angle [rad].

    Returns
    -------
    Maneuver
    """
    a = case.amplitude * reference
    ramp = a / (case.rate * DEG)
    if case.countersteer_after is None:
        times = [0.0, TURN, TURN + ramp, STEER_CHANGE, STEER_CHANGE + 0.5, DURATION]
        values = [0.0, 0.0, -a, -a, 0.0, 0.0]
    else:
        c = TURN + case.countersteer_after
        times = [0.0, TURN, TURN + ramp, c, c + 2 * ramp, STEER_CHANGE, STEER_CHANGE + 0.5, DURATION]
        values = [0.0, 0.0, -a, -a, a, a, 0.0, 0.0]
    return M.Maneuver(
        f"case {case.name}", steer=M.profile(times, values), duration=DURATION, speed_hold=False
    )


def _estimate(case: Case, vehicle: Vehicle, log: pd.DataFrame, ours: bool):
    """Run the estimator over the sensor window; returns (estimates, full-car state, bank)."""
    rows = log[log["t"] <= SENSORS_OFF + 1e-9]
    z_all = S.measurement_matrix(rows)
    out = []
    if ours:  # the monitor itself: full-car EKF, online bank estimate, no map
        from ..monitor import RolloverMonitor

        monitor = RolloverMonitor(vehicle)
        for t, z in zip(rows["t"].to_numpy(), z_all, strict=True):
            status = monitor.update(float(t), z)
            x = monitor.observer.full_state()
            out.append((t, x[FC.ROLL], x[FC.ROLL_RATE], x[FC.YAW], x[FC.YAW_RATE], z[S.AY], status.bank))
        state, bank = monitor.observer.full_state(), monitor.status.bank
    else:
        obs = ThesisSwitchingObserver(vehicle)
        z_all[:, S.YAW_RATE] = np.nan  # the thesis's three sensors only
        z_all[:, S.ROLL_RATE] = np.nan
        bank = case.bank * DEG if case.bank_modelled else 0.0
        for t, z in zip(rows["t"].to_numpy(), z_all, strict=True):
            obs.step(float(t), z, bank)
            x = obs.full
            out.append((t, x[SEP.ROLL], x[SEP.ROLL_RATE], x[SEP.YAW], x[SEP.YAW_RATE], z[S.AY], bank))
        state = full_state_from_separated(obs.full, pack(vehicle))
    table = pd.DataFrame(out, columns=["t", "roll", "roll_rate", "yaw", "yaw_rate", "ay", "bank"])
    return table, state, bank


def run_case(case: Case, vehicle: Vehicle, seed: int = 0, ours: bool = False) -> dict:
    """Simulate the truth, run the estimator 0-5 s and the predictor from 5 s.

    Parameters
    ----------
    case : Case
        The case.
    vehicle : Vehicle
        The vehicle.
    seed : int
        Sensor-noise seed.
    ours : bool
        Our system (EKF + bank estimate + full-car predictor) instead of the thesis's.

    Returns
    -------
    dict
        ``truth`` and ``system`` tables, the verdicts and the errors.
    """
    reference = reference_steer_angle(vehicle)
    man = case_maneuver(case, reference)
    road = Road.constant(bank=case.bank * DEG)
    truth = simulate(vehicle, man, SPEED, road, model=case.truth, duration=DURATION, dt=1e-3, record_every=10)
    log = with_measurements(truth.table, seed=seed)
    est, state, bank = _estimate(case, vehicle, log, ours)
    model = "full" if ours else "yaw-roll"
    x0 = state
    handwheel = float(log.loc[log["t"] <= SENSORS_OFF + 1e-9, "meas_handwheel"].iloc[-1])
    held = M.Maneuver.held(handwheel, duration=DURATION - SENSORS_OFF)
    pred = simulate(
        vehicle,
        held,
        0.0,
        Road.constant(bank=bank),
        model=model,
        x0=x0,
        duration=DURATION - SENSORS_OFF,
        dt=1e-3,
        record_every=10,
        scheme="monolithic",
    )
    p = pred.table.assign(t=pred.table["t"] + SENSORS_OFF)
    # lateral acceleration as the body-fixed accelerometer sees it, in all three sources
    predicted = p[["t", "roll", "roll_rate", "yaw", "yaw_rate", "ay_body"]].rename(columns={"ay_body": "ay"})
    system = pd.concat([est, predicted.assign(bank=bank)], ignore_index=True)
    tt = truth.table
    window = (p["t"] > SENSORS_OFF) & (p["t"] <= STEER_CHANGE)
    truth_roll = np.interp(p["t"][window], tt["t"], tt["roll"])
    err = p["roll"][window].to_numpy() - truth_roll
    # stop comparing where either trajectory has passed the tip angle
    valid = (np.abs(truth_roll) < vehicle.critical_roll) & (
        np.abs(p["roll"][window].to_numpy()) < vehicle.critical_roll
    )
    est_truth = np.interp(est["t"], tt["t"], tt["roll"])
    critical = vehicle.critical_roll
    predicted_t = p["t"][np.abs(p["roll"]) >= critical]
    return {
        "case": case.name,
        "system": "ours" if ours else "thesis",
        "rolled_over": truth.events["rollover"] is not None,
        "rollover_time": truth.events["rollover"],
        "predicted_rollover": bool(len(predicted_t)),
        "predicted_rollover_time": float(predicted_t.iloc[0]) if len(predicted_t) else None,
        "estimation_rms_deg": float(np.sqrt(np.mean((est["roll"] - est_truth) ** 2)) / DEG),
        "prediction_rms_deg": float(np.sqrt(np.mean(err[valid] ** 2)) / DEG) if valid.any() else math.nan,
        "bank_used_deg": bank / DEG,
        "truth": tt,
        "output": system,
    }


def verdict(row: dict) -> str:
    """``correct`` when the system's rollover call matches the truth, else ``wrong``.

    Parameters
    ----------
    row : dict
        From :func:`run_case`.

    Returns
    -------
    str
    """
    return "correct" if row["rolled_over"] == row["predicted_rollover"] else "wrong"


def run_cases(vehicle: Vehicle, seed: int = 0, names=None) -> tuple[pd.DataFrame, dict]:
    """Every case with the thesis's system and ours.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (the repaired thesis sedan by default in the CLI).
    seed : int
        Sensor-noise seed.
    names : iterable of str, optional
        Cases to run; all by default.

    Returns
    -------
    (pandas.DataFrame, dict)
        The table (one row a case and system) and the raw results by (case, system).
    """
    rows, raw = [], {}
    for case in CASES:
        if names is not None and case.name not in names:
            continue
        for ours in (False, True):
            r = run_case(case, vehicle, seed, ours)
            r["truth_model"] = case.truth
            raw[(case.name, r["system"])] = r
            rows.append(
                {
                    "case": case.name,
                    "description": case.description,
                    "system": r["system"],
                    "thesis_outcome": case.thesis_outcome,
                    "rolled_over": r["rolled_over"],
                    "predicted_rollover": r["predicted_rollover"],
                    "verdict": verdict(r),
                    "rollover_time": r["rollover_time"],
                    "predicted_rollover_time": r["predicted_rollover_time"],
                    "estimation_rms_deg": r["estimation_rms_deg"],
                    "prediction_rms_5_8s_deg": r["prediction_rms_deg"],
                    "bank_used_deg": r["bank_used_deg"],
                }
            )
    return pd.DataFrame(rows), raw
