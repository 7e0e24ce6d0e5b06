"""How a run is judged (rollover.evaluation.scoring, docs/evaluation.md): the alerts and their verdicts,
the tiers' scores and first crossings, the columns both truth families give, the
roll-prediction errors and the calibration samples."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..sim import commonroad as CR
from ..units import DEG
from .scoring import RunJudgement, judge_run

HORIZONS = (0.5, 1.0, 2.0)
NEAR = 0.05  # "near the threshold": within 5 % of the critical speed
# probability thresholds of the ROC curves and the lead-time / nuisance trade-off
THRESHOLDS = (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
CALIBRATION_STEP = 0.1  # s between a run's calibration samples (the monitor runs at 100 Hz)
STEER_START = 1.0  # s: every battery maneuver starts steering here; calibration starts with it


# the design notes' margin: an alert in a run whose truth stays below this peak |LTR| is a
# nuisance; one in a run that reaches [NUISANCE_MARGIN, 1] without lifting is a near-miss alert
NUISANCE_MARGIN = 0.9


STEER_MOVING = 10 * DEG  # handwheel rate [rad/s] above which the driver is turning the wheel


def near_threshold(factor: float) -> bool:
    """Whether a speed factor lies within ``NEAR`` of the critical speed.

    Parameters
    ----------
    factor : float
        Entry speed / critical speed (NaN when the combination never rolls over).

    Returns
    -------
    bool
    """
    return bool(abs(factor - 1.0) <= NEAR + 1e-9)


def _first_crossings(t: np.ndarray, score: np.ndarray) -> dict[float, float | None]:
    """First time the score reaches each of ``THRESHOLDS`` (None when it never does)."""
    out: dict[float, float | None] = {}
    for q in THRESHOLDS:
        hit = np.flatnonzero(score >= q)
        out[q] = float(t[hit[0]]) if hit.size else None
    return out


def _peak_before(t: np.ndarray, score: np.ndarray, before: float | None) -> float:
    sel = t < before if before is not None else np.ones_like(t, dtype=bool)
    return float(np.max(score[sel])) if sel.any() else 0.0


LEVEL_RANK = {"none": 0, "caution": 1, "warning": 2}


class _AlertSides:
    """The sides the monitor names (``MonitorStatus.lift_side`` where the monitor has it):
    ``first`` at its first alert, ``at_lift`` in the alert in force at the last sample before
    the truth's lift (None without an alert then, or without a lift)."""

    def __init__(self, lift_at: float | None) -> None:
        self.first: str | None = None
        self.at_lift: str | None = None
        self._seen = False
        self._lift_at = lift_at

    def see(self, status) -> None:
        alerted = LEVEL_RANK.get(status.level, 0) >= 1
        side = getattr(status, "lift_side", None)
        side = None if side is None else str(side)
        if self._lift_at is not None and status.t < self._lift_at:
            self.at_lift = side if alerted else None
        if alerted and not self._seen:
            self._seen = True
            self.first = side


def steer_onset(t: np.ndarray, handwheel: np.ndarray, lift: float | None) -> float | None:
    """Start of the steering that leads to the lift: the start of the last handwheel movement
    (rate above ``STEER_MOVING``) at or before the lift.

    In a J-turn it is the start of the ramp; in a fishhook that lifts after the countersteer,
    the start of the countersteer.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    handwheel : numpy.ndarray
        The true handwheel angle [rad].
    lift : float or None
        The two-wheel lift [s].

    Returns
    -------
    float or None
        None without a lift or without any steering before it.
    """
    if lift is None or len(t) < 2:
        return None
    moving = np.abs(np.gradient(handwheel, t)) > STEER_MOVING
    before = np.flatnonzero(moving[: int(np.searchsorted(t, lift, side="right"))])
    if not before.size:
        return None
    k = int(before[-1])
    while k > 0 and moving[k - 1]:
        k -= 1
    return float(t[k])


def _family_columns(spec, t, truth_roll, est_roll, handwheel, ltr, lift, judged, first_warning) -> dict:
    """The columns both truth families give: family, lift side, time available, lead share,
    the roll estimate's error before the lift and the alert class by the nuisance margin."""
    lift_ltr = float(np.interp(lift, t, ltr)) if lift is not None else None
    onset = steer_onset(t, handwheel, lift)
    available = lift - onset if (lift is not None and onset is not None) else None
    lead = judged.lead_time
    before = t < lift if lift is not None else np.ones_like(t, dtype=bool)
    err = (est_roll - truth_roll)[before]
    # the same from the first steering on: the straight run-up would dilute it
    moving = np.flatnonzero(np.abs(np.gradient(handwheel, t)) > STEER_MOVING) if len(t) > 1 else []
    steering = before & (t >= t[moving[0]]) if len(moving) else before & False
    err_steering = (est_roll - truth_roll)[steering]
    peak = float(np.max(np.abs(ltr)))
    alerted = judged.first_alert is not None
    return {
        "truth_family": spec.truth,
        "truth_lift_side": CR.lift_side_of_ltr(lift_ltr),
        "steer_onset": onset,
        "time_available": available,
        "lead_share": lead / available if (lead is not None and available) else None,
        "warned_before_lift": (first_warning is not None and first_warning < lift)
        if lift is not None
        else None,
        "roll_estimate_rms_before_lift_deg": float(np.sqrt(np.mean(err**2))) / DEG if err.size else math.nan,
        "roll_estimate_rms_steering_deg": float(np.sqrt(np.mean(err_steering**2))) / DEG
        if err_steering.size
        else math.nan,
        "roll_estimate_error_at_lift_deg": float(np.interp(lift, t, est_roll - truth_roll)) / DEG
        if lift is not None
        else math.nan,
        # the design notes' margin (overrides scoring's "any alert in a run that never lifts")
        "nuisance": bool(lift is None and alerted and peak < NUISANCE_MARGIN),
        "near_miss_alert": bool(lift is None and alerted and peak >= NUISANCE_MARGIN),
    }


def _roll_errors(predicted: dict, truth: np.ndarray, peak: float, sample_dt: float) -> dict[float, float]:
    """RMS error of the roll predicted ``h`` ahead against the truth there, over the run's
    peak roll, for each horizon."""
    n = len(truth)
    errors = {}
    for h, series in predicted.items():
        shift = int(round(h / sample_dt))
        if shift >= n:
            errors[h] = math.nan
            continue
        e = series[: n - shift] - truth[shift:]
        errors[h] = float(np.sqrt(np.mean(e**2)) / peak) if peak > 0 else 0.0
    return errors


def _calibration_samples(t, p_lift, p_roll, lift, roll_t, horizon, index) -> pd.DataFrame:
    """Every ``CALIBRATION_STEP`` from the start of steer: the forecasts and what happened.

    A lift forecast counts until the lift (after it, "lift within the horizon" asks nothing);
    a rollover forecast until the rollover.
    """
    step = max(1, int(round(CALIBRATION_STEP / float(np.median(np.diff(t))))))
    k = np.arange(np.searchsorted(t, STEER_START), len(t), step)
    tk = t[k]
    out = pd.DataFrame({"run": index, "t": tk, "p_lift": p_lift[k], "p_rollover": p_roll[k]})
    lift_t = math.inf if lift is None else lift
    roll_time = math.inf if roll_t is None else roll_t
    out["lift_within_horizon"] = (lift_t > tk) & (lift_t <= tk + horizon)
    out["rollover_within_horizon"] = (roll_time > tk) & (roll_time <= tk + horizon)
    out["lift_open"] = tk < lift_t
    out["rollover_open"] = tk < roll_time
    return out


def lift_probability(status) -> float:
    """The probability of a lift within the horizon: the monitor's where it gives one, else
    the nominal prediction's lift (1 or 0).

    Parameters
    ----------
    status : MonitorStatus
        One sample's monitor status.

    Returns
    -------
    float
    """
    lift_p = getattr(status, "probability_lift", None)
    return lift_p if lift_p is not None else (1.0 if math.isfinite(status.time_to_lift) else 0.0)


def alert_columns(
    t: np.ndarray,
    levels: np.ndarray,
    p_lift: np.ndarray,
    p_roll: np.ndarray,
    lift: float | None,
    rollover: float | None,
) -> tuple[dict, RunJudgement, float | None]:
    """A run's alert columns: the first caution and warning, the verdicts, the tiers' scores
    and the first time each probability reaches each of ``THRESHOLDS``.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    levels : numpy.ndarray
        The monitor's level a sample (``LEVEL_RANK``).
    p_lift, p_roll : numpy.ndarray
        The probabilities of a lift and of a rollover within the horizon.
    lift, rollover : float or None
        The truth's two-wheel lift and rollover [s].

    Returns
    -------
    (dict, RunJudgement, float or None)
        The columns in the run table's order, the verdicts and the first warning.
    """
    first_caution = float(t[np.argmax(levels >= 1)]) if np.any(levels >= 1) else None
    first_warning = float(t[np.argmax(levels >= 2)]) if np.any(levels >= 2) else None
    judged = judge_run(lift, rollover, first_caution, first_warning)
    first_lift_p = _first_crossings(t, p_lift)
    first_roll_p = _first_crossings(t, p_roll)
    columns = {
        "first_caution": first_caution,
        "first_warning": first_warning,
        **judged.as_dict(),
        # the tiers' scores: the highest probability before the event they are meant to precede
        "caution_score": _peak_before(t, p_lift, lift),
        "warning_score": _peak_before(t, p_roll, lift),
        **{f"first_lift_p{q:g}": first_lift_p[q] for q in THRESHOLDS},
        **{f"first_rollover_p{q:g}": first_roll_p[q] for q in THRESHOLDS},
    }
    return columns, judged, first_warning
