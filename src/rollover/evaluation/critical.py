"""The critical speed: the lowest entry speed at which a vehicle rolls over in a maneuver
(bisection), the speed a battery's threshold runs are factors of."""

from __future__ import annotations

from ..physics.road import Road
from ..sim.simulate import simulate
from ..standards.procedures import build
from .battery import Battery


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
