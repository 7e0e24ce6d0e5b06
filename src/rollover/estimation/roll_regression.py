"""The CG height over a log by the roll regression: a roll source feeding the RLS of Rajamani V.

:func:`estimate_cg_height` takes the roll from one of :mod:`rollover.estimation.roll_sources`,
the restoring moment from the file's full car loaded to the estimated mass
(:func:`loaded_vehicle`, :mod:`rollover.estimation.roll_moment`) and runs
:class:`rollover.estimation.cg_height.CgHeightEstimator` over the log; :func:`cg_height_summary`
sums its result up against the vehicle file. The physical bounds of a CG height
(:func:`cg_height_bounds`) and the roll axis (:func:`roll_axis_height`) are here too.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY
from ..vehicle.record import Vehicle
from . import signals as S
from .cg_height import CgHeightEstimator, RlsSettings
from .roll_moment import RollMomentError, cached_roll_moment_curve, suspension_roll_gains
from .roll_sources import observer_roll, quasi_steady, resolve_roll_source, suspension_roll, tilt_roll
from .runner import EstimationError, _bank_series, estimate

ROLL_AXIS_SOURCE = "geometry"


def roll_axis_height(vehicle: Vehicle) -> float:
    """Height of the roll axis above the ground [m], from the vehicle's geometry.

    :meth:`rollover.models.roll_plane.RollPlaneParams.from_vehicle` rolls the full car about
    an axis on the ground (the tire patches), with the weight's arm at the mounts' depth below
    the CG (``gravity_arm``); its h_R is therefore the CG height above that axis.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
        0.0 for the full-car model of this package.
    """
    return 0.0


def cg_height_bounds(vehicle: Vehicle) -> tuple[float, float]:
    """The physically possible CG heights above the ground [m].

    Below the wheel centre (the tire radius) no car carries its CG; above the smaller of
    2.5 x the track (an SSF of 0.2, a car that tips over standing) and the vehicle file's CG
    + 1 m (a roof load cannot lift the CG of the whole car by more) it is no estimate either.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    tuple of float
        ``(low, high)``.
    """
    return vehicle.tire.radius, min(2.5 * vehicle.track, vehicle.body.cg_height + 1.0)


def loaded_vehicle(vehicle: Vehicle, mass: float) -> Vehicle:
    """The vehicle carrying ``mass - vehicle mass`` as sprung payload at its CG.

    The springs are progressive: a payload compresses them into a stiffer range, raising the
    roll stiffness and the suspension's share of the roll (2-4 % for 300 kg on the thesis car).
    The CG height is left as it is (it is what the estimator is after).

    Parameters
    ----------
    vehicle : Vehicle
        The nominal vehicle.
    mass : float
        The loaded mass [kg].

    Returns
    -------
    Vehicle
        The vehicle itself when the mass is within 1 kg of its own or the springs cannot carry it.
    """
    from ..vehicle.record import VehicleError

    b = vehicle.body
    payload = float(mass) - b.mass
    if not math.isfinite(payload) or abs(payload) < 1.0:
        return vehicle
    try:
        loaded = vehicle.with_changes(body={"mass": b.mass + payload, "sprung_mass": b.sprung_mass + payload})
        loaded.static_compressions  # noqa: B018 (the springs must carry it)
    except (VehicleError, ValueError):
        return vehicle
    return loaded


def effective_roll_damping(vehicle: Vehicle) -> float:
    """The roll damping the body's roll rate sees through the tires [N m s/rad].

    A damper in parallel with the suspension's roll stiffness K_s, in series with the tires'
    K_t, acts at low frequency as C_s / (1 + K_s / K_t)^2: the damper moves with the
    suspension's share of the roll only, and its moment reaches the road through the tires'
    deflection. On the thesis car that is 0.48 of C_s; a regression of the full car's roll
    moment on the roll rate and acceleration finds 0.44-0.53 (docs/estimation.md).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
        Sum over the axles of c_axle T^2 / 2 / gain^2.
    """
    b, s = vehicle.body, vehicle.suspension
    gains = suspension_roll_gains(vehicle)
    return (
        s.damping_front * b.track_front**2 / 2 / gains[0] ** 2
        + s.damping_rear * b.track_rear**2 / 2 / gains[1] ** 2
    )


CURVE_MASS_STEP = 10.0  # kg: the full car's roll-moment curve is solved per 10 kg of estimated mass


class _LoadedModels:
    """Roll stiffness, damping and suspension-roll gains at a mass, cached in 5 kg steps; the
    full car's roll-moment curve (:mod:`rollover.estimation.roll_moment`) in 10 kg steps."""

    def __init__(self, vehicle: Vehicle) -> None:
        self.vehicle = vehicle
        self.cache: dict[int, tuple[float, float, float, float]] = {}

    def curve_key(self, mass: float) -> int:
        """The curve's cache key of a mass (the file's mass where it is not finite)."""
        m = mass if math.isfinite(mass) and mass > 0 else self.vehicle.body.mass
        return round(m / CURVE_MASS_STEP)

    def curve(self, key: int):
        """The roll-moment curve of the file's car loaded to ``key`` x 10 kg."""
        return cached_roll_moment_curve(loaded_vehicle(self.vehicle, key * CURVE_MASS_STEP))

    def at(self, mass: float) -> tuple[float, float, float, float]:
        """(roll stiffness, roll damping, front and rear suspension-roll gains) at ``mass``."""
        key = round(mass / 5.0)
        if key not in self.cache:
            v = loaded_vehicle(self.vehicle, key * 5.0)
            self.cache[key] = (
                RollPlaneParams.from_vehicle(v).roll_stiffness,
                effective_roll_damping(v),
                *suspension_roll_gains(v),
            )
        return self.cache[key]


def suspension_near_stops(log: pd.DataFrame, vehicle: Vehicle, share: float) -> np.ndarray:
    """Whether any suspension deflection reading uses more than ``share`` of its travel.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log; without the ``meas_susp_*`` columns nothing is near the stops.
    vehicle : Vehicle
        The vehicle (bump and rebound travel beyond static).
    share : float
        Share of the travel [-].

    Returns
    -------
    numpy.ndarray
        Boolean per sample.
    """
    n = len(log)
    near = np.zeros(n, dtype=bool)
    s = vehicle.suspension
    for corner in ("fl", "fr", "rr", "rl"):
        col = f"meas_susp_{corner}"
        if col in log.columns:
            d = log[col].to_numpy(dtype=float)
            near |= (d > share * s.bump_travel) | (d < -share * s.rebound_travel)
    return near


def _road_lateral_acceleration(a_body: np.ndarray, roll: np.ndarray, banks: np.ndarray) -> np.ndarray:
    """The body accelerometer's gravity share removed: the road-plane lateral acceleration [m/s^2]
    (NaN where the reading or the roll is missing)."""
    with np.errstate(invalid="ignore"):
        return (np.asarray(a_body, dtype=float) - GRAVITY * np.cos(banks) * np.sin(roll)) / np.cos(roll)


def estimate_cg_height(
    log: pd.DataFrame,
    vehicle: Vehicle,
    settings: RlsSettings | None = None,
    roll_source: str = "suspension",
    bank: float | None = None,
    mass: float | np.ndarray | None = None,
    roll_moment: str = "full-car",
) -> pd.DataFrame:
    """CG height above the ground over a log: a roll observer feeding the RLS of Rajamani V.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log.
    vehicle : Vehicle
        The vehicle (m, k, c, l_s, I_xx of its roll-plane equivalent).
    settings : RlsSettings, optional
        RLS settings; the physical bounds default to :func:`cg_height_bounds`; without
        settings the prior is the vehicle file's CG height with a sigma of 10 cm.
    roll_source : str
        Where the roll comes from: ``suspension`` (:func:`suspension_roll`, the default: it
        holds in transients), ``observer`` (:func:`observer_roll`: the IMU and the wheel speed,
        for a car without suspension sensors), ``auto`` (:func:`resolve_roll_source`: the
        suspension where the log has the four deflections, else the observer), ``tilt``
        (:func:`tilt_roll` on the log's ``meas_tilt``: model-free, but the tilt sensor reads the
        sideslip's rate and the estimate runs 15-25 % low in a sine with dwell),
        any observer of :func:`estimate` (``kinematic`` ...), or ``truth`` for a log's
        ``roll`` column.
    bank : float, optional
        Known road bank [rad].
    mass : float or numpy.ndarray, optional
        The vehicle's mass [kg], fixed or per sample (from :func:`rollover.estimation.mass.estimate_mass`);
        default the vehicle file's. The roll moment is m a_y h: a payload the estimator is not told
        about reads as a CG raised by the payload's share of the mass. The roll inertia moves with
        the mass and the estimate as a payload would
        (:func:`rollover.estimation.cg_height.loaded_roll_inertia`).
    roll_moment : str
        The regression's restoring moment: ``full-car`` (default) takes the file's full car at the
        estimated mass, solved once per vehicle and 10 kg of mass
        (:func:`rollover.estimation.roll_moment.roll_moment_curve`: the rolled track, the lateral
        forces' arm at the ground, the body's rise, the springs' secant rate), as a secant roll
        stiffness per sample, and with the ``suspension`` roll source maps the reading to the
        body roll through it; ``linear`` keeps the roll-plane equivalent's k sin(phi), which reads
        the height high by about 0.08 % per deg^2 of roll on the thesis sedan.

    Returns
    -------
    pandas.DataFrame
        ``t, cg_height`` (above the ground, NaN-free), ``cg_height_sigma``,
        ``cg_height_above_roll_axis``, ``roll_axis_height``, ``ssf`` (track / (2 cg_height)),
        ``excited`` (the sample updated the estimate), ``valid`` (the estimate lies within
        the physical bounds), ``updating`` (as ``excited``) and the ``forgetting`` factor
        used. ``attrs["roll_axis_source"]`` is ``"geometry"``; ``attrs["roll_source"]`` the roll
        source taken, ``attrs["roll_source_detail"]`` how, ``attrs["roll_offset_sigma"]`` the
        standard deviation of the roll's offset [rad] (the observer's, 0 otherwise) and
        ``attrs["roll_rms"]`` the RMS roll of the updating samples [rad].
    """
    if roll_moment not in ("full-car", "linear"):
        raise EstimationError(f"roll_moment must be 'full-car' or 'linear', got {roll_moment!r}")
    params = RollPlaneParams.from_vehicle(vehicle)
    axis = roll_axis_height(vehicle)
    t = log["t"].to_numpy(dtype=float)
    n = len(t)
    masses = np.full(n, vehicle.body.mass)
    if mass is not None:
        masses = np.broadcast_to(np.asarray(mass, dtype=float), (n,))
    models = _LoadedModels(vehicle)
    loaded = np.array([models.at(m) if math.isfinite(m) else models.at(vehicle.body.mass) for m in masses])
    stiffness, damping, gain_front, gain_rear = loaded.T
    low, high = cg_height_bounds(vehicle)
    settings = _bounded_settings(settings, vehicle, axis, low, high)
    rls = CgHeightEstimator(params, settings)
    z_all = S.measurement_matrix(log)
    roll_source, roll, roll_offset, roll_how = _source_roll(
        log, vehicle, roll_source, bank, (gain_front, gain_rear)
    )
    banks = _bank_series(log, bank)
    on_stops = suspension_near_stops(log, vehicle, settings.max_travel_share)
    if roll_moment == "full-car":
        roll, stiffness = _full_car_roll_moment(models, masses, roll, stiffness, roll_source, z_all, banks)
    a_all = _road_lateral_acceleration(z_all[:, S.AY], roll, banks)
    a_all[on_stops] = math.nan  # outside the linear regime: no update
    if roll_source == "observer":
        a_all[~quasi_steady(log)] = math.nan  # the tilt reads the sideslip's rate in transients
    h, sigma, lam, excited = _run_rls(rls, t, roll, z_all, a_all, masses, stiffness, damping)
    out = _estimates_table(vehicle, t, h, sigma, lam, excited, axis, low, high)
    out.attrs["roll_axis_source"] = ROLL_AXIS_SOURCE
    out.attrs["rejected"] = rls.rejected
    out.attrs["roll_source"] = roll_source
    out.attrs["roll_source_detail"] = roll_how
    out.attrs["roll_offset_sigma"] = roll_offset
    out.attrs["roll_rms"] = float(np.sqrt(np.mean(np.square(roll[excited])))) if excited.any() else math.nan
    return out


def _bounded_settings(settings: RlsSettings | None, vehicle: Vehicle, axis: float, low: float, high: float):
    """The RLS settings: the file's CG with a 10 cm sigma without settings; the physical bounds
    (:func:`cg_height_bounds`) where the settings leave the height unbounded."""
    import dataclasses

    if settings is None:
        # the file's CG is known to about +-10 cm (passengers, a roof load): the prior's sigma
        settings = RlsSettings(prior=vehicle.body.cg_height - axis, prior_covariance=0.1**2)
    if settings.min_height == 0.0 and math.isinf(settings.max_height):
        settings = dataclasses.replace(settings, min_height=max(low - axis, 0.0), max_height=high - axis)
    return settings


def _source_roll(log: pd.DataFrame, vehicle: Vehicle, roll_source: str, bank: float | None, gains):
    """The roll source resolved, the roll per sample [rad], its offset's sigma [rad] and how it
    was found (``estimate_cg_height``'s ``roll_source``)."""
    roll_offset, roll_how = 0.0, ""
    if roll_source in ("auto", "observer"):
        roll_source = resolve_roll_source(log.columns, roll_source)
    if roll_source == "observer":
        roll, roll_offset, roll_how = observer_roll(log, _bank_series(log, bank))
    elif roll_source == "truth":
        if "roll" not in log.columns:
            raise EstimationError("roll_source 'truth' needs a 'roll' column")
        roll = log["roll"].to_numpy(dtype=float)
    elif roll_source == "suspension":
        resolve_roll_source(log.columns, "suspension")  # refuses a log without the four columns
        roll_how = "the four suspension deflections"
        roll = suspension_roll(log, vehicle, gains=gains)
    elif roll_source == "tilt":
        if "meas_tilt" not in log.columns:
            raise EstimationError("roll_source 'tilt' needs a 'meas_tilt' column")
        roll = tilt_roll(log)
    else:
        roll = estimate(log, roll_source, vehicle, bank=bank)["roll"].to_numpy()
    return roll_source, roll, roll_offset, roll_how


def _full_car_roll_moment(models, masses, roll, stiffness, roll_source: str, z_all, banks):
    """The body roll and the secant roll stiffness per sample from the full car's roll-moment
    curve at each sample's mass (the linear k where no equilibrium is solved)."""
    keys = np.array([models.curve_key(m) for m in masses])
    stiffness = np.array(stiffness, dtype=float)
    body_roll = np.array(roll, dtype=float)
    for key in np.unique(keys):
        rows = keys == key
        try:
            curve = models.curve(int(key))
        except RollMomentError:
            continue  # no equilibrium solved (a car that lifts a wheel standing): the linear k
        if roll_source == "suspension":
            body_roll[rows] = curve.true_roll(roll[rows])  # the reading's own nonlinearity
        a_rows = _road_lateral_acceleration(z_all[rows, S.AY], body_roll[rows], banks[rows])
        stiffness[rows] = curve.secant_stiffness(body_roll[rows], a_rows, z_all[rows, S.YAW_RATE], GRAVITY)
    return body_roll, stiffness


def _run_rls(rls: CgHeightEstimator, t, roll, z_all, a_all, masses, stiffness, damping):
    """Step the RLS over the samples: the height above the roll axis, its sigma, the forgetting
    factor used and whether the sample updated it, per sample."""
    n = len(t)
    h = np.empty(n)
    sigma = np.empty(n)
    lam = np.empty(n)
    excited = np.zeros(n, dtype=bool)
    for k in range(n):
        h[k] = rls.step(
            t[k],
            roll[k],
            z_all[k, S.ROLL_RATE],
            a_all[k],
            mass=masses[k],
            roll_stiffness=stiffness[k],
            roll_damping=damping[k],
        )
        sigma[k] = rls.sigma
        lam[k] = rls.forgetting_used
        excited[k] = rls.excited
    return h, sigma, lam, excited


def _estimates_table(vehicle: Vehicle, t, h, sigma, lam, excited, axis: float, low: float, high: float):
    """``estimate_cg_height``'s columns from the RLS's per-sample output."""
    n = len(t)
    above = h + axis
    return pd.DataFrame(
        {
            "t": t,
            "cg_height": above,
            "cg_height_sigma": sigma,
            "cg_height_above_roll_axis": h,
            "roll_axis_height": np.full(n, axis),
            "ssf": vehicle.track / (2.0 * above),
            "excited": excited,
            "valid": (above >= low) & (above <= high),
            "updating": excited,
            "forgetting": lam,
        }
    )


def cg_height_summary(estimates: pd.DataFrame, vehicle: Vehicle) -> dict:
    """The final CG-height estimate against the vehicle file's.

    Parameters
    ----------
    estimates : pandas.DataFrame
        From :func:`estimate_cg_height`.
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    dict
        ``final_cg_height_m`` (above the ground), ``final_cg_height_sigma_m``,
        ``static_stability_factor`` (of the final estimate), ``roll_axis_source``,
        ``roll_axis_height_m``, ``updates`` (samples that updated the RLS), ``informative_s``
        (their total duration), ``informative`` (any update), ``rejected`` (updates refused
        as physically impossible) and ``vehicle_cg_height_m``.
    """
    t = estimates["t"].to_numpy(dtype=float)
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if len(t) > 1 else 0.0))
    excited = estimates["excited"].to_numpy(dtype=bool)
    return {
        "final_cg_height_m": float(estimates["cg_height"].iloc[-1]),
        "final_cg_height_sigma_m": float(estimates["cg_height_sigma"].iloc[-1]),
        "static_stability_factor": float(estimates["ssf"].iloc[-1]),
        "roll_axis_source": estimates.attrs.get("roll_axis_source", ROLL_AXIS_SOURCE),
        "roll_axis_height_m": float(estimates["roll_axis_height"].iloc[-1]),
        "updates": int(excited.sum()),
        "informative_s": float(dt[excited].sum()),
        "informative": bool(excited.any()),
        "rejected": int(estimates.attrs.get("rejected", 0)),
        "vehicle_cg_height_m": vehicle.body.cg_height,
    }
