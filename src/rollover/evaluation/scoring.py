"""How a monitor's alerts and probabilities are judged against the truth of a run.

The definitions are the project's (the design notes, docs/evaluation.md):

- an *alert* is a ``caution`` (two-wheel lift likely within the horizon) or a ``warning``
  (rollover likely);
- *tip-up detection*: in a run whose truth lifts two wheels, the first alert comes before the
  lift; the *lead time* is the lift time minus the first alert;
- *rollover detection*: in a run that rolls over, the first warning comes before the two-wheel
  lift (so that an intervention can still act), and in any case before the rollover;
- a *nuisance alert* is any alert in a run whose truth never lifts two wheels;
- *over-warning* is a warning in a run that lifts but does not roll over (not a nuisance: the
  car did lift).

Probabilities are judged by the Brier score and a reliability table (predicted probability
against the observed frequency, by bin), thresholds by ROC curves and their area.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd


def _time(value: float | None) -> float | None:
    """None for an absent event (None or NaN), else the time as a float."""
    if value is None:
        return None
    value = float(value)
    return None if math.isnan(value) else value


@dataclass(frozen=True)
class RunJudgement:
    """The verdicts on one run.

    Attributes
    ----------
    lifted : bool
        The truth lifted two wheels of one side.
    rolled_over : bool
        The truth rolled over.
    first_alert : float or None
        Time of the first caution or warning [s].
    tip_up_detected : bool or None
        First alert before the lift; None in a run that does not lift.
    rollover_warned_before_lift : bool or None
        First warning before the lift; None in a run that does not roll over.
    rollover_warned_before_rollover : bool or None
        First warning before the rollover; None in a run that does not roll over.
    lead_time : float or None
        Lift time minus the first alert [s] (negative: the alert came late); None without
        a lift or without an alert.
    warning_lead_time : float or None
        Lift time minus the first warning [s] in a run that rolls over.
    nuisance : bool
        An alert in a run that never lifts.
    over_warning : bool
        A warning in a run that lifts but does not roll over.
    """

    lifted: bool
    rolled_over: bool
    first_alert: float | None
    tip_up_detected: bool | None
    rollover_warned_before_lift: bool | None
    rollover_warned_before_rollover: bool | None
    lead_time: float | None
    warning_lead_time: float | None
    nuisance: bool
    over_warning: bool

    def as_dict(self) -> dict:
        """The judgement as a plain dict (one row of a run table).

        Returns
        -------
        dict
        """
        return asdict(self)


def judge_run(
    two_wheel_lift: float | None,
    rollover: float | None,
    first_caution: float | None,
    first_warning: float | None,
) -> RunJudgement:
    """Judge one run's alerts against its truth.

    Parameters
    ----------
    two_wheel_lift : float or None
        The truth's two-wheel lift time [s]; None (or NaN) when it never lifts.
    rollover : float or None
        The truth's rollover time [s]; None (or NaN) when it does not roll over.
    first_caution : float or None
        First sample whose level was caution *or higher* [s] (the monitor raises its level
        through caution, but a warning without a caution counts as an alert too).
    first_warning : float or None
        First sample at warning [s].

    Returns
    -------
    RunJudgement

    Raises
    ------
    ValueError
        For a rollover without a lift (the model always lifts before it rolls over).
    """
    lift, roll = _time(two_wheel_lift), _time(rollover)
    caution, warning = _time(first_caution), _time(first_warning)
    if roll is not None and lift is None:
        raise ValueError("a run that rolls over must lift two wheels first (two_wheel_lift is None)")
    alerts = [a for a in (caution, warning) if a is not None]
    first_alert = min(alerts) if alerts else None
    lifted, rolled = lift is not None, roll is not None
    return RunJudgement(
        lifted=lifted,
        rolled_over=rolled,
        first_alert=first_alert,
        tip_up_detected=(first_alert is not None and first_alert < lift) if lifted else None,
        rollover_warned_before_lift=(warning is not None and warning < lift) if rolled else None,
        rollover_warned_before_rollover=(warning is not None and warning < roll) if rolled else None,
        lead_time=lift - first_alert if (lifted and first_alert is not None) else None,
        warning_lead_time=lift - warning if (rolled and warning is not None) else None,
        nuisance=(not lifted) and first_alert is not None,
        over_warning=lifted and not rolled and warning is not None,
    )


def _check_probabilities(probability, outcome) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(probability, dtype=float)
    o = np.asarray(outcome, dtype=float)
    if p.shape != o.shape or p.ndim != 1:
        raise ValueError(f"probability and outcome must be 1-D of one length, got {p.shape} and {o.shape}")
    if p.size == 0:
        raise ValueError("no probabilities to score")
    if not np.all(np.isfinite(p)) or np.any((p < 0) | (p > 1)):
        raise ValueError("probabilities must be finite and in [0, 1]")
    if not np.all((o == 0) | (o == 1)):
        raise ValueError("outcomes must be 0 or 1 (False or True)")
    return p, o


def brier_score(probability, outcome) -> float:
    """Mean squared difference between predicted probability and outcome (0 is perfect).

    Parameters
    ----------
    probability : array_like
        Predicted probabilities in [0, 1].
    outcome : array_like of bool
        What happened.

    Returns
    -------
    float
    """
    p, o = _check_probabilities(probability, outcome)
    return float(np.mean((p - o) ** 2))


def reliability(probability, outcome, bins: int = 10) -> pd.DataFrame:
    """Reliability table: predicted probability against observed frequency, by bin.

    The bins are equal-width on [0, 1] (deciles for ``bins=10``); the last bin includes 1.

    Parameters
    ----------
    probability : array_like
        Predicted probabilities in [0, 1].
    outcome : array_like of bool
        What happened.
    bins : int
        Number of bins.

    Returns
    -------
    pandas.DataFrame
        One row a bin: ``low``, ``high``, ``runs``, ``mean_predicted``, ``observed``
        (NaN in empty bins), ``gap`` = observed - mean predicted.
    """
    if not (isinstance(bins, int) and bins >= 1):
        raise ValueError(f"bins must be a positive integer, got {bins!r}")
    p, o = _check_probabilities(probability, outcome)
    index = np.minimum((p * bins).astype(int), bins - 1)
    rows = []
    for b in range(bins):
        sel = index == b
        n = int(sel.sum())
        mean_p = float(p[sel].mean()) if n else math.nan
        observed = float(o[sel].mean()) if n else math.nan
        rows.append(
            {
                "low": b / bins,
                "high": (b + 1) / bins,
                "runs": n,
                "mean_predicted": mean_p,
                "observed": observed,
                "gap": observed - mean_p,
            }
        )
    return pd.DataFrame(rows)


def roc_curve(score, label) -> pd.DataFrame:
    """Receiver operating characteristic of a score that should be high where label is true.

    Parameters
    ----------
    score : array_like
        Higher means "more likely positive" (e.g. the peak probability of a run, or minus
        its earliest time to rollover); NaN counts as the lowest score.
    label : array_like of bool
        The truth.

    Returns
    -------
    pandas.DataFrame
        ``threshold``, ``false_positive_rate``, ``true_positive_rate``, from the strictest
        threshold (nothing positive) to the loosest (everything positive).
    """
    s = np.asarray(score, dtype=float)
    y = np.asarray(label, dtype=bool)
    if s.shape != y.shape or s.ndim != 1 or s.size == 0:
        raise ValueError("score and label must be non-empty 1-D arrays of one length")
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    if n_pos == 0 or n_neg == 0:
        raise ValueError("an ROC curve needs both positive and negative runs")
    s = np.where(np.isnan(s), -np.inf, s)
    thresholds = np.unique(s)[::-1]
    rows = [{"threshold": math.inf, "false_positive_rate": 0.0, "true_positive_rate": 0.0}]
    for th in thresholds:
        positive = s >= th
        rows.append(
            {
                "threshold": float(th),
                "false_positive_rate": float((positive & ~y).sum() / n_neg),
                "true_positive_rate": float((positive & y).sum() / n_pos),
            }
        )
    return pd.DataFrame(rows)


def auc(roc: pd.DataFrame) -> float:
    """Area under an ROC curve by the trapezoid rule (0.5: chance, 1: perfect).

    Parameters
    ----------
    roc : pandas.DataFrame
        :func:`roc_curve` output.

    Returns
    -------
    float
    """
    fpr = np.concatenate([roc["false_positive_rate"].to_numpy(), [1.0]])
    tpr = np.concatenate([roc["true_positive_rate"].to_numpy(), [1.0]])
    return float(np.sum(np.diff(fpr) * 0.5 * (tpr[1:] + tpr[:-1])))
