"""Scenario batteries: detection rate, false alarms, warning lead time, prediction error.

A battery is vehicles x maneuvers x banks x speeds x sensor-noise seeds. Speeds are given
as factors of each (vehicle, maneuver, bank) combination's *critical speed* -- the lowest
entry speed at which the simulated truth rolls over, found by bisection -- so that the
default battery puts most of its runs within 5 % of the threshold on both sides. Each run
simulates the full car (truth), adds the sensors, and replays the monitor over the log.

Definitions (DESIGN.md): a run is a *rollover run* when the truth's roll passes the static
tip angle; it is *detected* when the first warning comes before that; the *lead time* is
the truth's two-wheel lift minus the first warning; a *false alarm* is any warning in a
run without rollover. The roll-prediction error at horizon tau is the RMS over samples of
(nominal predicted roll at t + tau) - (true roll at t + tau), relative to the run's peak
|roll|.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from . import maneuvers as M
from .estimation import signals as S
from .models import full_car as FC
from .monitor import MonitorSettings, RolloverMonitor
from .prediction import FastPredictor
from .procedures import build
from .road import Road
from .sensors import with_measurements
from .simulate import simulate
from .vehicle import load_vehicle

DEG = math.pi / 180
MPH = 0.44704
HORIZONS = (0.5, 1.0, 2.0)
NEAR = 0.05  # "near the threshold": within 5 % of the critical speed
SWEEP = (0.25, 0.5, 0.75, 1.0)  # warning probabilities of the trade-off table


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


class BatteryError(ValueError):
    """An invalid battery description."""


@dataclass(frozen=True)
class Battery:
    """A scenario battery.

    Parameters
    ----------
    vehicles : tuple of str
        Presets or TOML files.
    maneuvers : tuple of str
        Maneuver names (``rollover.maneuvers.MANEUVER_NAMES``), at their standard amplitudes.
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
    """

    vehicles: tuple = ("tall_suv", "thesis")
    maneuvers: tuple = ("fishhook", "j-turn")
    banks: tuple = (0.0, 4.0)
    speed_factors: tuple = (0.8, 0.9, 0.95, 0.97, 0.99, 1.01, 1.03, 1.05, 1.1, 1.2)
    seeds: tuple = (1, 2, 3, 4)
    duration: float = 6.0
    min_speed: float = 10.0
    max_speed: float = 40.0
    monitor: dict = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Number of runs."""
        return (
            len(self.vehicles)
            * len(self.maneuvers)
            * len(self.banks)
            * len(self.speed_factors)
            * len(self.seeds)
        )

    @classmethod
    def from_toml(cls, path: str | Path) -> Battery:
        """Read a battery from a TOML file (docs/battery-format.md).

        Keys, every one optional (the default battery's value otherwise):

        - ``vehicles``: list of presets or vehicle TOML files;
        - ``maneuvers``: list of maneuver names (``rollover.maneuvers.MANEUVER_NAMES``);
        - ``banks_deg`` (or ``banks``): road banks [deg];
        - ``speed_factors``: entry speeds as factors of each combination's critical speed;
        - ``seeds``: sensor-noise seeds (integers);
        - ``duration_s`` (or ``duration``): simulated time a run [s];
        - ``min_speed_kmh``, ``max_speed_kmh``: search range of the critical speed [km/h];
        - ``[monitor]``: ``rollover.monitor.MonitorSettings`` fields.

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
                    f"{old}_kmh = {float(data[old]) * 3.6:g}"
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
        }
        unknown = sorted(set(data) - set(keys))
        if unknown:
            raise BatteryError(
                f"{path}: unknown battery key(s) {', '.join(unknown)}; known: {', '.join(sorted(keys))}"
            )
        kwargs: dict = {}
        for key, value in data.items():
            name = keys[key]
            if name in kwargs:
                raise BatteryError(f"{path}: {name} given twice (as {key} and its other spelling)")
            if name in ("vehicles", "maneuvers", "banks", "speed_factors", "seeds"):
                if not isinstance(value, list):
                    raise BatteryError(f"{path}: {key} must be a list, got {value!r}")
                value = tuple(value)
            elif name == "monitor":
                if not isinstance(value, dict):
                    raise BatteryError(f"{path}: [monitor] must be a table of monitor settings")
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise BatteryError(f"{path}: {key} must be a finite number, got {value!r}")
                value = float(value) / 3.6 if key.endswith("_kmh") else float(value)
            kwargs[name] = value
        battery = cls(**kwargs)
        if battery.size == 0:
            raise BatteryError(f"{path}: the battery has no runs")
        if not 0 < battery.min_speed < battery.max_speed:
            raise BatteryError(
                f"{path}: needs 0 < min_speed_kmh < max_speed_kmh, got {battery.min_speed * 3.6:g} and "
                f"{battery.max_speed * 3.6:g} km/h"
            )
        for name in battery.maneuvers:
            if name not in M.MANEUVER_NAMES:
                raise BatteryError(f"{path}: unknown maneuver {name!r}")
        try:
            MonitorSettings.from_dict(battery.monitor)  # fail early on bad monitor settings
        except ValueError as exc:
            raise BatteryError(f"{path}: [monitor]: {exc}") from exc
        return battery


def _rolls_over(vehicle, maneuver: str, bank: float, speed: float, duration: float) -> bool:
    man = build(maneuver, vehicle, speed)
    res = simulate(vehicle, man, speed, Road.constant(bank=bank), duration=duration, dt=2e-3)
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


def run_one(vehicle, maneuver: str, bank: float, speed: float, seed: int, battery: Battery) -> dict:
    """Simulate, sense and monitor one scenario.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : str
        Maneuver name.
    bank : float
        Road bank [rad].
    speed : float
        Entry speed [m/s].
    seed : int
        Sensor-noise seed.
    battery : Battery
        Run duration and monitor settings.

    Returns
    -------
    dict
        The run's outcome (events, first warning, lead time, prediction errors).
    """
    man = build(maneuver, vehicle, speed)
    res = simulate(
        vehicle, man, speed, Road.constant(bank=bank), duration=battery.duration, dt=1e-3, record_every=10
    )
    log = with_measurements(res.table, seed=seed)
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0})
    mon = RolloverMonitor(vehicle, settings)
    t = log["t"].to_numpy()
    z_all = S.measurement_matrix(log)
    truth = log["roll"].to_numpy()
    n = len(t)
    steps = {h: int(round(h / settings.dt)) for h in HORIZONS}
    predicted = {h: np.full(n, np.nan) for h in HORIZONS}
    first_caution = first_warning = None
    first_at = dict.fromkeys(SWEEP)
    # the oracle: the same held-input predictor started from the true state, which tells
    # the estimator's share of the false alarms from the held-input assumption's
    oracle = FastPredictor(vehicle, settings.horizon, settings.dt, settings.method, settings.model)
    true_states = log[list(FC.STATE_NAMES)].to_numpy()
    true_handwheel = log["handwheel"].to_numpy()
    oracle_first = None
    for k in range(n):
        s = mon.update(float(t[k]), z_all[k])
        for q in SWEEP:
            if first_at[q] is None and s.probability >= q and math.isfinite(s.ttr):
                first_at[q] = s.t
        if s.level != "none" and first_caution is None:
            first_caution = s.t
        if s.level == "warning" and first_warning is None:
            first_warning = s.t
        if oracle_first is None:
            ttr, _, _ = oracle.predict(true_states[k], float(true_handwheel[k]), bank)
            if math.isfinite(ttr):
                oracle_first = float(t[k])
        pred = mon.predictor
        for h, i in steps.items():
            predicted[h][k] = pred.roll[min(i, pred.rows - 1)]
    ev = res.events
    peak = float(np.max(np.abs(truth)))
    errors = {}
    sample_dt = float(np.median(np.diff(t)))
    for h in HORIZONS:
        shift = int(round(h / sample_dt))
        if shift >= n:
            errors[h] = math.nan
            continue
        e = predicted[h][: n - shift] - truth[shift:]
        errors[h] = float(np.sqrt(np.mean(e**2)) / peak) if peak > 0 else 0.0
    lift, roll_t = ev["two_wheel_lift"], ev["rollover"]
    return {
        "vehicle": vehicle.name,
        "maneuver": maneuver,
        "bank_deg": bank / DEG,
        "speed_kmh": speed * 3.6,
        "seed": seed,
        "two_wheel_lift": lift,
        "rollover": roll_t,
        "first_caution": first_caution,
        "first_warning": first_warning,
        "detected": roll_t is not None and first_warning is not None and first_warning <= roll_t,
        "false_alarm": roll_t is None and first_warning is not None,
        "lead_time": None
        if (lift is None or first_warning is None or roll_t is None)
        else lift - first_warning,
        "peak_roll_deg": peak / DEG,
        **{f"first_warning_p{q:g}": first_at[q] for q in SWEEP},
        "oracle_first_prediction": oracle_first,
        **{f"roll_error_{h:g}s": errors[h] for h in HORIZONS},
    }


def plan(battery: Battery, progress=None) -> tuple[list[tuple], list[str]]:
    """The battery's runs and the combinations left out because they never roll over.

    Each run is (vehicle, maneuver, bank [rad], speed [m/s], seed, speed factor).

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        Called with a message per critical-speed search.

    Returns
    -------
    (list of tuple, list of str)
    """
    runs, skipped = [], []
    for vname in battery.vehicles:
        vehicle = load_vehicle(vname)
        for maneuver in battery.maneuvers:
            for bank_deg in battery.banks:
                bank = bank_deg * DEG
                if progress:
                    progress(f"critical speed of {vehicle.name} / {maneuver} / bank {bank_deg:g} deg")
                vc = critical_speed(vehicle, maneuver, bank, battery)
                if vc is None:
                    skipped.append(f"{vehicle.name} / {maneuver} / bank {bank_deg:g} deg")
                    continue
                for factor in battery.speed_factors:
                    for seed in battery.seeds:
                        runs.append((vehicle, maneuver, bank, vc * factor, seed, factor))
    return runs, skipped


def summarise(runs: pd.DataFrame) -> dict:
    """Battery figures from the per-run table.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row a run (:func:`run_one` dicts).

    Returns
    -------
    dict
        snake_case keys, times ending in ``_s`` (``lead_time_median_s``); rates and the
        roll-prediction errors (relative to the run's peak roll, at horizons named in ms:
        ``roll_prediction_error_500ms_median``) are dimensionless.
    """
    roll = runs[runs["rollover"].notna()]
    safe = runs[runs["rollover"].isna()]
    lead = roll["lead_time"].dropna().to_numpy(dtype=float)
    out = {
        "runs": int(len(runs)),
        "rollover_runs": int(len(roll)),
        "non_rollover_runs": int(len(safe)),
        "near_threshold_runs": int(runs["near_threshold"].sum()) if "near_threshold" in runs else None,
        "detection_rate": float(roll["detected"].mean()) if len(roll) else None,
        "false_alarm_rate": float(safe["false_alarm"].mean()) if len(safe) else None,
        "lead_time_median_s": float(np.median(lead)) if lead.size else None,
        "lead_time_p5_s": float(np.percentile(lead, 5)) if lead.size else None,
        "tip_up_runs_without_rollover": int(safe["two_wheel_lift"].notna().sum()),
    }
    sweep = []
    for q in SWEEP:
        col = f"first_warning_p{q:g}"
        if col not in runs:
            continue
        warned, rolled = runs[col], runs["rollover"]
        lead_q = (roll["two_wheel_lift"] - roll[col]).dropna().to_numpy(dtype=float)
        sweep.append(
            {
                "warning_probability": q,
                "detection_rate": float((warned[rolled.notna()] <= rolled[rolled.notna()]).mean())
                if len(roll)
                else None,
                "false_alarm_rate": float(warned[rolled.isna()].notna().mean()) if len(safe) else None,
                "lead_time_median_s": float(np.median(lead_q)) if lead_q.size else None,
                "lead_time_p5_s": float(np.percentile(lead_q, 5)) if lead_q.size else None,
            }
        )
    out["threshold_sweep"] = sweep
    if "oracle_first_prediction" in runs:
        oracle_lead = (
            (roll["two_wheel_lift"] - roll["oracle_first_prediction"]).dropna().to_numpy(dtype=float)
        )
        out["oracle_false_alarm_rate"] = (
            float(safe["oracle_first_prediction"].notna().mean()) if len(safe) else None
        )
        out["oracle_detection_rate"] = (
            float((roll["oracle_first_prediction"] <= roll["rollover"]).mean()) if len(roll) else None
        )
        out["oracle_lead_time_median_s"] = float(np.median(oracle_lead)) if oracle_lead.size else None
    for h in HORIZONS:
        col = f"roll_error_{h:g}s"
        key = f"roll_prediction_error_{round(h * 1000)}ms"  # no dot in a key: 0.5 s -> 500ms
        out[f"{key}_median"] = float(runs[col].median())
        out[f"{key}_rollover_runs_median"] = float(roll[col].median()) if len(roll) else None
    return out


def run_battery(battery: Battery, progress=None) -> tuple[pd.DataFrame, dict]:
    """Plan and run a battery.

    Parameters
    ----------
    battery : Battery
        The battery.
    progress : callable, optional
        ``progress(message, done, total)`` after each step.

    Returns
    -------
    (pandas.DataFrame, dict)
        One row a run, and the summary (:func:`summarise` plus the combinations left out).
    """
    runs, skipped = plan(
        battery, progress=None if progress is None else lambda m: progress(m, 0, battery.size)
    )
    if not runs:
        raise BatteryError("no combination of the battery rolls over below max_speed: nothing to evaluate")
    rows = []
    for i, (vehicle, maneuver, bank, speed, seed, factor) in enumerate(runs):
        if progress is not None:
            progress(f"{vehicle.name} {maneuver} {speed * 3.6:.0f} km/h seed {seed}", i, len(runs))
        row = run_one(vehicle, maneuver, bank, speed, seed, battery)
        row["speed_factor"] = factor
        row["near_threshold"] = near_threshold(factor)
        rows.append(row)
    table = pd.DataFrame(rows)
    summary = summarise(table)
    summary["left_out_never_roll_over"] = skipped
    return table, summary


def battery_figure(table: pd.DataFrame, path) -> None:
    """Lead-time histogram and the share of runs rolled over / warned against speed factor.

    Parameters
    ----------
    table : pandas.DataFrame
        One row a run.
    path : str or Path
        PNG path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    lead = table["lead_time"].dropna()
    ax[0].hist(lead, bins=20, color="C0")
    ax[0].set_xlabel("warning lead time before two-wheel lift [s]")
    ax[0].set_ylabel("rollover runs")
    for i, ((veh, man), grp) in enumerate(table.groupby(["vehicle", "maneuver"])):
        g = grp.groupby("speed_factor")
        ax[1].plot(
            g["rollover"].apply(lambda s: s.notna().mean()),
            "o-",
            color=f"C{i}",
            label=f"{veh} {man}: rolled over",
        )
        ax[1].plot(
            g["first_warning"].apply(lambda s: s.notna().mean()),
            "x--",
            color=f"C{i}",
            label=f"{veh} {man}: warned",
        )
    ax[1].set_xlabel("entry speed / critical speed")
    ax[1].set_ylabel("share of runs")
    ax[1].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)
