"""Parameter sweeps: the rollover envelope of a vehicle over a grid or a Monte Carlo sample.

A sweep runs one maneuver of one vehicle over combinations of entry speed, handwheel
amplitude, CG height, road friction and road bank, on the engine of the batteries
(:func:`rollover.runtime.engine.run_many`: every core, a Dask cluster, resumable). Each run is the
full car at the simulator's default setting, and its row of :func:`sweep_table` holds its
inputs and what happened: the time of the two-wheel lift and of the rollover (NaN when
none), whether each happened, the peak |roll| and the peak |LTR|.

A grid is the product of the axes (:func:`parse_axis`: ``40:90:2``, ``0.9,1.0`` or one
value); a Monte Carlo sample draws each axis from a TOML distribution
(:func:`read_distributions`), run i from the seed sequence ``(seed, i)``, so a run's draw
does not depend on the other runs or the workers.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import Field, model_validator

from ..config import ConfigModel, validate
from ..errors import RolloverError
from ..physics.road import Road
from ..runtime.engine import Task, run_many
from ..sim.simulate import simulate
from ..standards.procedures import MANEUVERS, build, reference_steer_angle
from ..units import DEG, KMH
from ..vehicle.record import VehicleError, load_vehicle

# axis name -> (column of the table, unit shown, lowest, highest)
AXES = {
    "speed": ("speed_kmh", "km/h", 0.0, 360.0),
    "amplitude": ("amplitude_deg", "deg", 0.0, 1080.0),
    "cg_height": ("cg_height_m", "m", 0.15, 3.0),
    "friction": ("friction", "", 0.05, 2.0),
    "bank": ("bank_deg", "deg", -45.0, 45.0),
}
DISTRIBUTIONS = ("uniform", "normal", "triangular", "fixed")
MAX_RUNS = 1_000_000


class SweepError(RolloverError, ValueError):
    """An invalid sweep axis, distribution file or combination."""


def parse_axis(name: str, text: str) -> tuple[float, ...]:
    """The values of one axis from ``start:stop:step`` (stop included), ``a,b,c`` or ``a``.

    Parameters
    ----------
    name : str
        The axis (a key of ``AXES``), for messages and range checks.
    text : str
        The values in the axis's display unit (km/h, deg, m, or none).

    Returns
    -------
    tuple of float

    Raises
    ------
    SweepError
        For an unparsable text, a non-positive step, a reversed range or a value out of range.
    """
    _, unit, lo, hi = AXES[name]
    option = name.replace("_", "-")
    text = text.strip()
    try:
        parts = [float(p) for p in text.split(":")] if ":" in text else None
        values = () if parts is not None else tuple(float(p) for p in text.split(",") if p.strip())
    except ValueError:
        raise SweepError(f"--{option}: expected start:stop:step, a,b,c or one number, got {text!r}") from None
    if parts is not None:
        if len(parts) != 3:
            raise SweepError(f"--{option}: expected start:stop:step, a,b,c or one number, got {text!r}")
        start, stop, step = parts
        if not step > 0.0 or stop < start:
            raise SweepError(
                f"--{option}: a range start:stop:step needs step > 0 and stop >= start, got {text!r}"
            )
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        if n > MAX_RUNS:
            raise SweepError(f"--{option}: {text!r} has {n} values, more than {MAX_RUNS}")
        values = tuple(round(start + i * step, 10) for i in range(n))
    if not values:
        raise SweepError(f"--{option}: no values in {text!r}")
    for v in values:
        if not (math.isfinite(v) and lo <= v <= hi):
            raise SweepError(
                f"--{option}: {v:g} {unit} is outside [{lo:g}, {hi:g}] {unit}".replace("  ", " ")
            )
    return values


@dataclass(frozen=True)
class SweepRun:
    """The inputs of one run of a sweep (display units, as in the table).

    Parameters
    ----------
    index : int
        Row of the table.
    speed_kmh : float
        Entry speed [km/h].
    amplitude_deg : float
        Handwheel amplitude [deg]; NaN for the maneuver's standard amplitude.
    cg_height_m : float
        CG height above the ground [m]; NaN for the vehicle's own.
    friction : float
        Road friction factor.
    bank_deg : float
        Road bank [deg].
    """

    index: int
    speed_kmh: float
    amplitude_deg: float
    cg_height_m: float
    friction: float
    bank_deg: float


def grid(axes: dict[str, tuple[float, ...]]) -> list[SweepRun]:
    """Every combination of the axes given (missing axes at their defaults).

    Parameters
    ----------
    axes : dict
        Axis name to its values (``AXES`` keys); ``speed`` is required.

    Returns
    -------
    list of SweepRun
        In the order speed, amplitude, CG height, friction, bank (the last varying fastest).

    Raises
    ------
    SweepError
        Without a speed axis, or past ``MAX_RUNS`` runs.
    """
    if "speed" not in axes:
        raise SweepError("a sweep needs --speed")
    order = [axes.get(k, (d,)) for k, d in _DEFAULTS.items()]
    n = math.prod(len(v) for v in order)
    if n > MAX_RUNS:
        raise SweepError(f"the grid has {n} runs, more than {MAX_RUNS}")
    return [SweepRun(i, *combo) for i, combo in enumerate(itertools.product(*order))]


_DEFAULTS = {"speed": math.nan, "amplitude": math.nan, "cg_height": math.nan, "friction": 1.0, "bank": 0.0}


def read_distributions(path: str | Path) -> dict[str, dict]:
    """The Monte Carlo distributions of a TOML file: one table an axis.

    Example::

        seed = 7
        [speed]
        distribution = "uniform"   # low, high
        low = 40
        high = 90
        [cg_height]
        distribution = "normal"    # mean, sd (clipped to the axis's range)
        mean = 0.75
        sd = 0.03
        [friction]
        distribution = "triangular"   # low, mode, high
        low = 0.8
        mode = 1.0
        high = 1.0
        [bank]
        distribution = "fixed"     # value
        value = 0

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        Axis name to its distribution table; ``"seed"`` to the seed (default 0).

    Raises
    ------
    SweepError
        For an unreadable file, an unknown axis or distribution, or missing parameters.
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SweepError(f"{path}: {exc}") from None
    doc = validate(_DistributionsFile, data, str(path), SweepError)
    out: dict[str, dict] = {"seed": doc.seed}
    for axis in AXES:
        table = getattr(doc, axis)
        if table is not None:
            out[axis] = table.model_dump(exclude_none=True)
    return out


# the parameters each distribution takes
_NEEDS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "sd"),
    "triangular": ("low", "mode", "high"),
    "fixed": ("value",),
}


class _Distribution(ConfigModel):
    """The schema of one axis's table in a distributions file."""

    distribution: Literal[DISTRIBUTIONS] = Field(  # type: ignore[valid-type]
        json_schema_extra={"allowed": f"one of {', '.join(DISTRIBUTIONS)}"}
    )
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    sd: float | None = None
    mode: float | None = None
    value: float | None = None

    @model_validator(mode="after")
    def _parameters(self) -> _Distribution:
        for key in _NEEDS[self.distribution]:
            if getattr(self, key) is None:
                raise ValueError(f"{self.distribution} needs a number {key}")
        return self


class _DistributionsFile(ConfigModel):
    """The schema of a Monte Carlo distributions file (:func:`read_distributions`)."""

    seed: int = Field(0, ge=0, json_schema_extra={"allowed": "a non-negative integer"})
    speed: _Distribution = Field(json_schema_extra={"allowed": "a distribution table"})
    amplitude: _Distribution | None = None
    cg_height: _Distribution | None = None
    friction: _Distribution | None = None
    bank: _Distribution | None = None


def _draw(table: dict, rng: np.random.Generator, lo: float, hi: float) -> float:
    kind = table["distribution"]
    if kind == "fixed":
        value = float(table["value"])
    elif kind == "uniform":
        value = rng.uniform(table["low"], table["high"])
    elif kind == "normal":
        value = rng.normal(table["mean"], table["sd"])
    else:
        value = rng.triangular(table["low"], table["mode"], table["high"])
    return float(min(max(value, lo), hi))


def monte_carlo(distributions: dict[str, dict], samples: int) -> list[SweepRun]:
    """``samples`` runs drawn from the distributions, run i from the seed sequence (seed, i).

    Parameters
    ----------
    distributions : dict
        From :func:`read_distributions`.
    samples : int
        Number of runs.

    Returns
    -------
    list of SweepRun

    Raises
    ------
    SweepError
        For a sample count outside [1, ``MAX_RUNS``].
    """
    if not (isinstance(samples, int) and 1 <= samples <= MAX_RUNS):
        raise SweepError(f"--samples must be between 1 and {MAX_RUNS}, got {samples!r}")
    seed = distributions.get("seed", 0)
    runs = []
    for i in range(samples):
        rng = np.random.default_rng([seed, i])
        values = []
        for axis, default in _DEFAULTS.items():
            _, _, lo, hi = AXES[axis]
            values.append(_draw(distributions[axis], rng, lo, hi) if axis in distributions else default)
        runs.append(SweepRun(i, *values))
    return runs


def sweep_vehicle(vehicle, cg_height: float):
    """The vehicle with its CG at ``cg_height`` [m] (NaN: unchanged), the suspension mounts
    kept where they are (so ``mount_below_cg`` grows with the CG).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    cg_height : float
        CG height above the ground [m], or NaN.

    Returns
    -------
    Vehicle
    """
    if math.isnan(cg_height):
        return vehicle
    b = vehicle.body
    rise = cg_height - b.cg_height
    return vehicle.with_changes(body={"cg_height": cg_height, "mount_below_cg": b.mount_below_cg + rise})


def run_sweep_point(vehicle_name: str, maneuver: str, run: SweepRun, duration: float | None) -> dict:
    """Simulate one run of a sweep and give its table row.

    Parameters
    ----------
    vehicle_name : str
        A preset or vehicle file.
    maneuver : str
        Maneuver name (``rollover.standards.procedures.MANEUVERS``).
    run : SweepRun
        The run's inputs.
    duration : float, optional
        Simulated time [s]; the maneuver's by default.

    Returns
    -------
    dict
        The inputs, ``two_wheel_lift_s``, ``rollover_s`` (NaN when none), ``two_wheel_lift``
        and ``rollover`` (bools), ``peak_roll_deg`` (peak |roll|), ``peak_abs_ltr``.
    """
    nominal = load_vehicle(vehicle_name)
    vehicle = sweep_vehicle(nominal, run.cg_height_m)
    speed = run.speed_kmh * KMH
    amplitude = None if math.isnan(run.amplitude_deg) else run.amplitude_deg * DEG
    # the standard amplitude is a multiple of the *nominal* car's reference angle: a sweep of
    # the CG height steers every car alike
    if amplitude is None and maneuver in ("fishhook", "j-turn", "sine-with-dwell", "step", "constant"):
        factor = {"fishhook": 6.5, "j-turn": 8.0, "sine-with-dwell": 5.0}.get(maneuver, 1.0)
        amplitude = factor * reference_steer_angle(nominal)
    man = build(maneuver, vehicle, speed, amplitude=amplitude)
    road = Road.constant(bank=run.bank_deg * DEG, friction=run.friction)
    res = simulate(vehicle, man, speed, road, duration=duration)
    lift, roll_t = res.events["two_wheel_lift"], res.events["rollover"]
    df = res.table
    return {
        "index": run.index,
        "speed_kmh": run.speed_kmh,
        "amplitude_deg": run.amplitude_deg if not math.isnan(run.amplitude_deg) else amplitude / DEG,
        "cg_height_m": vehicle.body.cg_height,
        "friction": run.friction,
        "bank_deg": run.bank_deg,
        "two_wheel_lift": lift is not None,
        "rollover": roll_t is not None,
        "two_wheel_lift_s": math.nan if lift is None else lift,
        "rollover_s": math.nan if roll_t is None else roll_t,
        "peak_roll_deg": float(np.max(np.abs(df["roll"].to_numpy()))) / DEG,
        "peak_abs_ltr": float(np.max(np.abs(df["ltr"].to_numpy()))),
    }


def _key(vehicle_name: str, maneuver: str, run: SweepRun, duration: float | None) -> str:
    digest = hashlib.sha1(repr((vehicle_name, maneuver, run, duration)).encode()).hexdigest()[:10]
    return f"sweep-{run.index:07d}-{digest}"


def sweep_table(
    vehicle_name: str,
    maneuver: str,
    runs: list[SweepRun],
    *,
    duration: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume_dir: str | Path | None = None,
    progress=None,
) -> pd.DataFrame:
    """Run a sweep on the engine; one row a run, in run order.

    Parameters
    ----------
    vehicle_name : str
        A preset or vehicle file.
    maneuver : str
        Maneuver name.
    runs : list of SweepRun
        From :func:`grid` or :func:`monte_carlo`.
    duration : float, optional
        Simulated time of a run [s].
    workers : int, optional
        Processes (default every core).
    scheduler : str, optional
        Dask scheduler (``"local"`` or an address).
    resume_dir : str or Path, optional
        Results written here as they finish; finished runs are skipped.
    progress : callable, optional
        ``progress(done, total, eta_s)``.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    SweepError
        For an unknown maneuver or vehicle, or a CG height the vehicle cannot take.
    """
    if maneuver not in MANEUVERS or maneuver in ("table", "tilt-table"):
        raise SweepError(f"unknown or unsweepable maneuver {maneuver!r}")
    nominal = load_vehicle(vehicle_name)  # fail here, not in a worker
    for cg in {r.cg_height_m for r in runs if not math.isnan(r.cg_height_m)}:
        try:
            sweep_vehicle(nominal, cg)
        except VehicleError as exc:
            raise SweepError(f"--cg-height {cg:g} m: {exc}") from None
    tasks = [
        Task(
            _key(vehicle_name, maneuver, r, duration), run_sweep_point, (vehicle_name, maneuver, r, duration)
        )
        for r in runs
    ]
    rows = run_many(tasks, workers=workers, scheduler=scheduler, resume_dir=resume_dir, progress=progress)
    return pd.DataFrame(rows)
