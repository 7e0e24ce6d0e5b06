"""Vehicles from other tools' files: CommonRoad vehicle parameter sets, MF ``.tir`` tires.

:func:`from_commonroad` maps a CommonRoad vehicle parameter file (the YAML of the
``commonroad-vehicle-models`` package, vehicles 1-3, Althoff & Würsching 2020, Tab. 6-7)
onto a :class:`~rollover.vehicle.record.Vehicle` with the geometry of CommonRoad's multibody model
(``vehicle_dynamics_mb``): every parameter our model has, each with its source in
``Vehicle.sources``, and a list of the file's parameters it cannot carry with the reason.
Vehicle 4, a truck with a semi-trailer, is refused. :func:`with_tir` puts a ``.tir`` tire on
a vehicle the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..runtime.optional import require
from ..units import GRAVITY
from .record import Body, Drivetrain, Steering, Suspension, Tire, Vehicle, VehicleError
from .tir import TirError, check_magic_formula, read_tir

# CommonRoad parameters our model has no place for, and why
_NOT_CARRIED = {
    "l": "vehicle length: the model has no body outline",
    "w": "vehicle width: the model has no body outline (the track is carried)",
    "I_xz_s": "roll-yaw product of inertia: the model's inertia tensor is diagonal",
    "K_ras": (
        "lateral stiffness of the body-axle joint: the model's axles are rigid laterally (in"
        " vehicle_dynamics_mb no moment depends on the joint's offset: it delays the lateral"
        " force, no steady-state effect)"
    ),
    "K_rad": "damping of that lateral compliance: as K_ras",
    "I_uf": "unsprung roll inertia (front): the wheels carry no roll inertia",
    "I_ur": "unsprung roll inertia (rear): as I_uf",
    "h_raf": "roll-axis height (front): the import puts the roll axis at the ground (exact only for 0)",
    "h_rar": "roll-axis height (rear): as h_raf",
    "D_f": "camber gain with suspension travel (front): the model's camber follows the body roll",
    "D_r": "camber gain (rear): as D_f",
    "E_f": "quadratic camber gain (front): as D_f",
    "E_r": "quadratic camber gain (rear): as D_f",
    "steering.min": "the model's steering limit is symmetric (steering.max carried)",
    "steering.v_min": "steering-rate limit: the driver inputs are prescribed",
    "steering.v_max": "steering-rate limit: the driver inputs are prescribed",
    "steering.kappa_dot_max": "curvature-rate limit of planning models",
    "steering.kappa_dot_dot_max": "curvature-rate limit of planning models",
    "longitudinal.a_max": "acceleration limit: used only to size max_drive_torque",
    "longitudinal.j_max": "jerk limit of planning models",
    "longitudinal.j_dot_max": "jerk limit of planning models",
    "longitudinal.v_max": "speed limit of planning models",
    "longitudinal.v_min": "speed limit of planning models",
    "longitudinal.v_switch": "switching speed of the acceleration limit",
}
# CommonRoad's tire parameters that the thesis tire cannot carry (MF shifts and camber);
# each is carried exactly when the file's value is 0 (the thesis tire's own value).
# {effect} is filled in from the value's sign.
_TIRE_NOT_CARRIED = {
    "p_hx1": "horizontal shift of Fx: the thesis tire has none",
    "p_vx1": "vertical shift of Fx: the thesis tire has none",
    "p_dx3": (
        "camber term of the Fx peak, mu_x = p_dx1 (1 - p_dx3 gamma^2), which {effect} the peak"
        " with camber: the thesis tire's peak does not depend on camber"
    ),
    "p_hy1": "horizontal shift of Fy (CommonRoad multiplies it by sign(camber)): none in the thesis tire",
    "p_vy1": "vertical shift of Fy (times sign(camber) in CommonRoad): none in the thesis tire",
    "p_dy3": (
        "camber term of the Fy peak, mu_y = p_dy1 (1 - p_dy3 gamma^2), which {effect} the peak"
        " with camber: the thesis tire's peak does not depend on camber"
    ),
    "r_bx1 r_bx2 r_cx1 r_ex1 r_hx1": (
        "combined-slip weighting of Fx: the thesis tire uses the friction ellipse"
    ),
    "r_by1 r_by2 r_by3 r_cy1 r_ey1 r_hy1 r_vy1 r_vy3 r_vy4 r_vy5 r_vy6": (
        "combined-slip weighting of Fy: the thesis tire uses the friction ellipse"
    ),
}
# .tir parameters the vehicle model does not use
_TIR_NOT_CARRIED = {
    "aligning torque (QBZ*, QCZ*, QDZ*, QEZ*, QHZ*, SSZ*)": (
        "the model steers the wheels kinematically (no Mz)"
    ),
    "overturning and rolling-resistance moments (QSX*, QSY*)": "not in the model's wheel equations",
    "relaxation lengths (PTX*, PTY*), turn slip (PECP*, PDXP*...)": "the tire is steady-state, no turn slip",
    "loaded-radius and contact-patch parameters ([VERTICAL] beyond the stiffness)": (
        "the rolling radius is (2.31) with the file's stiffness"
    ),
}


@dataclass(frozen=True)
class Imported:
    """An imported vehicle and what the import could not carry.

    ``vehicle`` carries the mapped values and their sources; ``not_carried`` maps each
    source parameter left out to the reason.
    """

    vehicle: Vehicle
    not_carried: dict[str, str]


def _flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def read_commonroad(path: str | Path) -> dict[str, Any]:
    """The parameters of a CommonRoad vehicle parameter file (YAML), flattened.

    Parameters
    ----------
    path : str or Path
        A ``parameters_vehicleN.yaml`` file.

    Returns
    -------
    dict
        ``name -> value``, nested tables as ``steering.max``, ``tire.p_cx1``...

    Raises
    ------
    VehicleError
        If the file is missing, not YAML, or not a table.
    """
    yaml = require("yaml", extra="commonroad", purpose="reading CommonRoad's parameter files")
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise VehicleError(f"CommonRoad file {str(p)!r} not found") from None
    except yaml.YAMLError as exc:
        raise VehicleError(f"{p}: not valid YAML: {str(exc).splitlines()[0]}") from None
    if not isinstance(data, dict):
        raise VehicleError(f"{p}: a CommonRoad vehicle file is a table of parameters")
    return _flatten(data)


def _number(params: dict[str, Any], name: str, origin: str) -> float:
    if name not in params:
        raise VehicleError(f"{origin}: missing CommonRoad parameter {name}")
    value = params[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise VehicleError(f"{origin}: CommonRoad parameter {name} must be a finite number, got {value!r}")
    return float(value)


def from_commonroad(
    path: str | Path, tire_params: str | Path | None = None, name: str | None = None
) -> Imported:
    """Map a CommonRoad vehicle parameter file onto our vehicle record.

    Parameters
    ----------
    path : str or Path
        The CommonRoad vehicle YAML (``parameters_vehicle1.yaml`` ...).
    tire_params : str or Path, optional
        CommonRoad's tire YAML (``parameters_tire.yaml``) when the vehicle file has no
        ``tire`` table; default: ``parameters_tire.yaml`` beside ``path``.
    name : str, optional
        The vehicle's name; the file's stem by default.

    Returns
    -------
    Imported
        The vehicle (thesis tire with CommonRoad's pure-slip coefficients) and the
        parameters it cannot carry.

    Raises
    ------
    VehicleError
        On a missing or non-numeric parameter, a vehicle the model cannot represent (a truck
        with a trailer), or a mapped vehicle that fails validation.
    """
    p = Path(path)
    origin = str(p)
    r = _Reading(_read_parameters(p, origin, tire_params), origin)
    body, r_w, h_cg_file = _map_body(r)
    suspension = _map_suspension(r, body.track_front, body.track_rear)
    tire = _map_tire(r, body.mass, r_w)
    steering = _map_steering(r)
    drivetrain = _map_drivetrain(r, body.mass, r_w)
    not_carried = _not_carried(r, h_cg_file, body.cg_height)
    try:
        vehicle = Vehicle(
            name=name or p.stem,
            body=body,
            suspension=suspension,
            tire=tire,
            steering=steering,
            drivetrain=drivetrain,
            description=f"imported from CommonRoad parameters {p.name}",
            sources=tuple(r.src.items()),
        )
    except VehicleError as exc:
        raise VehicleError(f"{origin}: the mapped vehicle is invalid: {exc}") from exc
    return Imported(vehicle, not_carried)


class _Reading:
    """The CommonRoad parameters being mapped, and the source note of every field taken."""

    def __init__(self, cr: dict[str, Any], origin: str):
        self.cr = cr
        self.origin = origin
        self.src: dict[str, str] = {}

    def n(self, key: str) -> float:
        """A parameter, checked to be a finite number."""
        return _number(self.cr, key, self.origin)

    def take(self, field: str, value: Any, how: str) -> Any:
        """``value`` for ``field``, its CommonRoad source noted."""
        self.src[field] = f"commonroad {how}"
        return value


def _read_parameters(p: Path, origin: str, tire_params: str | Path | None) -> dict[str, Any]:
    """The vehicle file's parameters with its tire table (or the tire file's), a trailer refused."""
    cr = read_commonroad(p)
    if any(k.startswith("trailer.") for k in cr):
        # CommonRoad's vehicle 4: a truck with a semi-trailer, for its kinematic model only
        raise VehicleError(
            f"{origin}: a truck with a trailer (CommonRoad's kinematic single-track model with"
            " trailer) cannot be imported: the model is one rigid two-axle body, and the file"
            " has no masses, inertias or suspension"
        )
    if not any(k.startswith("tire.") for k in cr):
        tire_path = Path(tire_params) if tire_params else p.with_name("parameters_tire.yaml")
        if not tire_path.exists():
            raise VehicleError(f"{origin}: no tire table and no tire file {str(tire_path)!r}")
        tire_table = read_commonroad(tire_path)
        cr.update({(k if k.startswith("tire.") else f"tire.{k}"): v for k, v in tire_table.items()})
    return cr


def _map_body(r: _Reading) -> tuple[Body, float, float]:
    """The body: the multibody model's masses and geometry as one rigid body.

    Returns the body, the wheel radius R_w and the file's own h_cg (not used by the model).
    """
    n, take = r.n, r.take
    m, m_s, m_uf, m_ur = n("m"), n("m_s"), n("m_uf"), n("m_ur")
    t_f, t_r = n("T_f"), n("T_r")
    h_cg_file, h_s, r_w = n("h_cg"), n("h_s"), n("R_w")
    a_s, b_s = n("a"), n("b")
    # The multibody model (vehicle_dynamics_mb) is a sprung mass m_s with its CG h_s above
    # the ground and a to the front axle, rolling about a roll axis at h_raf, h_rar (0 in
    # every CommonRoad file: the ground), and two unsprung axle masses at the wheel centres
    # (R_w above the ground) that do not roll with it. Our body is one rigid body:
    # - its CG is the whole vehicle's: forward of the sprung CG by (m_uf a - m_ur b) / m, at
    #   (m_s h_s + (m_uf + m_ur) R_w) / m; then m g b / (a + b) on the front axle is exactly
    #   the multibody model's static load m_s g b_s / (a_s + b_s) + m_uf g (init_mb). The
    #   file's h_cg is not used by the multibody model (its own note: "for conversion to
    #   other vehicle models"); it is kept in the source note.
    # - rolled by phi, our CG moves over the contact patches by mount_below_cg sin(phi), a
    #   weight moment m g mount_below_cg phi on the tire loads. The multibody model's sprung
    #   mass rolls about its roll axis at the ground (h_raf = h_rar = 0), but its suspension
    #   forces act along the body's vertical axis on the axle masses, whose roll moments are
    #   taken about the wheel centres: the suspension forces' lateral components, m_s g sin(phi),
    #   enter at R_w and take back m_s g R_w phi of the sprung weight's m_s g h_s phi
    #   (vehicle_dynamics_mb: sumY_s, sumL and sumL_uf, sumY_uf). Its steady load transfer is
    #   sum T/2 dFz = (m_s h_s + m_u R_w) a_y + m_s g (h_s - R_w) phi (plus the tires' K_lt
    #   term), so mount_below_cg = m_s (h_s - R_w) / m; tests/test_commonroad_consistency.py
    #   checks it within 2 % against the solved steady turns.
    x_cg = (m_uf * a_s - m_ur * b_s) / m  # total CG ahead of the sprung-mass CG [m]
    h_cg = (m_s * h_s + (m_uf + m_ur) * r_w) / m
    body = Body(
        mass=take("body.mass", m, "m"),
        sprung_mass=take("body.sprung_mass", m_s, "m_s"),
        unsprung_mass_front=take("body.unsprung_mass_front", 0.5 * m_uf, "m_uf / 2 (CommonRoad: one axle)"),
        unsprung_mass_rear=take("body.unsprung_mass_rear", 0.5 * m_ur, "m_ur / 2"),
        roll_inertia=take("body.roll_inertia", n("I_Phi_s"), "I_Phi_s (sprung mass only)"),
        pitch_inertia=take("body.pitch_inertia", n("I_y_s"), "I_y_s (sprung mass only)"),
        yaw_inertia=take("body.yaw_inertia", n("I_z"), "I_z"),
        cg_to_front_axle=take(
            "body.cg_to_front_axle", a_s - x_cg, "a - (m_uf a - m_ur b) / m (from the total-mass CG)"
        ),
        cg_to_rear_axle=take("body.cg_to_rear_axle", b_s + x_cg, "b + (m_uf a - m_ur b) / m"),
        track_front=take("body.track_front", t_f, "T_f"),
        track_rear=take("body.track_rear", t_r, "T_r"),
        cg_height=take(
            "body.cg_height",
            h_cg,
            f"(m_s h_s + (m_uf + m_ur) R_w) / m, the multibody model's total-mass CG"
            f" (the file's h_cg = {h_cg_file:g} m is not used by it)",
        ),
        mount_below_cg=take(
            "body.mount_below_cg",
            m_s * (h_s - r_w) / m,
            "m_s (h_s - R_w) / m (the multibody model's weight arm: sprung mass about a roll axis"
            " at the ground, its suspension forces' lateral components at the wheel centres)",
        ),
    )
    return body, r_w, h_cg_file


def _map_suspension(r: _Reading, t_f: float, t_r: float) -> Suspension:
    """The suspension: linear springs, dampers and the roll stiffness as anti-roll bars."""
    n, take = r.n, r.take
    k_tsf, k_tsr = n("K_tsf"), n("K_tsr")
    defaults = Suspension(
        spring_front=(1.0, 0.0, 0.0),
        spring_rear=(1.0, 0.0, 0.0),
        damping_front=1.0,
        damping_rear=1.0,
        anti_roll_front=0.0,
        anti_roll_rear=0.0,
        bump_travel=0.08,
        bump_stiffness=250000.0,
        rebound_travel=0.10,
        rebound_stiffness=250000.0,
        roll_steer_front=0.0,
        roll_steer_rear=0.0,
    )
    suspension = Suspension(
        spring_front=take("suspension.spring_front", (n("K_sf"), 0.0, 0.0), "K_sf (linear: C2 = 0)"),
        spring_rear=take("suspension.spring_rear", (n("K_sr"), 0.0, 0.0), "K_sr (linear: C2 = 0)"),
        damping_front=take("suspension.damping_front", n("K_sdf"), "K_sdf"),
        damping_rear=take("suspension.damping_rear", n("K_sdr"), "K_sdr"),
        anti_roll_front=take(
            "suspension.anti_roll_front", abs(k_tsf) / t_f**2, "|K_tsf| / T_f^2 (roll stiffness to bar rate)"
        ),
        anti_roll_rear=take("suspension.anti_roll_rear", abs(k_tsr) / t_r**2, "|K_tsr| / T_r^2"),
        bump_travel=defaults.bump_travel,
        bump_stiffness=defaults.bump_stiffness,
        rebound_travel=defaults.rebound_travel,
        rebound_stiffness=defaults.rebound_stiffness,
        roll_steer_front=defaults.roll_steer_front,
        roll_steer_rear=defaults.roll_steer_rear,
    )
    for key in ("bump_travel", "bump_stiffness", "rebound_travel", "rebound_stiffness"):
        r.src[f"suspension.{key}"] = "rollover default (CommonRoad has no travel stops)"
    for key in ("roll_steer_front", "roll_steer_rear"):
        r.src[f"suspension.{key}"] = "rollover default 0 (CommonRoad has no roll steer)"
    return suspension


def _map_tire(r: _Reading, m: float, r_w: float) -> Tire:
    """The thesis tire with CommonRoad's pure-slip Magic Formula coefficients."""
    n, take = r.n, r.take
    # the thesis tire with CommonRoad's pure-slip Magic Formula: D = p_d1 Fz, C = p_c1,
    # E = p_e1 and B = K / (C D) = |p_k1| / (p_c1 p_d1), all exact (CommonRoad's tire has
    # no load dependence beyond Fz itself)
    pcx, pdx, pex, pkx = n("tire.p_cx1"), n("tire.p_dx1"), n("tire.p_ex1"), n("tire.p_kx1")
    pcy, pdy, pey, pky = n("tire.p_cy1"), n("tire.p_dy1"), n("tire.p_ey1"), n("tire.p_ky1")
    fz_nominal = m * GRAVITY / 4.0
    # camber: CommonRoad's S_Hy = p_hy3 gamma, S_Vy = p_vy3 gamma Fz, so near zero slip
    # Fy_camber = (p_ky1 p_hy3 + p_vy3) Fz gamma_ISO; the thesis's camber is -gamma_ISO
    camber_per_load = -(pky * r.cr.get("tire.p_hy3", 0.0) + r.cr.get("tire.p_vy3", 0.0))
    tire = Tire(
        radius=take("tire.radius", r_w, "R_w"),
        wheel_inertia=take("tire.wheel_inertia", n("I_y_w"), "I_y_w"),
        vertical_stiffness=take("tire.vertical_stiffness", n("K_zt"), "K_zt"),
        camber_thrust=take(
            "tire.camber_thrust", camber_per_load * fz_nominal, "-(p_ky1 p_hy3 + p_vy3) x nominal load"
        ),
        nominal_load=take("tire.nominal_load", fz_nominal, "m g / 4"),
        lateral_b=take("tire.lateral_b", (abs(pky) / (pcy * pdy), 0.0, 0.0), "|p_ky1| / (p_cy1 p_dy1)"),
        lateral_c=take("tire.lateral_c", (pcy, 0.0, 0.0), "p_cy1"),
        lateral_d=take("tire.lateral_d", (0.0, pdy, 0.0), "p_dy1 Fz"),
        lateral_e=take("tire.lateral_e", (pey, 0.0, 0.0), "p_ey1"),
        tracking_b=take("tire.tracking_b", (pkx / (pcx * pdx), 0.0, 0.0), "p_kx1 / (p_cx1 p_dx1)"),
        tracking_c=take("tire.tracking_c", (pcx, 0.0, 0.0), "p_cx1"),
        tracking_d=take("tire.tracking_d", (0.0, pdx, 0.0), "p_dx1 Fz"),
        tracking_e=take("tire.tracking_e", (pex, 0.0, 0.0), "p_ex1"),
        braking_b=take("tire.braking_b", (pkx / (pcx * pdx), 0.0, 0.0), "p_kx1 / (p_cx1 p_dx1)"),
        braking_c=take("tire.braking_c", (pcx, 0.0, 0.0), "p_cx1"),
        braking_d=take("tire.braking_d", (0.0, pdx, 0.0), "p_dx1 Fz"),
        braking_e=take("tire.braking_e", (pex, 0.0, 0.0), "p_ex1"),
        friction_ellipse=True,
        lateral_compliance=take(
            "tire.lateral_compliance", n("K_lt"), "K_lt (tire, wheel and suspension, per tire)"
        ),
    )
    r.src["tire.friction_ellipse"] = "rollover: combined slip on the friction ellipse (r_* not carried)"
    return tire


def _map_steering(r: _Reading) -> Steering:
    """The steering: the road-wheel limit (CommonRoad steers the road wheels directly)."""
    n, take = r.n, r.take
    steering = Steering(
        ratio=16.0,
        ackermann=True,
        max_road_wheel_angle=take("steering.max_road_wheel_angle", n("steering.max"), "steering.max"),
    )
    r.src["steering.ratio"] = "rollover default 16 (CommonRoad steers the road wheels directly)"
    r.src["steering.ackermann"] = "rollover default (CommonRoad's models have one front steer angle)"
    return steering


def _map_drivetrain(r: _Reading, m: float, r_w: float) -> Drivetrain:
    """The drivetrain: the driven axle, the brake share and a drive torque limit."""
    n, take = r.n, r.take
    t_se = n("T_se")
    axle = "front" if t_se >= 0.99 else "rear" if t_se <= 0.01 else "all"
    drivetrain = Drivetrain(
        driven_axle=take("drivetrain.driven_axle", axle, f"T_se = {t_se:g} (engine torque front share)"),
        brake_front_share=take("drivetrain.brake_front_share", n("T_sb"), "T_sb"),
        max_drive_torque=take(
            "drivetrain.max_drive_torque", m * n("longitudinal.a_max") * r_w, "m a_max R_w (no engine data)"
        ),
    )
    r.src["drivetrain.speed_hold_gain"] = "rollover default"
    return drivetrain


def _not_carried(r: _Reading, h_cg_file: float, h_cg: float) -> dict[str, str]:
    """The file's parameters the vehicle cannot carry, each with the reason."""
    cr = r.cr
    not_carried = {k: why for k, why in _NOT_CARRIED.items() if k in cr}
    # carried exactly: a parameter the model has as zero, when the file's value is zero
    mapped: set[str] = set()
    h_ra = (cr.get("h_raf", 0.0), cr.get("h_rar", 0.0))
    roll_axis_at_ground = h_ra == (0.0, 0.0)
    if roll_axis_at_ground:
        for key in ("h_raf", "h_rar"):
            not_carried.pop(key, None)
            mapped.add(key)
        r.src["body.mount_below_cg"] += "; roll axis at the ground, as h_raf = h_rar = 0 (carried)"
    for keys, why in _TIRE_NOT_CARRIED.items():
        for key in keys.split():
            tire_key = f"tire.{key}"
            if tire_key not in cr:
                continue
            value = cr[tire_key]
            if value == 0:
                mapped.add(tire_key)  # the thesis tire's own value: carried exactly
            else:
                effect = "raises" if value < 0 else "lowers"
                not_carried[tire_key] = why.format(effect=effect) if "{effect}" in why else why
    mapped |= {"m", "m_s", "m_uf", "m_ur", "I_Phi_s", "I_y_s", "I_z", "a", "b", "T_f", "T_r", "h_s", "R_w"}
    mapped |= {"K_lt"}
    # read, but superseded by the multibody model's own geometry (see above)
    not_carried["h_cg"] = (
        f"total-mass CG height {h_cg_file:g} m, not used by the multibody model: cg_height is its"
        f" geometry's (m_s h_s + (m_uf + m_ur) R_w) / m = {h_cg:.4g} m"
    )
    mapped |= {
        "K_sf",
        "K_sr",
        "K_sdf",
        "K_sdr",
        "K_tsf",
        "K_tsr",
        "K_zt",
        "I_y_w",
        "T_se",
        "T_sb",
        "steering.max",
    }
    mapped |= {f"tire.{k}" for k in ("p_cx1", "p_dx1", "p_ex1", "p_kx1", "p_cy1", "p_dy1", "p_ey1", "p_ky1")}
    mapped |= {"tire.p_hy3", "tire.p_vy3"}
    for key in cr:
        if key not in mapped and key not in not_carried:
            not_carried[key] = "no counterpart in the model"
    return not_carried


def with_tir(vehicle: Vehicle, tir_path: str | Path, rear: str | Path | None = None) -> Imported:
    """Put an MF ``.tir`` tire on a vehicle (``tire.model = "mf61"``).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    tir_path : str or Path
        The property file of the front tires (both axles without ``rear``).
    rear : str or Path, optional
        The property file of the rear tires.

    Returns
    -------
    Imported
        The vehicle with the file's radius, vertical stiffness and nominal load, and the
        file's groups of parameters the model does not use.

    Raises
    ------
    VehicleError
        If a file is malformed or not an MF 5.2 / 6.x file.
    """
    try:
        tire = read_tir(tir_path)
        check_magic_formula(tire)
        if rear is not None:
            check_magic_formula(read_tir(rear))
    except TirError as exc:
        raise VehicleError(str(exc)) from exc
    changes: dict[str, Any] = {"model": "mf61", "file": str(Path(tir_path).resolve())}
    src = dict(vehicle.sources)
    src["tire.file"] = f"--tire {Path(tir_path).name}"
    if rear is not None:
        changes["file_rear"] = str(Path(rear).resolve())
        src["tire.file_rear"] = f"--tire-rear {Path(rear).name}"
    for field, key in (("radius", "UNLOADED_RADIUS"), ("vertical_stiffness", "VERTICAL_STIFFNESS")):
        if key in tire.numbers:
            changes[field] = tire.numbers[key]
            src[f"tire.{field}"] = f"{Path(tir_path).name} {key}"
    changes["nominal_load"] = tire.numbers["FNOMIN"]
    src["tire.nominal_load"] = f"{Path(tir_path).name} FNOMIN"
    not_carried = dict(_TIR_NOT_CARRIED)
    if "MASS" in tire.numbers:
        not_carried["MASS (tire mass)"] = "the body's unsprung masses carry the wheel mass"
    if "IYY" in tire.numbers:
        not_carried["IYY (tire spin inertia)"] = "kept the vehicle's wheel_inertia (wheel and rim together)"
    src["tire.lateral_b"] = "thesis set kept for the reduced models (the full car uses the .tir)"
    out = vehicle.with_changes(tire=changes, sources=tuple(src.items()))
    return Imported(out, not_carried)
