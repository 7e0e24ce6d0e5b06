"""A battery's figures from its run table and calibration samples: :func:`summarise` (over all
runs, by mismatch and by truth family), :func:`battery_metrics` (one set of runs), the
nuisance margin's classes, the reliability rows and the threshold trade-off."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .battery import TRUTHS
from .judging import HORIZONS, NUISANCE_MARGIN, THRESHOLDS
from .scoring import auc, brier_score, reliability, roc_curve

NEAR_LOW, NEAR_HIGH = 0.8, 0.97  # speed factors of the no-lift runs just below the threshold


def _rate(mask: pd.Series) -> float | None:
    return float(mask.mean()) if len(mask) else None


def _quantile(values: np.ndarray, q: float) -> float | None:
    return float(np.percentile(values, q)) if values.size else None


def summarise(runs: pd.DataFrame, samples: pd.DataFrame | None = None) -> dict:
    """Battery figures from the per-run table (and the calibration samples).

    Parameters
    ----------
    runs : pandas.DataFrame
        One row a run (:func:`run_one` rows).
    samples : pandas.DataFrame, optional
        Calibration samples of the runs (:func:`run_one`); without them no Brier score.

    Returns
    -------
    dict
        snake_case keys, times ending in ``_s``; rates, scores and the roll-prediction errors
        (relative to the run's peak roll, at horizons named in ms) are dimensionless. The
        figures over all runs, then ``by_mismatch`` with the same figures for the nominal and
        the mismatched truth, and ``by_truth_family`` with them for each truth family in the
        table (``ours``, ``commonroad``; a table without ``truth_family`` is ours).

        Nuisance by margin (the design notes): ``nuisance_rate`` is the share of the runs that
        never lift and stay below a peak |LTR| of ``NUISANCE_MARGIN`` (``below_margin_runs``)
        with an alert; ``near_miss_alert_rate`` the share of those that reach
        [``NUISANCE_MARGIN``, 1] without lifting (``near_miss_runs``) with one;
        ``no_lift_alert_rate`` the share of all no-lift runs with one.
    """
    out = battery_metrics(runs, samples)
    if "mismatched" in runs and runs["mismatched"].nunique() > 1:
        out["by_mismatch"] = {}
        for label, flag in (("nominal", False), ("mismatched", True)):
            sel = runs[runs["mismatched"] == flag]
            sub = None if samples is None else samples[samples["run"].isin(sel["index"])]
            out["by_mismatch"][label] = battery_metrics(sel, sub)
    family = runs["truth_family"] if "truth_family" in runs else pd.Series("ours", index=runs.index)
    out["by_truth_family"] = {}
    for label in TRUTHS:
        sel = runs[family == label]
        if len(sel):
            sub = None if samples is None else samples[samples["run"].isin(sel["index"])]
            out["by_truth_family"][label] = battery_metrics(sel, sub)
    return out


def _times(values: pd.Series) -> pd.Series:
    """Event times as floats, NaN where absent (None or NaN)."""
    return pd.to_numeric(values, errors="coerce").astype(float)


def margin_classes(runs: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The no-lift threshold runs split by the nuisance margin.

    Parameters
    ----------
    runs : pandas.DataFrame
        Run rows with ``two_wheel_lift`` and ``peak_abs_ltr``.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        The runs that never lift with a peak |LTR| below ``NUISANCE_MARGIN`` (an alert there
        is a nuisance), and those that never lift with a peak in [``NUISANCE_MARGIN``, 1]
        (an alert there is a near-miss alert; a peak of exactly 1 without a lift event counts
        here: the lift is the event, not the ratio).
    """
    no_lift = runs[_times(runs["two_wheel_lift"]).isna()]
    peak = no_lift["peak_abs_ltr"].astype(float)
    return no_lift[peak < NUISANCE_MARGIN], no_lift[peak >= NUISANCE_MARGIN]


def battery_metrics(runs: pd.DataFrame, samples: pd.DataFrame | None) -> dict:
    """The figures of one set of runs (:func:`summarise` gives them over all runs and by group).

    Parameters
    ----------
    runs : pandas.DataFrame
        Run rows (:func:`rollover.evaluation.run_one`).
    samples : pandas.DataFrame or None
        Their calibration samples; without them no Brier score or reliability.

    Returns
    -------
    dict
        Counts, detection, lead-time, nuisance and normal-driving figures, the Brier scores and
        reliability tables, the tiers' AUCs, the trade-off, the oracles' figures and the
        roll-prediction errors (:func:`summarise`).
    """
    kind = runs["kind"] if "kind" in runs else pd.Series("threshold", index=runs.index)
    thr = runs[kind == "threshold"]
    normal = runs[kind == "normal"]
    lifted = thr[thr["two_wheel_lift"].notna()]
    rolled = thr[thr["rollover"].notna()]
    no_lift = thr[thr["two_wheel_lift"].isna()]
    lift_only = lifted[lifted["rollover"].isna()]
    near = no_lift[
        (no_lift["speed_factor"] >= NEAR_LOW - 1e-9) & (no_lift["speed_factor"] <= NEAR_HIGH + 1e-9)
    ]
    lead = lifted["lead_time"].dropna().to_numpy(dtype=float)
    below, near_miss = margin_classes(thr)
    below_alerted = below["first_alert"].notna()
    near_alerted = near_miss["first_alert"].notna()
    out = {
        "runs": int(len(runs)),
        "threshold_runs": int(len(thr)),
        "lift_runs": int(len(lifted)),
        "rollover_runs": int(len(rolled)),
        "no_lift_runs": int(len(no_lift)),
        "no_lift_runs_near_threshold": int(len(near)),
        "near_threshold_runs": int(thr["near_threshold"].sum()) if "near_threshold" in thr else None,
        "tip_up_detection_rate": _rate(lifted["tip_up_detected"].astype(bool)) if len(lifted) else None,
        "rollover_warned_before_lift_rate": _rate(rolled["rollover_warned_before_lift"].astype(bool))
        if len(rolled)
        else None,
        "rollover_warned_before_rollover_rate": _rate(rolled["rollover_warned_before_rollover"].astype(bool))
        if len(rolled)
        else None,
        "lead_time_median_s": _quantile(lead, 50),
        "lead_time_p5_s": _quantile(lead, 5),
        "nuisance_rate": _rate(below_alerted) if len(below) else None,
        "nuisance_runs": int(below_alerted.sum()),
        "below_margin_runs": int(len(below)),
        "nuisance_peak_abs_ltr": [round(float(v), 3) for v in below.loc[below_alerted, "peak_abs_ltr"]],
        "near_miss_alert_rate": _rate(near_alerted) if len(near_miss) else None,
        "near_miss_alert_runs": int(near_alerted.sum()),
        "near_miss_runs": int(len(near_miss)),
        "near_miss_peak_abs_ltr": [round(float(v), 3) for v in near_miss.loc[near_alerted, "peak_abs_ltr"]],
        "no_lift_alert_rate": _rate(no_lift["first_alert"].notna()) if len(no_lift) else None,
        "over_warning_rate": _rate(lift_only["over_warning"].astype(bool)) if len(lift_only) else None,
        "normal_driving_runs": int(len(normal)),
        "normal_driving_alerts": int(normal["first_alert"].notna().sum()) if len(normal) else 0,
        "normal_driving_peak_abs_ltr": float(normal["peak_abs_ltr"].max()) if len(normal) else None,
        **_family_figures(lifted, thr),
    }
    if samples is not None and len(samples):
        out.update(_calibration_figures(samples))
    if len(lifted) and len(no_lift):
        out["caution_auc"] = auc(roc_curve(thr["caution_score"], thr["two_wheel_lift"].notna()))
    if len(rolled) and len(thr) > len(rolled):
        out["warning_auc"] = auc(roc_curve(thr["warning_score"], thr["rollover"].notna()))
    out["tradeoff"] = _tradeoff(thr)
    out.update(_oracle_figures(thr, lifted, rolled, below))
    return out


def _calibration_figures(samples: pd.DataFrame) -> dict:
    """Brier scores and reliability tables of the samples still open (before the event)."""
    lift_s = samples[samples["lift_open"]]
    roll_s = samples[samples["rollover_open"]]
    return {
        "brier_score": brier_score(roll_s["p_rollover"], roll_s["rollover_within_horizon"]),
        "brier_score_lift": brier_score(lift_s["p_lift"], lift_s["lift_within_horizon"]),
        "calibration_samples": int(len(roll_s)),
        "reliability_rollover": _reliability_rows(roll_s, "p_rollover", "rollover_within_horizon"),
        "reliability_lift": _reliability_rows(lift_s, "p_lift", "lift_within_horizon"),
    }


def _oracle_figures(
    thr: pd.DataFrame, lifted: pd.DataFrame, rolled: pd.DataFrame, below: pd.DataFrame
) -> dict:
    """The oracles' lead times and nuisance rates, and the roll-prediction errors (the
    monitor's and the informed oracle's) at each horizon."""
    out: dict = {}
    if "oracle_first_prediction" in thr and len(lifted):
        oracle_lead = (lifted["two_wheel_lift"] - lifted["oracle_first_prediction"]).dropna().to_numpy(float)
        out["oracle_lead_time_median_s"] = _quantile(oracle_lead, 50)
        out["oracle_nuisance_rate"] = _rate(below["oracle_first_prediction"].notna()) if len(below) else None
    if "informed_oracle_first_lift" in thr and len(lifted):
        informed = thr["informed_oracle_first_lift"]
        informed_lead = (lifted["two_wheel_lift"] - informed[lifted.index]).dropna().to_numpy(float)
        out["informed_oracle_tip_up_detection_rate"] = _rate(
            (lifted["two_wheel_lift"] - informed[lifted.index]).fillna(-1.0) > 0.0
        )
        out["informed_oracle_lead_time_median_s"] = _quantile(informed_lead, 50)
        out["informed_oracle_lead_time_p5_s"] = _quantile(informed_lead, 5)
        out["informed_oracle_nuisance_rate"] = _rate(informed[below.index].notna()) if len(below) else None
    for h in HORIZONS:
        col = f"roll_error_{h:g}s"
        ms = int(round(h * 1000))
        if col in thr:
            out[f"roll_prediction_error_{ms}ms_median"] = float(thr[col].median()) if len(thr) else None
            out[f"roll_prediction_error_{ms}ms_rollover_runs_median"] = (
                float(rolled[col].median()) if len(rolled) else None
            )
        informed_col = f"informed_oracle_{col}"
        if informed_col in thr and len(rolled):
            out[f"informed_oracle_roll_prediction_error_{ms}ms_rollover_runs_median"] = float(
                rolled[informed_col].median()
            )
    return out


def _family_figures(lifted: pd.DataFrame, thr: pd.DataFrame) -> dict:
    """Figures of the runs that lift which both truth families give: warnings before the
    lift, the lead as a share of the time available, the lift side named, the roll error."""
    lift_t = _times(lifted["two_wheel_lift"])
    out: dict = {
        "tip_up_warned_before_lift_rate": _rate((_times(lifted["first_warning"]) < lift_t).fillna(False))
        if len(lifted)
        else None
    }
    if "lead_share" in lifted:
        share = _times(lifted["lead_share"]).dropna().to_numpy(float)
        available = _times(lifted["time_available"]).dropna().to_numpy(float)
        out["lead_share_median"] = _quantile(share, 50)
        out["time_available_median_s"] = _quantile(available, 50)
    if "first_alert_side" in lifted and "truth_lift_side" in lifted:
        named = lifted["first_alert_side"].notna()
        # None while the monitor names no side (before MonitorStatus.lift_side exists)
        out["lift_side_named_rate"] = (
            _rate((lifted["first_alert_side"] == lifted["truth_lift_side"]) & named)
            if len(lifted) and named.any()
            else None
        )
        if "alert_side_at_lift" in lifted:
            # a fishhook's first alert may name the first steer's side, whose lift did not
            # come; the alert in force at the lift names the side that lifted
            out["lift_side_at_lift_rate"] = _rate(lifted["alert_side_at_lift"] == lifted["truth_lift_side"])
        out["lift_side_runs"] = {
            side: int((lifted["truth_lift_side"] == side).sum()) for side in ("left", "right")
        }
    if "roll_estimate_rms_before_lift_deg" in thr:
        rms = thr["roll_estimate_rms_before_lift_deg"].astype(float).dropna().to_numpy()
        out["roll_estimate_rms_before_lift_median_deg"] = _quantile(rms, 50)
        out["roll_estimate_rms_before_lift_p95_deg"] = _quantile(rms, 95)
    if "roll_estimate_rms_steering_deg" in thr:
        rms = thr["roll_estimate_rms_steering_deg"].astype(float).dropna().to_numpy()
        out["roll_estimate_rms_steering_median_deg"] = _quantile(rms, 50)
        out["roll_estimate_rms_steering_p95_deg"] = _quantile(rms, 95)
        at_lift = lifted["roll_estimate_error_at_lift_deg"].astype(float).dropna().to_numpy()
        out["roll_estimate_error_at_lift_median_deg"] = _quantile(at_lift, 50)
    return out


def _reliability_rows(samples: pd.DataFrame, p_col: str, o_col: str) -> list[dict]:
    """Reliability bins, each with the number of distinct runs that fall in it."""
    table = reliability(samples[p_col], samples[o_col].astype(bool), bins=10)
    index = np.minimum((samples[p_col].to_numpy() * 10).astype(int), 9)
    run_ids = samples["run"].to_numpy()
    runs_in = [int(np.unique(run_ids[index == b]).size) for b in range(10)]
    rows = []
    for b, r in table.iterrows():
        rows.append(
            {
                "low": float(r["low"]),
                "high": float(r["high"]),
                "samples": int(r["runs"]),
                "runs": runs_in[b],
                "mean_predicted": None if math.isnan(r["mean_predicted"]) else float(r["mean_predicted"]),
                "observed": None if math.isnan(r["observed"]) else float(r["observed"]),
            }
        )
    return rows


def _tradeoff(thr: pd.DataFrame) -> list[dict]:
    """Per threshold of each tier: detection, lead time and false alerts, if it were the level."""
    lifted = thr[thr["two_wheel_lift"].notna()]
    rolled = thr[thr["rollover"].notna()]
    below, near_miss = margin_classes(thr)
    rows = []
    for q in THRESHOLDS:
        col = f"first_lift_p{q:g}"
        if col not in thr:
            break
        first = lifted[col]
        lead = (lifted["two_wheel_lift"] - first).dropna().to_numpy(float)
        warned = rolled[f"first_rollover_p{q:g}"]
        rows.append(
            {
                "threshold": q,
                "tip_up_detection_rate": _rate((first < lifted["two_wheel_lift"]).fillna(False))
                if len(lifted)
                else None,
                "lead_time_median_s": _quantile(lead, 50),
                "lead_time_p5_s": _quantile(lead, 5),
                "nuisance_rate": _rate(below[col].notna()) if len(below) else None,
                "near_miss_alert_rate": _rate(near_miss[col].notna()) if len(near_miss) else None,
                "rollover_warned_before_lift_rate": _rate((warned < rolled["two_wheel_lift"]).fillna(False))
                if len(rolled)
                else None,
                "warning_nuisance_rate": _rate(
                    thr.loc[thr["rollover"].isna(), f"first_rollover_p{q:g}"].notna()
                ),
            }
        )
    return rows
