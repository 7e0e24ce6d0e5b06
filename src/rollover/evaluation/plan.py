"""A battery's runs: :class:`RunSpec` and :func:`plan` (the critical-speed grid of our truth,
the fixed grid of CommonRoad's, and the normal-driving runs)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

from ..runtime.engine import Task, run_many
from ..units import DEG
from ..vehicle.record import load_vehicle
from . import scenarios as SC
from .battery import Battery, BatteryError
from .critical import critical_speed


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


def _scenario(name: str):
    for sc in SC.scenarios():
        if sc.name == name:
            return sc
    raise BatteryError(f"unknown normal-driving scenario {name!r}")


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
        Processes searching the critical speeds (:func:`rollover.runtime.engine.run_many`).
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
        _plan_commonroad(battery, add)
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
    _plan_ours(battery, dict(zip(combos, found, strict=True)), add, skipped)
    return runs, skipped


def _plan_commonroad(battery: Battery, add: Callable[..., None]) -> None:
    """The commonroad truth's runs: a fixed grid (the NHTSA tests' speeds and amplitudes), no
    critical-speed search."""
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
            for sc in SC.commonroad_scenarios():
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


def _plan_ours(battery: Battery, critical: dict, add: Callable[..., None], skipped: list[str]) -> None:
    """Our truth's runs, by vehicle: the speed factors of each combination's critical speed
    (a combination without one is named in ``skipped``), then the normal-driving runs."""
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
            for sc in SC.scenarios():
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
