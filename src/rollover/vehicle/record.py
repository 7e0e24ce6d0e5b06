"""Vehicle parameters: typed immutable records, presets, TOML files and validation.

Every quantity is SI (kg, m, s, N, rad). A vehicle is one TOML file with the sections
``[body]``, ``[suspension]``, ``[tire]``, ``[steering]`` and ``[drivetrain]``; the bundled
presets live in ``rollover/data/vehicles`` (one file a vehicle) and are loaded the same way
as a user's file, so a preset printed with ``rollover vehicle show NAME --toml`` and loaded
again with ``--vehicle FILE`` is the same vehicle.

Symbols of the thesis (Hsu 2006, Appendix B) appear only in the comments that map a field to
its source: ``m_vehicle``, ``I_x``, ``sb_1``, ``C_1`` ...
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w
from scipy.optimize import brentq

from ..config import ConfigModel, validate_record
from ..config import validate as validate_table
from ..errors import RolloverError
from ..names import DEFAULT_VEHICLE  # noqa: F401 - the default preset, declared with the CLI's names
from ..units import GRAVITY
from .schema import (
    _BodySchema,
    _DrivetrainSchema,
    _SteeringSchema,
    _SuspensionSchema,
    _TireSchema,
    _VehicleFile,
)
from .tir import TirError, check_magic_formula, read_tir_cached

Poly = tuple[float, float, float]  # c0 + c1*Fz + c2*Fz^2, Fz in N


class VehicleError(RolloverError, ValueError):
    """A vehicle file or parameter record is invalid; the message names the field."""


@dataclass(frozen=True)
class Body:
    """Masses, inertias and geometry of the body (thesis Table B.1)."""

    mass: float  # m_vehicle: total mass, sprung + 4 unsprung [kg]
    sprung_mass: float  # m_s [kg]
    unsprung_mass_front: float  # m_u1 = m_u2, one wheel [kg]
    unsprung_mass_rear: float  # m_u3 = m_u4, one wheel [kg]
    roll_inertia: float  # I_x about the CG [kg m^2]
    pitch_inertia: float  # I_y [kg m^2]
    yaw_inertia: float  # I_z [kg m^2]
    cg_to_front_axle: float  # l_1 [m]
    cg_to_rear_axle: float  # l_2 [m]
    track_front: float  # sb_1, tread width [m]
    track_rear: float  # sb_2 [m]
    cg_height: float  # Z: CG above the road at static equilibrium [m]
    mount_below_cg: float  # h/2: suspension mounts below the CG [m]


@dataclass(frozen=True)
class Suspension:
    """Progressive spring K = C1 exp(C2 (H - C3)), damper, stops, anti-roll bars (2.29)."""

    spring_front: tuple[float, float, float]  # (C_1 [N/m], C_2 [1/m], C_3 [m])
    spring_rear: tuple[float, float, float]
    damping_front: float  # D_damper, one corner [N s/m]
    damping_rear: float
    anti_roll_front: float  # bar rate at the wheel, force per unit left-right difference [N/m]
    anti_roll_rear: float
    bump_travel: float  # compression beyond static where the bump stop engages [m]
    bump_stiffness: float  # bump-stop rate [N/m]
    rebound_travel: float  # extension beyond static where the rebound stop engages [m]
    rebound_stiffness: float  # rebound-stop rate [N/m]
    roll_steer_front: float  # kappa_1,2 in (2.35) [rad/rad]
    roll_steer_rear: float  # kappa_3,4 [rad/rad]


@dataclass(frozen=True)
class Tire:
    """Magic-formula tire with load-dependent coefficients (Tables B.3-B.5).

    Each coefficient is a polynomial in the normal load Fz [N]: ``c0 + c1 Fz + c2 Fz^2``.
    Slip ratio is a fraction, slip angle in radians.
    """

    radius: float  # r, unloaded [m]
    wheel_inertia: float  # I_wheel [kg m^2]
    vertical_stiffness: float  # K_vertical [N/m]
    camber_thrust: float  # gamma at nominal load [N/rad]
    nominal_load: float  # load at which camber_thrust applies [N]
    lateral_b: Poly
    lateral_c: Poly
    lateral_d: Poly
    lateral_e: Poly
    tracking_b: Poly  # longitudinal, driving ("tracking") set of Table B.4
    tracking_c: Poly
    tracking_d: Poly
    tracking_e: Poly
    braking_b: Poly  # longitudinal, braking set of Table B.4
    braking_c: Poly
    braking_d: Poly
    braking_e: Poly
    friction_ellipse: bool = True  # limit combined force to the ellipse of the two peaks
    # share of the load change that moves the rolling radius (2.31): 0 evaluates it at the
    # static load (default), 1 is (2.31) with the instantaneous load (unstable: errata T10)
    rolling_radius_load_share: float = 0.0
    # lateral compliance of tire, wheel and suspension, per tire [m/N]: the contact (load)
    # point moves along the wheel's lateral axis by lateral_compliance * F_y, toward the
    # lateral force (the inside of the turn), which narrows the loaded track and moves the
    # normal loads' moment arms (docs/model.md, "Lateral compliance"); 0 (default): off
    lateral_compliance: float = 0.0
    # "thesis": the load-polynomial set above; "mf61": the Magic Formula 6.1 tire of the
    # property file ``file`` (rear axle: ``file_rear`` when given), docs/tires.md. The
    # thesis set stays the reduced models' and the analysis tools' tire.
    model: str = "thesis"
    file: str = ""  # .tir of the front axle (both axles without file_rear)
    file_rear: str = ""  # .tir of the rear axle


@dataclass(frozen=True)
class Steering:
    """Handwheel to road wheel: constant ratio, Ackermann geometry (2.27)."""

    ratio: float  # handwheel angle / mean front road-wheel angle [-]
    ackermann: bool = True
    max_road_wheel_angle: float = 0.6  # [rad]


@dataclass(frozen=True)
class Drivetrain:
    """Drive and brake torque distribution (2.36)."""

    driven_axle: str = "front"  # "front" (thesis), "rear" or "all"
    brake_front_share: float = 0.65  # fraction of brake torque on the front axle
    max_drive_torque: float = 4000.0  # at the wheels, total [N m]
    speed_hold_gain: float = 2.0  # speed controller: drive torque per speed error / (m r) [1/s]


@dataclass(frozen=True)
class Vehicle:
    """A complete vehicle: the record every model takes."""

    name: str
    body: Body
    suspension: Suspension
    tire: Tire
    steering: Steering = field(default_factory=lambda: Steering(ratio=16.0))
    drivetrain: Drivetrain = field(default_factory=Drivetrain)
    description: str = ""
    # where values came from: ("section.field", "source") pairs, e.g. an import's
    # ("body.mass", "commonroad m"); unlisted values are the file's own
    sources: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        validate(self)

    # -- derived quantities ---------------------------------------------------------------
    @property
    def wheelbase(self) -> float:
        """Front to rear axle distance l_1 + l_2 [m]."""
        return self.body.cg_to_front_axle + self.body.cg_to_rear_axle

    @property
    def track(self) -> float:
        """Mean of front and rear track [m]."""
        return 0.5 * (self.body.track_front + self.body.track_rear)

    @property
    def static_stability_factor(self) -> float:
        """SSF = T / (2 h), the rigid-vehicle tip-up lateral acceleration in g."""
        return self.track / (2.0 * self.body.cg_height)

    @property
    def critical_roll(self) -> float:
        """Static tip angle atan(T / 2h) [rad], the default rollover threshold."""
        return math.atan(self.static_stability_factor)

    @cached_property
    def static_loads(self) -> tuple[float, float, float, float]:
        """Tire normal loads at rest on a flat road, wheels 1-4 (FL, FR, RR, RL) [N]."""
        b = self.body
        front = 0.5 * b.mass * GRAVITY * b.cg_to_rear_axle / self.wheelbase
        rear = 0.5 * b.mass * GRAVITY * b.cg_to_front_axle / self.wheelbase
        return (front, front, rear, rear)

    @cached_property
    def static_compressions(self) -> tuple[float, float, float, float]:
        """Spring compressions H_i at rest on a flat road, wheels 1-4 [m]."""
        b, s = self.body, self.suspension
        f_front = self.static_loads[0] - b.unsprung_mass_front * GRAVITY
        f_rear = self.static_loads[2] - b.unsprung_mass_rear * GRAVITY
        h_front = solve_spring_compression(s.spring_front, f_front)
        h_rear = solve_spring_compression(s.spring_rear, f_rear)
        return (h_front, h_front, h_rear, h_rear)

    def with_changes(self, **sections: dict[str, Any]) -> Vehicle:
        """A copy with fields changed, e.g. ``v.with_changes(body={"cg_height": 0.8})``.

        Parameters
        ----------
        **sections : dict
            Section name (``body``, ``suspension``, ``tire``, ``steering``, ``drivetrain``,
            or ``name``/``description`` with a string) mapped to the fields to change.

        Returns
        -------
        Vehicle
            The changed vehicle, validated.
        """
        kwargs: dict[str, Any] = {}
        for key, value in sections.items():
            if key in ("name", "description", "sources"):
                kwargs[key] = value
            elif key in _SECTIONS:
                kwargs[key] = replace(getattr(self, key), **value)
            else:
                raise VehicleError(f"unknown section {key!r}; known: {', '.join(_SECTIONS)}")
        return replace(self, **kwargs)

    def to_dict(self) -> dict[str, Any]:
        """The vehicle as nested plain data, the layout of its TOML file.

        Returns
        -------
        dict
            ``name``, ``description`` and one table a section.
        """
        out: dict[str, Any] = {"name": self.name, "description": self.description}
        for sec in _SECTIONS:
            d = asdict(getattr(self, sec))
            out[sec] = {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}
            if sec == "tire" and self.tire.model == "thesis":
                for key in ("model", "file", "file_rear"):
                    out[sec].pop(key)  # a thesis-tire file stays as it was
            elif sec == "tire" and not self.tire.file_rear:
                out[sec].pop("file_rear")
            if sec == "tire" and self.tire.lateral_compliance == 0.0:
                out[sec].pop("lateral_compliance")  # off: files without it stay as they were
        if self.sources:
            out["sources"] = dict(self.sources)
        return out

    def tire_files(self) -> tuple[str, str]:
        """The property files of the front and rear tires ("" for the thesis tire).

        Returns
        -------
        (str, str)
            Front and rear ``.tir`` paths.
        """
        if self.tire.model != "mf61":
            return "", ""
        return self.tire.file, self.tire.file_rear or self.tire.file

    def to_toml(self) -> str:
        """The TOML text that :func:`load_vehicle` reads back into this vehicle.

        Returns
        -------
        str
            TOML document.
        """
        header = (
            f"# rollover vehicle file: {self.name}\n"
            "# SI units throughout (kg, m, s, N, rad). Polynomials are c0 + c1*Fz + c2*Fz^2.\n"
        )
        return header + tomli_w.dumps(self.to_dict())

    def save(self, path: str | Path) -> None:
        """Write the vehicle as a TOML file.

        Parameters
        ----------
        path : str or Path
            Destination file.
        """
        from ..io.tables import atomic_write

        text = self.to_toml()
        with atomic_write(path) as tmp:  # a complete file or none
            tmp.write_text(text, encoding="utf-8")


_SECTIONS: dict[str, type] = {
    "body": Body,
    "suspension": Suspension,
    "tire": Tire,
    "steering": Steering,
    "drivetrain": Drivetrain,
}


def spring_force(spring: tuple[float, float, float], compression: float) -> float:
    """Force of the progressive spring K(H) H with K = C1 exp(C2 (H - C3)), thesis (2.29).

    Parameters
    ----------
    spring : tuple of float
        (C1 [N/m], C2 [1/m], C3 [m]).
    compression : float
        Spring compression H [m].

    Returns
    -------
    float
        Spring force [N], positive in compression.
    """
    c1, c2, c3 = spring
    return c1 * math.exp(c2 * (compression - c3)) * compression


def solve_spring_compression(spring: tuple[float, float, float], load: float) -> float:
    """Compression at which the progressive spring carries ``load`` (Newton's method).

    Parameters
    ----------
    spring : tuple of float
        (C1, C2, C3) of the spring.
    load : float
        Force the spring must carry [N], positive.

    Returns
    -------
    float
        The compression H [m].
    """
    if not load > 0.0:
        raise VehicleError(f"a spring must carry a positive static load, got {load:g} N")
    # K(H) H is strictly increasing for H > 0, so the root is unique and brentq brackets it.
    hi = 1.0
    while spring_force(spring, hi) < load:
        hi *= 2.0
        if hi > 64.0:
            raise VehicleError(f"spring {spring} cannot carry {load:g} N")
    return float(brentq(lambda h: spring_force(spring, h) - load, 0.0, hi, xtol=1e-15, rtol=1e-15))


# -- validation ---------------------------------------------------------------------------

# each section record and its schema
_SCHEMAS: dict[type, type[ConfigModel]] = {
    Body: _BodySchema,
    Suspension: _SuspensionSchema,
    Tire: _TireSchema,
    Steering: _SteeringSchema,
    Drivetrain: _DrivetrainSchema,
}


def _record(cls: type, table: ConfigModel) -> Any:
    """The section record a validated table builds (lists become the record's tuples)."""
    values = {k: tuple(v) if isinstance(v, list) else v for k, v in table}
    return cls(**values)


def validate(v: Vehicle) -> None:
    """Check a vehicle for missing, non-finite, out-of-range or inconsistent values.

    Parameters
    ----------
    v : Vehicle
        The vehicle to check.

    Raises
    ------
    VehicleError
        Naming the first offending field and the value found.
    """
    if not isinstance(v.name, str) or not v.name:
        raise VehicleError("name must be a non-empty string")
    for sec, cls in _SECTIONS.items():
        rec = getattr(v, sec)
        if not isinstance(rec, cls):
            raise VehicleError(f"section {sec} must be a {cls.__name__}, got {type(rec).__name__}")
        # the record holds tuples (frozen, hashable); a list is only the TOML spelling
        listed = next((f.name for f in fields(rec) if isinstance(getattr(rec, f.name), list)), None)
        if listed is not None:
            raise VehicleError(f"[{sec}] {listed} must be a tuple of 3 numbers, got {getattr(rec, listed)!r}")
        validate_record(_SCHEMAS[cls], rec, "", VehicleError, sec)
    b = v.body
    unsprung = 2.0 * (b.unsprung_mass_front + b.unsprung_mass_rear)
    if abs(b.sprung_mass + unsprung - b.mass) > 0.01 * b.mass:
        raise VehicleError(
            f"body.mass = {b.mass:g} kg differs by more than 1 % from sprung_mass + 4 unsprung"
            f" masses = {b.sprung_mass + unsprung:g} kg"
        )
    if b.mount_below_cg >= b.cg_height:
        raise VehicleError("body.mount_below_cg must be less than body.cg_height")
    for axle in ("front", "rear"):
        c1, c2, c3 = getattr(v.suspension, f"spring_{axle}")
        if c1 <= 0:
            raise VehicleError(f"suspension.spring_{axle}[0] (C1) must be > 0, got {c1:g}")
        if not 0.0 <= c2 <= 1000.0:
            raise VehicleError(f"suspension.spring_{axle}[1] (C2) = {c2:g} 1/m is outside [0, 1000]")
        if not -1.0 <= c3 <= 2.0:
            raise VehicleError(f"suspension.spring_{axle}[2] (C3) = {c3:g} m is outside [-1, 2]")
    t = v.tire
    if t.model == "mf61":
        if not t.file:
            raise VehicleError("tire.model = 'mf61' needs tire.file (a .tir property file)")
        for key, path in (("file", t.file), ("file_rear", t.file_rear)):
            if not path:
                continue
            try:
                check_magic_formula(read_tir_cached(path))
            except TirError as exc:
                raise VehicleError(f"tire.{key}: {exc}") from exc
    elif t.file or t.file_rear:
        raise VehicleError("tire.file is given but tire.model is not 'mf61'")
    if not isinstance(v.sources, tuple) or not all(
        isinstance(pair, tuple) and len(pair) == 2 and all(isinstance(x, str) for x in pair)
        for pair in v.sources
    ):
        raise VehicleError("sources must map field names to strings")
    # The tire must grip: peak forces at the static loads positive and plausible in size.
    for load in sorted(set(v.static_loads)):
        for name in ("lateral", "tracking", "braking"):
            d = poly(getattr(t, f"{name}_d"), load)
            if not 0.0 < d < 5.0 * load:
                raise VehicleError(
                    f"tire.{name}_d gives a peak force of {d:.0f} N at the static load "
                    f"{load:.0f} N; expected between 0 and 5 x the load"
                )
    for h, axle in zip(v.static_compressions[1:3], ("front", "rear"), strict=True):
        if not (0.0 < h < 1.0) or not math.isfinite(h):
            raise VehicleError(f"suspension.spring_{axle} cannot carry the static load (compression {h:g} m)")


def poly(c: Poly, fz: float) -> float:
    """Evaluate a load polynomial c0 + c1 Fz + c2 Fz^2.

    Parameters
    ----------
    c : tuple of float
        Coefficients (c0, c1, c2).
    fz : float
        Normal load [N].

    Returns
    -------
    float
        The coefficient at that load.
    """
    return c[0] + c[1] * fz + c[2] * fz * fz


# -- files --------------------------------------------------------------------------------


def vehicle_from_dict(data: dict[str, Any], base_dir: str | Path | None = None) -> Vehicle:
    """Build and validate a vehicle from nested plain data (the TOML layout).

    Parameters
    ----------
    data : dict
        ``name``, optional ``description``, and the tables ``body``, ``suspension``,
        ``tire``, optional ``steering`` and ``drivetrain``, optional ``sources``.
    base_dir : str or Path, optional
        Folder that relative ``tire.file`` / ``tire.file_rear`` paths resolve against
        (the TOML file's folder); the working directory when omitted.

    Returns
    -------
    Vehicle

    Raises
    ------
    VehicleError
        On a missing or unknown key, a wrong type or an implausible value.
    """
    if not isinstance(data, dict):
        raise VehicleError("a vehicle must be a table")
    data = dict(data)
    tire = data.get("tire")
    if isinstance(tire, dict) and base_dir is not None:
        tire = data["tire"] = dict(tire)
        for key in ("file", "file_rear"):
            if isinstance(tire.get(key), str) and tire[key] and not Path(tire[key]).is_absolute():
                tire[key] = str((Path(base_dir) / tire[key]).resolve())
    spec = validate_table(_VehicleFile, data, "", VehicleError)
    kwargs: dict[str, Any] = {
        "name": spec.name,
        "description": spec.description,
        "sources": tuple(spec.sources.items()),
    }
    for sec, cls in _SECTIONS.items():
        table = getattr(spec, sec)
        if table is not None:  # an absent [steering] or [drivetrain] keeps the record's default
            kwargs[sec] = _record(cls, table)
    return Vehicle(**kwargs)


def load_vehicle(source: str | Path) -> Vehicle:
    """Load a vehicle: a preset name (see :func:`preset_names`) or a TOML file path.

    Parameters
    ----------
    source : str or Path
        Preset name such as ``"thesis"``, or the path of a ``.toml`` file.

    Returns
    -------
    Vehicle

    Raises
    ------
    VehicleError
        If the name is unknown, the file is missing or malformed, or a value is invalid.
    """
    text_source = str(source)
    base_dir = None
    if text_source in preset_names():
        text = resources.files("rollover.data.vehicles").joinpath(f"{text_source}.toml").read_text("utf-8")
        origin = f"preset {text_source}"
    else:
        path = Path(text_source)
        if not path.exists():
            raise VehicleError(
                f"no preset or file named {text_source!r}; presets: {', '.join(preset_names())}"
            )
        text = path.read_text(encoding="utf-8")
        origin = str(path)
        base_dir = path.resolve().parent
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleError(f"{origin}: not valid TOML: {exc}") from exc
    try:
        return vehicle_from_dict(data, base_dir=base_dir)
    except VehicleError as exc:
        raise VehicleError(f"{origin}: {exc}") from exc


def preset_names() -> list[str]:
    """Names of the bundled vehicle presets.

    Returns
    -------
    list of str
        Sorted preset names.
    """
    folder = resources.files("rollover.data.vehicles")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))
