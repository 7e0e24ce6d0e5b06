"""Scenario batteries: does the monitor warn before the wheels lift, and never otherwise?

A battery is vehicles x maneuvers x banks x speeds x sensor-noise seeds x model mismatch,
plus a set of normal-driving runs. Speeds are factors of each (vehicle, maneuver, bank)
combination's *critical speed* -- the lowest entry speed at which the nominal vehicle rolls
over, found by bisection -- so most runs lie near the threshold on both sides. Each run
simulates the truth (the nominal vehicle, or with ``mismatch`` one drawn from the seed:
payload, CG, inertia, stiffness, tires, road friction, IMU mounting; rollover.mismatch),
adds the sensors, and replays the monitor, which keeps the nominal vehicle, over the log.

What a run is judged by (rollover.scoring, docs/evaluation.md): tip-up detection (first
alert before the two-wheel lift) and its lead time; rollover detection (first *warning*
before the lift); nuisance alerts (any alert in a run that never lifts) and over-warning (a
warning in a run that lifts but does not roll over); normal-driving alerts; the calibration
of the monitor's probabilities (Brier score and reliability, sampled every
``CALIBRATION_STEP`` from the start of steer); ROC curves of each tier over its threshold;
and the roll-prediction error at horizon tau, the RMS over samples of (nominal predicted
roll at t + tau) - (true roll at t + tau), relative to the run's peak |roll|.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from . import maneuvers as M
from . import truth_commonroad as CR
from .engine import EngineError, Task, run_many
from .errors import RolloverError
from .estimation import signals as S
from .mismatch import MismatchDraw, MismatchError, MismatchSpec
from .mismatch import draw as mismatch_draw
from .models import full_car as FC
from .monitor import SENSOR_SETS, CgHeightPrior, MonitorSettings, RolloverMonitor, not_fitted
from .monitor.inputs import log_inputs
from .normal_driving import LEAD_IN_SPEED, lead_in, scenarios, stop_and_go
from .normal_driving import build as build_normal
from .prediction import N_STEER_BREAKS, FastPredictor
from .procedures import MANEUVERS, build
from .road import Road
from .scoring import auc, brier_score, judge_run, reliability, roc_curve
from .sensors import with_measurements
from .simulate import simulate
from .units import DEG, KMH, MPH
from .vehicle import load_vehicle

HORIZONS = (0.5, 1.0, 2.0)
NEAR = 0.05  # "near the threshold": within 5 % of the critical speed
# probability thresholds of the ROC curves and the lead-time / nuisance trade-off
THRESHOLDS = (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
CALIBRATION_STEP = 0.1  # s between a run's calibration samples (the monitor runs at 100 Hz)
STEER_START = 1.0  # s: every battery maneuver starts steering here; calibration starts with it
NEAR_LOW, NEAR_HIGH = 0.8, 0.97  # speed factors of the no-lift runs just below the threshold
# the design notes' margin: an alert in a run whose truth stays below this peak |LTR| is a
# nuisance; one in a run that reaches [NUISANCE_MARGIN, 1] without lifting is a near-miss alert
NUISANCE_MARGIN = 0.9
TRUTHS = ("ours", "commonroad")  # the truth families (the design notes): our full car, CommonRoad's MB
COMMONROAD_MANEUVERS = ("fishhook", "j-turn")
DIRECTIONS = ("left", "right")
STEER_MOVING = 10 * DEG  # handwheel rate [rad/s] above which the driver is turning the wheel
# the road friction of the mismatch needs the road to carry friction (rollover.road)
_ROAD_HAS_FRICTION = "friction" in Road.constant.__code__.co_varnames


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


LEAD_INS = ("none", "normal", "speed-change")  # the battery's lead-in drives
LEAD_IN_MIN, LEAD_IN_MAX = 5.0, 600.0  # s: the lead-in's length


class BatteryError(RolloverError, ValueError):
    """An invalid battery description."""


@dataclass(frozen=True)
class Battery:
    """A scenario battery.

    Parameters
    ----------
    vehicles : tuple of str
        Presets or TOML files.
    maneuvers : tuple of str
        Maneuver names (``rollover.procedures.MANEUVERS``), at their standard amplitudes.
    banks : tuple of float
        Road banks [deg].
    speed_factors : tuple of float
        Entry speeds as factors of the combination's critical speed.
    seeds : tuple of int
        Sensor-noise seeds.
    duration : float
        Simulated time a run [s].
    min_speed, max_speed : float
        Search range of the critical speed [m/s]; a combination that does not roll over
        below ``max_speed`` is left out (and listed in the summary).
    monitor : dict
        Monitor settings (``rollover.monitor.MonitorSettings`` fields).
    mismatch : tuple of bool
        The mismatch axis: each threshold and normal-driving run once for every entry, the
        truth the nominal vehicle (False) or one drawn from the run's seed (True).
    mismatch_factors : dict
        The mismatch ranges (``rollover.mismatch.MismatchSpec.from_dict``; a factor set to
        ``false`` is off); the defaults of ``MismatchSpec`` when empty.
    normal_driving : bool
        Add the normal-driving runs (``rollover.normal_driving.scenarios()``) per vehicle.
    normal_seeds : tuple of int
        Seeds of the normal-driving runs.
    sensor_set : str
        The monitor's sensors (``rollover.monitor.SENSOR_SETS``): ``full`` (every channel) or
        ``production`` (the ESC cluster: no suspension or tilt sensors).
    lead_in : str
        ``"none"``, ``"normal"`` or ``"speed-change"``: before each run the same truth drives
        ``lead_in_s`` of ordinary driving (:func:`rollover.normal_driving.lead_in`; with
        ``"speed-change"`` followed by a straight slow-down and speed-up,
        :func:`rollover.normal_driving.stop_and_go`), its log runs through the monitor's
        estimators and, with ``cg_height_online``, the CG-height estimate and its sigma start
        the run's monitor (:func:`lead_in_prior`); without it the monitor keeps the file's CG
        height and the lead-in is not driven.
    lead_in_s : float
        Length of the lead-in drive [s], in [``LEAD_IN_MIN``, ``LEAD_IN_MAX``].
    truth : str
        The truth family (``TRUTHS``): ``"ours"`` (our full car, the vehicles above, the
        critical-speed grid) or ``"commonroad"`` (CommonRoad's multibody model,
        :mod:`rollover.truth_commonroad`, over ``commonroad_vehicles`` x maneuvers x
        ``amplitudes`` x ``commonroad_speeds`` x ``directions`` x seeds, the monitor told the
        vehicle our importer makes of the same file; no mismatch draw, no normal driving, no
        lead-in, the production sensors).
    commonroad_vehicles : tuple of int
        CommonRoad vehicle numbers (1-3) of a ``"commonroad"`` battery.
    amplitudes : tuple of float
        Handwheel amplitudes of a ``"commonroad"`` battery, as multiples of the truth's 0.3 g
        reference angle A (:func:`rollover.truth_commonroad.reference_handwheel_angle`).
    commonroad_speeds : tuple of float
        Entry speeds of a ``"commonroad"`` battery [m/s].
    directions : tuple of str
        Sides of the first steer of a ``"commonroad"`` battery (``"left"``, ``"right"``).
    """

    vehicles: tuple = ("tall_suv", "thesis")
    maneuvers: tuple = ("fishhook", "j-turn")
    banks: tuple = (0.0, 4.0)
    speed_factors: tuple = (0.8, 0.85, 0.9, 0.95, 0.97, 0.99, 1.01, 1.03, 1.05, 1.1, 1.2)
    seeds: tuple = (1, 2, 3, 4)
    duration: float = 6.0
    min_speed: float = 10.0
    max_speed: float = 40.0
    monitor: dict = field(default_factory=dict)
    mismatch: tuple = (False, True)
    mismatch_factors: dict = field(default_factory=dict)
    normal_driving: bool = True
    normal_seeds: tuple = (1, 2)
    sensor_set: str = "full"
    lead_in: str = "none"
    lead_in_s: float = 30.0
    truth: str = "ours"
    commonroad_vehicles: tuple = (1,)
    amplitudes: tuple = (3.0, 4.0, 5.0, 6.5)
    commonroad_speeds: tuple = tuple(v * MPH for v in (30.0, 40.0, 50.0, 60.0))
    directions: tuple = ("left",)

    def __post_init__(self) -> None:
        if self.truth not in TRUTHS:
            raise BatteryError(f"truth must be one of {', '.join(map(repr, TRUTHS))}, got {self.truth!r}")
        if self.truth == "commonroad":
            self._check_commonroad()
        if self.lead_in not in LEAD_INS:
            raise BatteryError(
                f"lead_in must be one of {', '.join(map(repr, LEAD_INS))}, got {self.lead_in!r}"
            )
        v = self.lead_in_s
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
            or not LEAD_IN_MIN <= v <= LEAD_IN_MAX
        ):
            raise BatteryError(
                f"lead_in_s must be a number of seconds in [{LEAD_IN_MIN:g}, {LEAD_IN_MAX:g}], got {v!r}"
            )
        if self.sensor_set not in SENSOR_SETS:
            raise BatteryError(f"sensor_set must be one of {', '.join(SENSOR_SETS)}, got {self.sensor_set!r}")
        if not self.mismatch or any(not isinstance(m, bool) for m in self.mismatch):
            raise BatteryError(f"mismatch must be a non-empty list of true/false, got {self.mismatch!r}")
        try:
            MismatchSpec.from_dict(dict(self.mismatch_factors))
        except MismatchError as exc:
            raise BatteryError(f"[mismatch_factors]: {exc}") from exc

    def _check_commonroad(self) -> None:
        for n in self.commonroad_vehicles:
            if isinstance(n, bool) or not isinstance(n, int) or n not in CR.VEHICLE_NUMBERS:
                raise BatteryError(
                    f"commonroad_vehicles must be among {', '.join(map(str, CR.VEHICLE_NUMBERS))}, got {n!r}"
                )
        for name in self.maneuvers:
            if name not in COMMONROAD_MANEUVERS:
                raise BatteryError(
                    "maneuvers of the commonroad truth must be among "
                    f"{', '.join(map(repr, COMMONROAD_MANEUVERS))}, got {name!r}"
                )
        for d in self.directions:
            if d not in DIRECTIONS:
                raise BatteryError(f"directions must be among {', '.join(map(repr, DIRECTIONS))}, got {d!r}")
        for key, values in (("amplitudes_a", self.amplitudes), ("speeds_mph", self.commonroad_speeds)):
            if not values or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0
                for v in values
            ):
                raise BatteryError(
                    f"{key} must be a non-empty list of positive numbers, got {list(values)!r}"
                )
        if tuple(self.mismatch) != (False,):
            raise BatteryError(
                "mismatch must be [false] with the commonroad truth "
                "(the truth already differs from the monitor's model)"
            )
        if self.lead_in != "none":
            raise BatteryError('lead_in must be "none" with the commonroad truth')
        if self.sensor_set != "production":
            raise BatteryError(
                'sensor_set must be "production" with the commonroad truth (its log has no other sensors)'
            )

    @property
    def mismatch_spec(self) -> MismatchSpec:
        """The mismatch ranges of the battery."""
        return MismatchSpec.from_dict(dict(self.mismatch_factors))

    @property
    def size(self) -> int:
        """Number of runs (threshold runs of the combinations that roll over, at most, and
        normal-driving runs; a commonroad battery's grid)."""
        if self.truth == "commonroad":
            normal = len(commonroad_scenarios()) * len(self.normal_seeds) if self.normal_driving else 0
            return len(self.commonroad_vehicles) * (
                len(self.maneuvers)
                * len(self.amplitudes)
                * len(self.commonroad_speeds)
                * len(self.directions)
                * len(self.seeds)
                + normal
            )
        threshold = (
            len(self.vehicles)
            * len(self.maneuvers)
            * len(self.banks)
            * len(self.speed_factors)
            * len(self.seeds)
        )
        normal = len(self.vehicles) * len(scenarios()) * len(self.normal_seeds) if self.normal_driving else 0
        return (threshold + normal) * len(self.mismatch)

    @classmethod
    def from_toml(cls, path: str | Path) -> Battery:
        """Read a battery from a TOML file (docs/battery-format.md).

        Keys, every one optional (the default battery's value otherwise):

        - ``vehicles``: list of presets or vehicle TOML files;
        - ``maneuvers``: list of maneuver names (``rollover.procedures.MANEUVERS``);
        - ``banks_deg`` (or ``banks``): road banks [deg];
        - ``speed_factors``: entry speeds as factors of each combination's critical speed;
        - ``seeds``: sensor-noise seeds (integers);
        - ``duration_s`` (or ``duration``): simulated time a run [s];
        - ``min_speed_kmh``, ``max_speed_kmh``: search range of the critical speed [km/h];
        - ``[monitor]``: ``rollover.monitor.MonitorSettings`` fields;
        - ``lead_in`` (``"none"``, ``"normal"`` or ``"speed-change"``) and ``lead_in_s``: the
          drive before each run (:attr:`Battery.lead_in`); ``lead_in_s`` needs a lead-in;
        - ``truth``: ``"ours"`` (default) or ``"commonroad"``; with ``"commonroad"``:
          ``commonroad_vehicles`` (numbers 1-3), ``amplitudes_a`` (multiples of the truth's
          0.3 g angle), ``speeds_mph`` and ``directions``, and ``mismatch``, ``normal_driving``
          and ``sensor_set`` default to ``[false]``, ``false`` and ``"production"``; the keys
          of our family's grid (``vehicles``, ``banks_deg``, ``speed_factors``, the
          critical-speed range) are refused there, and the commonroad keys without it.

        The old ``min_speed`` / ``max_speed`` (m/s) are refused with a message naming the new
        keys, so a speed's unit is never guessed.

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        Battery

        Raises
        ------
        BatteryError
            An unknown or renamed key, a value of the wrong kind, an empty battery, an unknown
            maneuver or bad monitor settings; the message names the file.
        """
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise BatteryError(f"{path}: not valid TOML: {exc}") from exc
        if not data:
            # an empty file is almost surely a mistake: the default battery is over 200 runs
            raise BatteryError(
                f"{path}: the battery file is empty; leave out --battery for the default battery"
            )
        for old in ("min_speed", "max_speed"):
            if old in data:
                raise BatteryError(
                    f"{path}: {old} is gone (it was in m/s); give {old}_kmh in km/h, e.g. "
                    f"{old}_kmh = {float(data[old]) / KMH:g}"
                    if isinstance(data[old], (int, float))
                    else f"{path}: {old} is gone (it was in m/s); give {old}_kmh in km/h"
                )
        keys = {
            "vehicles": "vehicles",
            "maneuvers": "maneuvers",
            "banks_deg": "banks",
            "banks": "banks",
            "speed_factors": "speed_factors",
            "seeds": "seeds",
            "duration_s": "duration",
            "duration": "duration",
            "min_speed_kmh": "min_speed",
            "max_speed_kmh": "max_speed",
            "monitor": "monitor",
            "mismatch": "mismatch",
            "mismatch_factors": "mismatch_factors",
            "normal_driving": "normal_driving",
            "normal_seeds": "normal_seeds",
            "sensor_set": "sensor_set",
            "lead_in": "lead_in",
            "lead_in_s": "lead_in_s",
            "truth": "truth",
            "commonroad_vehicles": "commonroad_vehicles",
            "amplitudes_a": "amplitudes",
            "speeds_mph": "commonroad_speeds",
            "directions": "directions",
        }
        unknown = sorted(set(data) - set(keys))
        if unknown:
            raise BatteryError(
                f"{path}: unknown battery key(s) {', '.join(unknown)}; known: {', '.join(sorted(keys))}"
            )
        truth = data.get("truth", "ours")
        if truth not in TRUTHS:
            raise BatteryError(f"{path}: truth must be one of {', '.join(map(repr, TRUTHS))}, got {truth!r}")
        ours_only = ("vehicles", "banks_deg", "banks", "speed_factors", "min_speed_kmh", "max_speed_kmh")
        commonroad_only = ("commonroad_vehicles", "amplitudes_a", "speeds_mph", "directions")
        for key in ours_only if truth == "commonroad" else commonroad_only:
            if key in data:
                family, instead = (
                    ("ours", "commonroad_vehicles, amplitudes_a, speeds_mph and directions")
                    if truth == "commonroad"
                    else ("commonroad", 'truth = "commonroad"')
                )
                raise BatteryError(
                    f"{path}: {key} is a key of the {family} truth; with truth = {truth!r} use {instead}"
                )
        kwargs: dict = {}
        if truth == "commonroad":
            kwargs.update(mismatch=(False,), normal_driving=False, sensor_set="production")
        for key, value in data.items():
            name = keys[key]
            if name in kwargs and name not in ("mismatch", "normal_driving", "sensor_set"):
                raise BatteryError(f"{path}: {name} given twice (as {key} and its other spelling)")
            if name in (
                "vehicles",
                "maneuvers",
                "banks",
                "speed_factors",
                "seeds",
                "mismatch",
                "normal_seeds",
                "commonroad_vehicles",
                "amplitudes",
                "commonroad_speeds",
                "directions",
            ):
                if not isinstance(value, list):
                    raise BatteryError(f"{path}: {key} must be a list, got {value!r}")
                if name == "commonroad_speeds":
                    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
                        raise BatteryError(f"{path}: speeds_mph must be a list of numbers, got {value!r}")
                    value = [float(v) * MPH for v in value]
                value = tuple(value)
            elif name in ("monitor", "mismatch_factors"):
                if not isinstance(value, dict):
                    raise BatteryError(f"{path}: [{key}] must be a table")
            elif name in ("sensor_set", "lead_in", "truth"):
                if not isinstance(value, str):
                    raise BatteryError(f"{path}: {key} must be a string, got {value!r}")
            elif name == "normal_driving":
                if not isinstance(value, bool):
                    raise BatteryError(f"{path}: normal_driving must be true or false, got {value!r}")
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise BatteryError(f"{path}: {key} must be a finite number, got {value!r}")
                value = float(value) * KMH if key.endswith("_kmh") else float(value)
            kwargs[name] = value
        if "lead_in_s" in kwargs and kwargs.get("lead_in", "none") == "none":
            raise BatteryError(
                f'{path}: lead_in_s needs lead_in = "normal" or "speed-change" (without it: no lead-in)'
            )
        try:
            battery = cls(**kwargs)
        except BatteryError as exc:
            raise BatteryError(f"{path}: {exc}") from exc
        if battery.size == 0:
            raise BatteryError(f"{path}: the battery has no runs")
        if battery.truth == "ours" and not 0 < battery.min_speed < battery.max_speed:
            raise BatteryError(
                f"{path}: needs 0 < min_speed_kmh < max_speed_kmh, got {battery.min_speed / KMH:g} and "
                f"{battery.max_speed / KMH:g} km/h"
            )
        for name in battery.maneuvers:
            if name not in MANEUVERS:
                raise BatteryError(f"{path}: unknown maneuver {name!r}")
        try:
            MonitorSettings.from_dict(battery.monitor)  # fail early on bad monitor settings
        except ValueError as exc:
            raise BatteryError(f"{path}: [monitor]: {exc}") from exc
        return battery


def _rolls_over(vehicle, maneuver: str, bank: float, speed: float, duration: float) -> bool:
    man = build(maneuver, vehicle, speed)
    res = simulate(vehicle, man, speed, Road.constant(bank=bank), duration=duration)
    return res.events["rollover"] is not None


def critical_speed(vehicle, maneuver: str, bank: float, battery: Battery, tol: float = 0.05) -> float | None:
    """Lowest entry speed [m/s] at which the truth rolls over (bisection), None if none.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : str
        Maneuver name.
    bank : float
        Road bank [rad].
    battery : Battery
        Supplies the search range and run duration.
    tol : float
        Speed tolerance [m/s].

    Returns
    -------
    float or None
    """
    lo, hi = battery.min_speed, battery.max_speed
    if not _rolls_over(vehicle, maneuver, bank, hi, battery.duration):
        return None
    if _rolls_over(vehicle, maneuver, bank, lo, battery.duration):
        return lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if _rolls_over(vehicle, maneuver, bank, mid, battery.duration):
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True)
class RunSpec:
    """One run of a battery.

    Parameters
    ----------
    index : int
        Position in the battery (the output's row order).
    kind : str
        ``threshold`` (a maneuver near the critical speed) or ``normal`` (normal driving).
    vehicle : str
        Preset or file of the nominal vehicle.
    maneuver : str
        Maneuver name, or the normal-driving scenario's name.
    bank : float
        Road bank [rad] (threshold runs; a normal-driving scenario brings its own road).
    speed : float
        Entry speed [m/s].
    seed : int
        Sensor-noise and mismatch seed.
    speed_factor : float
        Entry speed / critical speed (NaN for normal driving).
    mismatched : bool
        Whether the truth is drawn away from the nominal vehicle.
    truth : str
        The truth family (``TRUTHS``).
    amplitude : float
        Handwheel amplitude as a multiple of the truth's 0.3 g angle (commonroad runs; NaN
        for ours, whose maneuvers are at their standard amplitudes).
    direction : str
        Side of the first steer.
    commonroad_vehicle : int
        CommonRoad vehicle number (commonroad runs; 0 for ours).
    """

    index: int
    kind: str
    vehicle: str
    maneuver: str
    bank: float
    speed: float
    seed: int
    speed_factor: float
    mismatched: bool
    truth: str = "ours"
    amplitude: float = math.nan
    direction: str = "left"
    commonroad_vehicle: int = 0


@lru_cache(maxsize=32)
def _vehicle(name: str):
    return load_vehicle(name)


def commonroad_scenarios() -> list:
    """The normal-driving scenarios the commonroad truth can drive.

    CommonRoad's multibody model has no road geometry and takes no brake or drive torque
    tables: its normal driving is the lane changes and slaloms of
    :func:`rollover.normal_driving.scenarios` (flat road, speed held), without the banked and
    graded highway curves and the braking in a curve.

    Returns
    -------
    list of rollover.normal_driving.Scenario
    """
    return [sc for sc in scenarios() if sc.kind in ("double lane change", "slalom")]


def _scenario(name: str):
    for sc in scenarios():
        if sc.name == name:
            return sc
    raise BatteryError(f"unknown normal-driving scenario {name!r}")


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
    nominal = _vehicle(spec.vehicle)
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0})
    draw = mismatch_draw(nominal, battery.mismatch_spec, spec.seed) if spec.mismatched else MismatchDraw()
    truth_vehicle = draw.vehicle(nominal)
    if spec.kind == "normal":
        sc = _scenario(spec.maneuver)
        man = build_normal(nominal, sc)  # the driver steers for the nominal car
        # the scenario's road, with the drawn friction everywhere
        road = replace(
            sc.road, friction=None if draw.friction == 1.0 else (draw.friction,) * len(sc.road.key)
        )
        duration = sc.duration
    else:
        man = build(spec.maneuver, nominal, spec.speed)
        road = Road.constant(bank=spec.bank, friction=draw.friction)
        duration = battery.duration
    res = simulate(truth_vehicle, man, spec.speed, road, duration=duration, record_interval=0.01)
    log = with_measurements(res.table, seed=spec.seed, mounting=None if draw.is_nominal else draw.mounting())
    # a car without some sensors: their columns are not in its log (issue 15, the production set)
    log = log.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
    lead = lead_in_prior(spec, battery) if battery.lead_in != "none" and settings.cg_height_online else None
    mon = RolloverMonitor(nominal, settings, cg_height_prior=lead)
    start_cg_height = mon.cg_height  # what the predictors take at the run's start
    t = log["t"].to_numpy()
    z_all = S.measurement_matrix(log)
    truth = log["roll"].to_numpy()
    n = len(t)
    steps = {h: int(round(h / settings.dt)) for h in HORIZONS}
    predicted = {h: np.full(n, np.nan) for h in HORIZONS}
    p_roll = np.zeros(n)
    p_lift = np.zeros(n)
    levels = np.zeros(n, dtype=np.int8)
    est_roll = np.zeros(n)
    oracle = FastPredictor(nominal, settings.horizon, settings.dt, settings.method, settings.model)
    true_states = log[list(FC.STATE_NAMES)].to_numpy()
    true_handwheel = log["handwheel"].to_numpy()
    oracle_first = None
    # the informed oracle: the true state and the driver's actual future handwheel, the
    # nominal model; what no predictor on the nominal vehicle can beat
    informed = FastPredictor(nominal, settings.horizon, settings.dt, settings.method, settings.model)
    hw_t = np.arange(0.0, t[-1] + settings.horizon + 0.01, 0.01)
    hw = man.handwheel(hw_t, res.events.get("countersteer"))
    informed_first = None
    informed_roll = {h: np.full(n, np.nan) for h in HORIZONS}
    alert_side = _AlertSides(res.events["two_wheel_lift"])
    for k, inputs in zip(range(n), log_inputs(log), strict=True):
        s = mon.update(float(t[k]), z_all[k], inputs)
        alert_side.see(s)
        p_roll[k] = s.probability
        # the lift probability where the monitor gives one; else the nominal prediction's lift
        lift_p = getattr(s, "probability_lift", None)
        p_lift[k] = lift_p if lift_p is not None else (1.0 if math.isfinite(s.time_to_lift) else 0.0)
        levels[k] = LEVEL_RANK[s.level]
        est_roll[k] = s.roll
        if oracle_first is None:
            ttr, _, _ = oracle.predict(true_states[k], float(true_handwheel[k]), spec.bank)
            if math.isfinite(ttr):
                oracle_first = float(t[k])
        lifts = _informed_prediction(
            informed, true_states[k], hw_t, hw, float(t[k]), settings.horizon, spec.bank
        )
        if informed_first is None and lifts:
            informed_first = float(t[k])
        for h, i in steps.items():
            informed_roll[h][k] = informed.roll[min(i, informed.rows - 1)]
        pred = mon.predictor
        for h, i in steps.items():
            predicted[h][k] = pred.roll[min(i, pred.rows - 1)]
    ev = res.events
    lift, roll_t = ev["two_wheel_lift"], ev["rollover"]
    first_caution = float(t[np.argmax(levels >= 1)]) if np.any(levels >= 1) else None
    first_warning = float(t[np.argmax(levels >= 2)]) if np.any(levels >= 2) else None
    judged = judge_run(lift, roll_t, first_caution, first_warning)
    peak = float(np.max(np.abs(truth)))
    sample_dt = float(np.median(np.diff(t)))
    errors = _roll_errors(predicted, truth, peak, sample_dt)
    informed_errors = _roll_errors(informed_roll, truth, peak, sample_dt)
    # the tiers' scores: the highest probability before the event they are meant to precede
    caution_score = _peak_before(t, p_lift, lift)
    warning_score = _peak_before(t, p_roll, lift)
    first_lift_p = _first_crossings(t, p_lift)
    first_roll_p = _first_crossings(t, p_roll)
    row = {
        "index": spec.index,
        "kind": spec.kind,
        "vehicle": nominal.name,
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
        "first_caution": first_caution,
        "first_warning": first_warning,
        **judged.as_dict(),
        "caution_score": caution_score,
        "warning_score": warning_score,
        **{f"first_lift_p{q:g}": first_lift_p[q] for q in THRESHOLDS},
        **{f"first_rollover_p{q:g}": first_roll_p[q] for q in THRESHOLDS},
        "oracle_first_prediction": oracle_first,
        "informed_oracle_first_lift": informed_first,
        **{f"roll_error_{h:g}s": errors[h] for h in HORIZONS},
        **{f"informed_oracle_roll_error_{h:g}s": informed_errors[h] for h in HORIZONS},
        "roll_estimate_rms_deg": float(np.sqrt(np.mean((est_roll - truth) ** 2))) / DEG,
        **_family_columns(
            spec, t, truth, est_roll, true_handwheel, log["ltr"].to_numpy(), lift, judged, first_warning
        ),
        "first_alert_side": alert_side.first,
        "alert_side_at_lift": alert_side.at_lift,
        **draw.as_dict(),
    }
    if battery.lead_in != "none":
        row["truth_cg_height_m"] = truth_vehicle.body.cg_height
        row["lead_in_cg_height_m"] = lead.cg_height if lead is not None else math.nan
        row["lead_in_cg_height_sigma_m"] = lead.sigma if lead is not None else math.nan
        row["lead_in_updates"] = lead.updates if lead is not None else 0
        pitch = lead.pitch_cg_height if lead is not None else None
        row["lead_in_pitch_cg_height_m"] = math.nan if pitch is None else pitch
        mass = lead.mass if lead is not None else None
        row["lead_in_mass_kg"] = math.nan if mass is None else mass
        row["truth_mass_kg"] = truth_vehicle.body.mass
        row["start_cg_height_m"] = start_cg_height
    samples = _calibration_samples(t, p_lift, p_roll, lift, roll_t, settings.horizon, spec.index)
    return row, samples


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
    if spec.kind == "normal":
        # the driver steers for the vehicle file, as in our family's normal driving
        sc = _scenario(spec.maneuver)
        man = build_normal(vehicle, sc)
        duration = sc.duration
    else:
        amplitude = spec.amplitude * CR.reference_handwheel_angle(number)
        if spec.maneuver == "fishhook":
            man = M.fishhook(amplitude, start=STEER_START, direction=spec.direction)
        else:
            man = M.j_turn(amplitude, start=STEER_START, direction=spec.direction)
        duration = battery.duration
    run = CR.simulate_commonroad(number, man, spec.speed, duration=duration)
    log = CR.sensor_log(run, seed=spec.seed)
    mon = RolloverMonitor(vehicle, settings)
    t = log["t"].to_numpy()
    z_all = S.measurement_matrix(log)
    truth = log["roll"].to_numpy()
    n = len(t)
    steps = {h: int(round(h / settings.dt)) for h in HORIZONS}
    predicted = {h: np.full(n, np.nan) for h in HORIZONS}
    p_roll, p_lift = np.zeros(n), np.zeros(n)
    levels = np.zeros(n, dtype=np.int8)
    est_roll = np.zeros(n)
    est_ltr = np.zeros(n)
    alert_side = _AlertSides(run.events["two_wheel_lift"])
    for k in range(n):
        s = mon.update(float(t[k]), z_all[k], None)
        alert_side.see(s)
        est_ltr[k] = s.ltr
        p_roll[k] = s.probability
        lift_p = getattr(s, "probability_lift", None)
        p_lift[k] = lift_p if lift_p is not None else (1.0 if math.isfinite(s.time_to_lift) else 0.0)
        levels[k] = LEVEL_RANK[s.level]
        est_roll[k] = s.roll
        for h, i in steps.items():
            predicted[h][k] = mon.predictor.roll[min(i, mon.predictor.rows - 1)]
    lift = run.events["two_wheel_lift"]
    first_caution = float(t[np.argmax(levels >= 1)]) if np.any(levels >= 1) else None
    first_warning = float(t[np.argmax(levels >= 2)]) if np.any(levels >= 2) else None
    judged = judge_run(lift, None, first_caution, first_warning)
    peak = float(np.max(np.abs(truth)))
    errors = _roll_errors(predicted, truth, peak, float(np.median(np.diff(t))))
    first_lift_p = _first_crossings(t, p_lift)
    first_roll_p = _first_crossings(t, p_roll)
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
        "first_caution": first_caution,
        "first_warning": first_warning,
        **judged.as_dict(),
        "caution_score": _peak_before(t, p_lift, lift),
        "warning_score": _peak_before(t, p_roll, lift),
        **{f"first_lift_p{q:g}": first_lift_p[q] for q in THRESHOLDS},
        **{f"first_rollover_p{q:g}": first_roll_p[q] for q in THRESHOLDS},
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


_LEAD_IN_CACHE: dict[str, CgHeightPrior] = {}


def lead_in_seed(seed: int) -> int:
    """The sensor-noise seed of a run's lead-in drive: fixed by the run's seed, apart from it.

    Parameters
    ----------
    seed : int
        The run's seed.

    Returns
    -------
    int
    """
    return int.from_bytes(hashlib.sha1(f"lead-in {seed}".encode()).digest()[:4], "little")


def lead_in_prior(spec: RunSpec, battery: Battery) -> CgHeightPrior:
    """The CG-height estimate a run's monitor starts from after the battery's lead-in drive.

    The run's truth (the nominal vehicle, or the one drawn from the run's seed, with its road
    friction and IMU mounting) drives ``battery.lead_in_s`` of ordinary driving on a flat road
    (:func:`rollover.normal_driving.lead_in`, steered for the nominal vehicle); the sensors
    read it with the seed :func:`lead_in_seed` (the run's own log keeps its seed); a monitor on
    the nominal vehicle with the battery's settings and online CG height takes the log into its
    estimators (:meth:`rollover.monitor.RolloverMonitor.observe`) and hands its estimate on.
    The lead-in depends on the vehicle, the seed and the mismatch only, so runs that share
    them share it (computed once a process).

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Lead-in length, mismatch ranges, sensor set and monitor settings.

    Returns
    -------
    CgHeightPrior
    """
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0, "cg_height_online": True})
    key = repr(
        (spec.vehicle, spec.seed, spec.mismatched, battery.lead_in, battery.lead_in_s)
        + (battery.mismatch_spec, battery.sensor_set, settings)
    )
    if key in _LEAD_IN_CACHE:
        return _LEAD_IN_CACHE[key]
    nominal = _vehicle(spec.vehicle)
    draw = mismatch_draw(nominal, battery.mismatch_spec, spec.seed) if spec.mismatched else MismatchDraw()
    man = lead_in(nominal, battery.lead_in_s)
    road = Road.constant(bank=0.0, friction=draw.friction)
    res = simulate(
        draw.vehicle(nominal), man, LEAD_IN_SPEED, road, duration=battery.lead_in_s, record_interval=0.01
    )
    log = with_measurements(
        res.table, seed=lead_in_seed(spec.seed), mounting=None if draw.is_nominal else draw.mounting()
    )
    log = log.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
    logs = [log]
    if battery.lead_in == "speed-change":
        # then straight: slow down and speed up again (the pitch the CG estimate learns from)
        man = stop_and_go(nominal)
        res = simulate(
            draw.vehicle(nominal), man, LEAD_IN_SPEED, road, duration=man.duration, record_interval=0.01
        )
        more = with_measurements(
            res.table, seed=lead_in_seed(spec.seed) + 1, mounting=None if draw.is_nominal else draw.mounting()
        )
        more = more.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
        more["t"] = more["t"] + float(log["t"].iloc[-1]) + 0.01
        logs.append(more)
    mon = RolloverMonitor(nominal, settings)
    for part in logs:
        t = part["t"].to_numpy()
        z_all = S.measurement_matrix(part)
        for k, inputs in zip(range(len(t)), log_inputs(part), strict=True):
            mon.observe(float(t[k]), z_all[k], inputs)
    prior = mon.cg_height_prior
    _LEAD_IN_CACHE[key] = prior
    return prior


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


def _critical_speed_of(vehicle_name: str, maneuver: str, bank: float, battery: Battery) -> float | None:
    return critical_speed(_vehicle(vehicle_name), maneuver, bank, battery)


def plan(
    battery: Battery, progress=None, workers: int | None = 1, scheduler: str | None = None
) -> tuple[list[RunSpec], list[str]]:
    """The battery's runs and the combinations left out because they never roll over.

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        Called with a message before the critical-speed searches.
    workers : int, optional
        Processes searching the critical speeds (:func:`rollover.engine.run_many`).
    scheduler : str, optional
        A Dask scheduler for them (``"local"`` or an address).

    Returns
    -------
    (list of RunSpec, list of str)
    """
    runs: list[RunSpec] = []
    skipped: list[str] = []

    def add(**kw) -> None:
        runs.append(RunSpec(index=len(runs), **kw))

    if battery.truth == "commonroad":
        # a fixed grid (the NHTSA tests' speeds and amplitudes), no critical-speed search
        for number in battery.commonroad_vehicles:
            for maneuver in battery.maneuvers:
                for amplitude in battery.amplitudes:
                    for speed in battery.commonroad_speeds:
                        for direction in battery.directions:
                            for seed in battery.seeds:
                                add(
                                    kind="threshold",
                                    vehicle=f"commonroad{number}",
                                    maneuver=maneuver,
                                    bank=0.0,
                                    speed=float(speed),
                                    seed=seed,
                                    speed_factor=math.nan,
                                    mismatched=False,
                                    truth="commonroad",
                                    amplitude=float(amplitude),
                                    direction=direction,
                                    commonroad_vehicle=int(number),
                                )
            if battery.normal_driving:
                for sc in commonroad_scenarios():
                    for seed in battery.normal_seeds:
                        add(
                            kind="normal",
                            vehicle=f"commonroad{number}",
                            maneuver=sc.name,
                            bank=0.0,
                            speed=sc.speed,
                            seed=seed,
                            speed_factor=math.nan,
                            mismatched=False,
                            truth="commonroad",
                            amplitude=math.nan,
                            direction="left",
                            commonroad_vehicle=int(number),
                        )
        return runs, skipped

    combos = [(v, m, b) for v in battery.vehicles for m in battery.maneuvers for b in battery.banks]
    if progress:
        progress(f"critical speeds of {len(combos)} combinations")
    found = run_many(
        [
            Task(f"critical-{i}", _critical_speed_of, (v, m, b * DEG, battery))
            for i, (v, m, b) in enumerate(combos)
        ],
        workers=workers,
        scheduler=scheduler,
    )
    critical = dict(zip(combos, found, strict=True))
    for vname in battery.vehicles:
        vehicle = _vehicle(vname)
        for maneuver in battery.maneuvers:
            for bank_deg in battery.banks:
                bank = bank_deg * DEG
                vc = critical[(vname, maneuver, bank_deg)]
                if vc is None:
                    skipped.append(f"{vehicle.name} / {maneuver} / bank {bank_deg:g} deg")
                    continue
                for factor in battery.speed_factors:
                    for seed in battery.seeds:
                        for mism in battery.mismatch:
                            add(
                                kind="threshold",
                                vehicle=vname,
                                maneuver=maneuver,
                                bank=bank,
                                speed=vc * factor,
                                seed=seed,
                                speed_factor=factor,
                                mismatched=mism,
                            )
        if battery.normal_driving:
            for sc in scenarios():
                for seed in battery.normal_seeds:
                    for mism in battery.mismatch:
                        add(
                            kind="normal",
                            vehicle=vname,
                            maneuver=sc.name,
                            bank=0.0,
                            speed=sc.speed,
                            seed=seed,
                            speed_factor=math.nan,
                            mismatched=mism,
                        )
    return runs, skipped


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
    out = _figures(runs, samples)
    if "mismatched" in runs and runs["mismatched"].nunique() > 1:
        out["by_mismatch"] = {}
        for label, flag in (("nominal", False), ("mismatched", True)):
            sel = runs[runs["mismatched"] == flag]
            sub = None if samples is None else samples[samples["run"].isin(sel["index"])]
            out["by_mismatch"][label] = _figures(sel, sub)
    family = runs["truth_family"] if "truth_family" in runs else pd.Series("ours", index=runs.index)
    out["by_truth_family"] = {}
    for label in TRUTHS:
        sel = runs[family == label]
        if len(sel):
            sub = None if samples is None else samples[samples["run"].isin(sel["index"])]
            out["by_truth_family"][label] = _figures(sel, sub)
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


def _figures(runs: pd.DataFrame, samples: pd.DataFrame | None) -> dict:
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
        lift_s = samples[samples["lift_open"]]
        roll_s = samples[samples["rollover_open"]]
        out["brier_score"] = brier_score(roll_s["p_rollover"], roll_s["rollover_within_horizon"])
        out["brier_score_lift"] = brier_score(lift_s["p_lift"], lift_s["lift_within_horizon"])
        out["calibration_samples"] = int(len(roll_s))
        out["reliability_rollover"] = _reliability_rows(roll_s, "p_rollover", "rollover_within_horizon")
        out["reliability_lift"] = _reliability_rows(lift_s, "p_lift", "lift_within_horizon")
    if len(lifted) and len(no_lift):
        out["caution_auc"] = auc(roc_curve(thr["caution_score"], thr["two_wheel_lift"].notna()))
    if len(rolled) and len(thr) > len(rolled):
        out["warning_auc"] = auc(roc_curve(thr["warning_score"], thr["rollover"].notna()))
    out["tradeoff"] = _tradeoff(thr)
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


def run_key(spec: RunSpec, battery: Battery) -> str:
    """A run's engine key: its index and a digest of the run and its battery, so a resume
    directory of another battery is never mistaken for this one's.

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Its battery.

    Returns
    -------
    str
    """
    digest = hashlib.sha1(repr((spec, battery)).encode()).hexdigest()[:10]
    return f"run-{spec.index:05d}-{digest}"


def run_battery(
    battery: Battery,
    progress=None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
) -> tuple[pd.DataFrame, dict]:
    """Plan and run a battery, on every core or a Dask cluster (:func:`rollover.engine.run_many`).

    The result does not depend on the number of workers, the backend or the order the runs
    finish in: each run's randomness comes from its own seed, and the rows are sorted by the
    run's index.

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        ``progress(message, done, total)`` after each step.
    workers : int, optional
        Processes (default: the machine's cores); 1 runs in this process.
    scheduler : str, optional
        ``"local"`` for a Dask LocalCluster of ``workers`` processes, or a Dask scheduler's
        address; None for the process pool.
    resume_dir : str or Path, optional
        Each run's result is written here as it finishes; runs already there are not rerun.

    Returns
    -------
    (pandas.DataFrame, dict)
        One row a run, and the summary (:func:`summarise` plus the combinations left out);
        the calibration samples are in ``summary["_samples"]`` (a DataFrame, not for JSON).
    """
    if workers is not None and int(workers) < 1:
        raise BatteryError(f"workers must be at least 1, got {workers}")
    try:
        runs, skipped = plan(
            battery,
            progress=None if progress is None else lambda m: progress(m, 0, battery.size),
            workers=workers,
            scheduler=scheduler,
        )
        if battery.truth == "commonroad":
            CR.vehiclemodels()  # the missing package in one line, before any worker starts
        if not runs:
            raise BatteryError("the battery has no runs: nothing to evaluate")
        if battery.truth == "ours" and not any(r.kind == "threshold" for r in runs):
            raise BatteryError(
                "no combination of the battery rolls over below max_speed: nothing to evaluate"
            )

        def report(done: int, total: int, eta: float) -> None:
            if progress is not None:
                left = "" if not math.isfinite(eta) else f", {eta:.0f} s left"
                progress(f"{done} of {total} runs{left}", done, total)

        tasks = [Task(run_key(spec, battery), run_one, (spec, battery)) for spec in runs]
        results = run_many(
            tasks, workers=workers, scheduler=scheduler, resume_dir=resume_dir, progress=report
        )
    except EngineError as exc:
        raise BatteryError(str(exc)) from None
    results.sort(key=lambda r: r[0]["index"])
    table = pd.DataFrame([r[0] for r in results])
    samples = pd.concat([r[1] for r in results], ignore_index=True)
    summary = summarise(table, samples)
    summary["left_out_never_roll_over"] = skipped
    summary["_samples"] = samples
    return table, summary
