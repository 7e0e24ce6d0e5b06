"""An MF 6.1 property file fitted to a vehicle's thesis tire (same peak friction and slip stiffness).

The thesis tire's lateral peak is a quadratic in the load, D(Fz) = d0 + d1 Fz + d2 Fz^2;
with d0 = 0 its friction D / Fz is linear in Fz, which is exactly MF 6.1's
mu_y = PDY1 + PDY2 dfz. The cornering stiffness B C D(Fz) is fitted by least squares with
MF 6.1's K_y alpha = PKY1 Fz0 sin(2 atan(Fz / (PKY2 Fz0))) over 0.2-2.2 x the nominal
load. Shape and curvature factors take the thesis values at the nominal load (MF 6.1 has
no load dependence of C). The longitudinal set follows the thesis's driving ("tracking")
set the same way. Combined slip and aligning torque, which the thesis tire does not have,
get generic passenger-car values (docs/tires.md says which).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .record import Vehicle, poly


def _linear_friction(d: tuple[float, float, float], fz0: float, loads: np.ndarray) -> tuple[float, float]:
    # mu(Fz) = D(Fz) / Fz ~ PDX1 + PDX2 (Fz - Fz0) / Fz0, least squares over the loads
    mu = np.array([poly(d, f) / f for f in loads])
    dfz = (loads - fz0) / fz0
    a = np.vstack([np.ones_like(dfz), dfz]).T
    (p1, p2), *_ = np.linalg.lstsq(a, mu, rcond=None)
    return float(p1), float(p2)


def _stiffness(t, prefix: str, fz: float) -> float:
    return (
        poly(getattr(t, f"{prefix}_b"), fz)
        * poly(getattr(t, f"{prefix}_c"), fz)
        * poly(getattr(t, f"{prefix}_d"), fz)
    )


def fit_mf61_to_thesis(vehicle: Vehicle, nominal_load: float | None = None) -> str:
    """The text of a ``.tir`` file whose MF 6.1 tire matches the vehicle's thesis tire.

    Parameters
    ----------
    vehicle : Vehicle
        Vehicle with the thesis tire (its load polynomials are fitted).
    nominal_load : float, optional
        FNOMIN [N]; the tire's ``nominal_load`` when omitted.

    Returns
    -------
    str
        A complete MF 6.1 property file (FITTYP 61), SI units.
    """
    t = vehicle.tire
    fz0 = float(nominal_load or t.nominal_load)
    values = _fit_coefficients(t, fz0)
    return _tir_text(vehicle.name, t, fz0, values)


def _fit_coefficients(t, fz0: float) -> dict[str, dict[str, float]]:
    """MF 6.1's coefficients fitted to the thesis tire ``t`` about the nominal load ``fz0``,
    by section of the property file."""
    loads = np.linspace(0.2, 2.2, 41) * fz0
    pdy1, pdy2 = _linear_friction(t.lateral_d, fz0, loads)
    pdx1, pdx2 = _linear_friction(t.tracking_d, fz0, loads)
    ky = np.array([_stiffness(t, "lateral", f) for f in loads])

    def ky_residual(q):
        return (q[0] * fz0 * np.sin(2.0 * np.arctan(loads / (q[1] * fz0))) - ky) / ky.max()

    q0 = np.array([ky.max() / fz0, 1.5])
    sol = least_squares(ky_residual, q0, bounds=([0.0, 0.1], [np.inf, 20.0]))
    pky1, pky2 = -float(sol.x[0]), float(sol.x[1])  # ISO: negative cornering stiffness
    kx = np.array([_stiffness(t, "tracking", f) / f for f in loads])  # K_x / Fz
    dfz = (loads - fz0) / fz0
    a = np.vstack([np.ones_like(dfz), dfz]).T
    (pkx1, pkx2), *_ = np.linalg.lstsq(a, kx, rcond=None)
    pcy1 = poly(t.lateral_c, fz0)
    pey1 = poly(t.lateral_e, fz0)
    pcx1 = poly(t.tracking_c, fz0)
    pex1 = min(poly(t.tracking_e, fz0), 1.0)
    # camber thrust: the thesis adds camber_thrust * camber * Fz / nominal_load; MF 6.1's
    # K_y gamma0 = Fz PKY6 with ISO inclination (the negative of the thesis's camber)
    pky6 = -t.camber_thrust / t.nominal_load
    values = {
        "LONGITUDINAL_COEFFICIENTS": {
            "PCX1": pcx1,
            "PDX1": pdx1,
            "PDX2": pdx2,
            "PEX1": pex1,
            "PKX1": float(pkx1),
            "PKX2": float(pkx2),
            "RBX1": 12.0,
            "RBX2": 10.0,
            "RCX1": 1.0,
        },
        "LATERAL_COEFFICIENTS": {
            "PCY1": pcy1,
            "PDY1": pdy1,
            "PDY2": pdy2,
            "PEY1": pey1,
            "PKY1": pky1,
            "PKY2": pky2,
            "PKY4": 2.0,
            "PKY6": pky6,
            "RBY1": 9.0,
            "RBY2": 7.5,
            "RCY1": 1.0,
        },
        "ALIGNING_COEFFICIENTS": {
            "QBZ1": 10.0,
            "QBZ9": 10.0,
            "QCZ1": 1.2,
            "QDZ1": 0.09,
            "QDZ6": 0.002,
            "QEZ1": -1.6,
        },
    }
    return values


def _tir_text(vehicle_name: str, t, fz0: float, values: dict[str, dict[str, float]]) -> str:
    """The property file: its header, units, model, dimensions, vertical data and the fitted sections."""
    lines = [
        "[MDI_HEADER]",
        "FILE_TYPE = 'tir'",
        "FILE_VERSION = 3.0",
        "FILE_FORMAT = 'ASCII'",
        f"! MF 6.1 fit of the thesis tire of vehicle {vehicle_name!r} (rollover.vehicle.tire_fit)",
        "[UNITS]",
        "LENGTH = 'meter'",
        "FORCE = 'newton'",
        "ANGLE = 'radians'",
        "MASS = 'kg'",
        "TIME = 'second'",
        "[MODEL]",
        "FITTYP = 61",
        "[DIMENSION]",
        f"UNLOADED_RADIUS = {t.radius!r}",
        "[VERTICAL]",
        f"FNOMIN = {fz0!r}",
        f"VERTICAL_STIFFNESS = {t.vertical_stiffness!r}",
    ]
    for section, entries in values.items():
        lines.append(f"[{section}]")
        lines.extend(f"{name} = {float(value)!r}" for name, value in entries.items())
    return "\n".join(lines) + "\n"
