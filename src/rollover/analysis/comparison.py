"""Reduced models against the full-car model on one maneuver (thesis Figs. 4.2, 4.3, 5.6)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..maneuvers.standard import Maneuver
from ..physics.road import Road
from ..sim.results import SimulationResult
from ..sim.simulate import simulate
from ..vehicle.record import Vehicle

SIGNALS = {"roll": "rad", "roll_rate": "rad/s", "ay": "m/s^2", "yaw_rate": "rad/s"}
DEFAULT_MODELS = ("full", "yaw-roll", "separated", "separated-pitch", "roll-plane")

# -- the verdict criterion (argued in docs/models.md, "When a model agrees") -----------------
#: Largest difference of the two-wheel-lift and rollover times that still agrees [s].
EVENT_TIME_TOLERANCE_S = 0.1
#: Peak roll error that always agrees [deg], whatever the reference's peak roll.
PEAK_ROLL_ERROR_DEG = 1.0
#: Peak roll error that agrees as a fraction of the reference's peak |roll|.
PEAK_ROLL_ERROR_FRACTION = 0.10
#: The events compared, in the order the reasons name them.
EVENTS = ("rollover", "two_wheel_lift")
_EVENT_WORDS = {"rollover": "rollover", "two_wheel_lift": "two-wheel lift"}

#: The columns of :meth:`Comparison.summary`, the table a terminal shows (the rest is in JSON).
SUMMARY_COLUMNS = (
    "model",
    "rms_roll_error_deg",
    "peak_roll_error_deg",
    "peak_ay_error_m_s2",
    "two_wheel_lift_s",
    "rollover_s",
    "verdict",
    "reason",
)

# column suffixes of the error table: (signal, unit suffix, scale from SI)
_ERROR_COLUMNS = (
    ("roll", "deg", math.degrees(1.0)),
    ("roll_rate", "deg_s", math.degrees(1.0)),
    ("ay", "m_s2", 1.0),
    ("yaw_rate", "deg_s", math.degrees(1.0)),
)


@dataclass(frozen=True)
class VerdictCriterion:
    """When a model's run agrees with the reference run.

    A model **agrees** only if both runs have the same events (two-wheel lift yes/no,
    rollover yes/no), each event on the same side (the sign of the roll at the event), each
    event time within ``event_time_tolerance_s`` of the reference's, and the peak roll error
    is at most ``peak_roll_error_deg`` or ``peak_roll_error_fraction`` of the reference's peak
    |roll|, whichever is larger. Otherwise it **differs**, with every failed condition named
    in the reason. A contradicting event is never "agrees", however small the roll error.

    Parameters
    ----------
    event_time_tolerance_s : float
        Largest event-time difference that agrees [s].
    peak_roll_error_deg : float
        Peak roll error that always agrees [deg].
    peak_roll_error_fraction : float
        Peak roll error that agrees as a fraction of the reference's peak |roll|.
    """

    event_time_tolerance_s: float = EVENT_TIME_TOLERANCE_S
    peak_roll_error_deg: float = PEAK_ROLL_ERROR_DEG
    peak_roll_error_fraction: float = PEAK_ROLL_ERROR_FRACTION

    def roll_error_limit_deg(self, reference_peak_roll_deg: float) -> float:
        """The peak roll error that still agrees [deg].

        Parameters
        ----------
        reference_peak_roll_deg : float
            The reference run's peak |roll| [deg].

        Returns
        -------
        float
        """
        return max(self.peak_roll_error_deg, self.peak_roll_error_fraction * abs(reference_peak_roll_deg))

    @property
    def text(self) -> str:
        """The criterion in one sentence, for tables and reports."""
        return (
            "agrees: same events (two-wheel lift, rollover) on the same side, event times within "
            f"{self.event_time_tolerance_s:g} s, peak roll error at most {self.peak_roll_error_deg:g} deg "
            f"or {100 * self.peak_roll_error_fraction:g} % of the reference's peak roll; differs otherwise"
        )


@dataclass
class Comparison:
    """Runs of several models on one maneuver and their errors against the first.

    Attributes
    ----------
    results : dict
        Model name to :class:`SimulationResult`.
    errors : pandas.DataFrame
        One row a model: RMS and peak error of each signal against the reference model
        (``rms_roll_error_deg``, ``peak_ay_error_m_s2``, ...), the events of its run
        (``two_wheel_lift_s``, ``two_wheel_lift_side``, ``rollover_s``, ``rollover_side``,
        ``countersteer_s``; times in s, NaN when absent; the side is the one the body rolls
        down toward, right for positive roll), the peak roll error that still agrees
        (``peak_roll_error_limit_deg``), and the ``verdict`` (``reference``, ``agrees`` or
        ``differs``) with its ``reason``.
    reference : str
        Name of the reference model.
    criterion : VerdictCriterion
        The criterion the verdicts follow.
    """

    results: dict[str, SimulationResult]
    errors: pd.DataFrame
    reference: str
    criterion: VerdictCriterion = field(default_factory=VerdictCriterion)

    def summary(self) -> pd.DataFrame:
        """The error table cut to :data:`SUMMARY_COLUMNS`: roll error, events, verdict, reason.

        Returns
        -------
        pandas.DataFrame
        """
        return self.errors.loc[:, list(SUMMARY_COLUMNS)]


def _on_common_grid(res: SimulationResult, t: np.ndarray, column: str) -> np.ndarray:
    df = res.table
    values = np.interp(t, df["t"].to_numpy(), df[column].to_numpy())
    # past the end of a run stopped at the roll limit, hold the last value
    return values


def event_side(res: SimulationResult, event: str) -> str | None:
    """Side the body rolls down toward at an event: ``right`` for positive roll.

    Parameters
    ----------
    res : SimulationResult
        The run.
    event : str
        ``two_wheel_lift`` or ``rollover``.

    Returns
    -------
    str or None
        ``left``, ``right``, or None when the event does not occur.
    """
    t_event = res.events.get(event)
    if t_event is None:
        return None
    roll = float(np.interp(t_event, res.table["t"].to_numpy(), res.table["roll"].to_numpy()))
    return "right" if roll > 0.0 else "left"


def verdict(
    reference: SimulationResult,
    result: SimulationResult,
    peak_roll_error_deg: float,
    criterion: VerdictCriterion | None = None,
    reference_name: str = "full car",
) -> tuple[str, str]:
    """The verdict of one run against the reference run, and why.

    Parameters
    ----------
    reference : SimulationResult
        The reference run.
    result : SimulationResult
        The run judged.
    peak_roll_error_deg : float
        Peak roll error of ``result`` against ``reference`` [deg].
    criterion : VerdictCriterion, optional
        The criterion; the module's constants by default.
    reference_name : str
        How the reasons name the reference.

    Returns
    -------
    tuple of str
        ``("agrees", reason)`` or ``("differs", reason)``; the reason of a "differs" names
        every condition that failed, contradicting events first.
    """
    criterion = criterion or VerdictCriterion()
    contradictions: list[str] = []
    timing: list[str] = []
    for event in EVENTS:
        word = _EVENT_WORDS[event]
        t_ref, t_run = reference.events.get(event), result.events.get(event)
        if t_ref is None and t_run is None:
            continue
        if t_run is None:
            contradictions.append(f"no {word} where the {reference_name} has one at {t_ref:.2f} s")
            continue
        if t_ref is None:
            contradictions.append(f"{word} at {t_run:.2f} s where the {reference_name} has none")
            continue
        side_ref, side_run = event_side(reference, event), event_side(result, event)
        if side_ref != side_run:
            contradictions.append(
                f"{word} toward the other side ({side_run}; the {reference_name} {side_ref})"
            )
        shift = t_run - t_ref
        if abs(shift) > criterion.event_time_tolerance_s:
            timing.append(
                f"{word} {abs(shift):.2f} s {'earlier' if shift < 0 else 'later'} "
                f"({t_run:.2f} s; the {reference_name} {t_ref:.2f} s)"
            )
    ref_peak = math.degrees(float(reference.table["roll"].abs().max()))
    limit = criterion.roll_error_limit_deg(ref_peak)
    reasons = contradictions + timing
    if peak_roll_error_deg > limit:
        reasons.append(f"peak roll error {peak_roll_error_deg:.2f} deg above {limit:.2f} deg")
    if reasons:
        return "differs", "; ".join(reasons)
    any_event = any(reference.events.get(e) is not None for e in EVENTS)
    same = (
        f"same events within {criterion.event_time_tolerance_s:g} s"
        if any_event
        else "no lift or rollover in either"
    )
    return "agrees", f"{same}; peak roll error {peak_roll_error_deg:.2f} deg at most {limit:.2f} deg"


def compare_models(
    vehicle: Vehicle,
    maneuver: Maneuver,
    speed: float,
    road: Road | None = None,
    models=DEFAULT_MODELS,
    duration: float | None = None,
    dt: float = 1e-3,
    criterion: VerdictCriterion | None = None,
) -> Comparison:
    """Run ``models`` on the same maneuver and compare each with the first.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : Maneuver
        Driver inputs.
    speed : float
        Entry speed [m/s].
    road : Road, optional
        Road; flat by default.
    models : sequence of str
        Model names; the first is the reference (default the full car).
    duration : float, optional
        Simulated time [s].
    dt : float
        Step (and switching interval) [s].
    criterion : VerdictCriterion, optional
        When a model agrees; :class:`VerdictCriterion` with the module's constants by default.

    Returns
    -------
    Comparison
    """
    models = list(models)
    criterion = criterion or VerdictCriterion()
    results = {m: simulate(vehicle, maneuver, speed, road, model=m, duration=duration, dt=dt) for m in models}
    ref = results[models[0]]
    ref_name = "full car" if models[0] == "full" else models[0]
    ref_peak = math.degrees(float(ref.table["roll"].abs().max()))
    # errors over the time both runs cover (a run ends early at the roll limit)
    rows = []
    for name, res in results.items():
        t_end = min(ref.table["t"].iloc[-1], res.table["t"].iloc[-1])
        t = ref.table["t"].to_numpy()
        t = t[t <= t_end]
        row: dict = {"model": name}
        for sig, unit, scale in _ERROR_COLUMNS:
            diff = _on_common_grid(res, t, sig) - _on_common_grid(ref, t, sig)
            row[f"rms_{sig}_error_{unit}"] = float(np.sqrt(np.mean(diff**2)) * scale)
            row[f"peak_{sig}_error_{unit}"] = float(np.max(np.abs(diff)) * scale)
        for event in ("two_wheel_lift", "rollover"):
            row[f"{event}_s"] = res.events[event]
            row[f"{event}_side"] = event_side(res, event)
        row["countersteer_s"] = res.events.get("countersteer")
        row["peak_roll_error_limit_deg"] = criterion.roll_error_limit_deg(ref_peak)
        if name == models[0]:
            row["verdict"], row["reason"] = "reference", "the reference run"
        else:
            row["verdict"], row["reason"] = verdict(
                ref, res, row["peak_roll_error_deg"], criterion, reference_name=ref_name
            )
        rows.append(row)
    # absent event times are NaN in the table (null in JSON)
    return Comparison(results, pd.DataFrame(rows), models[0], criterion)
