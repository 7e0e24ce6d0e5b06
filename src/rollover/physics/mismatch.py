"""Model mismatch: a truth vehicle, road and sensor mounting that differ from the monitor's.

A monitor is told one vehicle (the nominal); the real car carries a payload, has worn dampers,
other tires, a wet road and an IMU bolted on a degree off. :class:`MismatchSpec` says how far
each factor may stray; :func:`draw` picks one reproducible set of values from a seed;
:class:`MismatchDraw` applies it to the truth vehicle, the road friction and the sensor
mounting. The monitor keeps the nominal vehicle.

Factors (defaults are the half-ranges of issue 11; uniform draws):

- ``mass``: relative payload, +-10 % of the mass, placed ``payload_height`` above the CG
  (a roof load), so the CG height and the roll inertia move with it;
- ``cg_height``: a further CG-height shift, +-8 cm;
- ``roll_inertia``: +-20 % of the roll inertia (after the payload);
- ``roll_stiffness``: +-20 % of the total roll stiffness (springs and bars), realised on the
  anti-roll bars so that the static ride height stays;
- ``roll_damping``: +-20 % of the dampers;
- ``cornering_stiffness``: +-15 %, on the magic formula's stiffness factor B (peak unchanged);
- ``friction``: the road's friction factor, drawn in [0.8, 1.1];
- ``accel_scale``: +-2 % accelerometer scale error;
- ``mount_roll``, ``mount_pitch``: IMU misalignment, +-1 deg each.

A factor set to 0 (or a friction range of (1, 1)) is off.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, field_validator

from ..config import ConfigModel, validate, validate_record
from ..errors import RolloverError
from ..units import DEG
from ..vehicle.record import Vehicle, VehicleError
from .sensors import ImuMounting


class MismatchError(RolloverError, ValueError):
    """An invalid mismatch description."""


@dataclass(frozen=True)
class MismatchSpec:
    """How far each factor of the truth may differ from the nominal vehicle.

    Parameters
    ----------
    mass : float
        Half-range of the payload as a share of the mass [-].
    payload_height : float
        Height of the payload above the nominal CG [m] (a roof load is about 0.6 m above an
        SUV's CG).
    cg_height : float
        Half-range of a further CG-height shift [m].
    roll_inertia : float
        Half-range of the relative roll-inertia change [-].
    roll_stiffness : float
        Half-range of the relative roll-stiffness change [-].
    roll_damping : float
        Half-range of the relative damper change [-].
    cornering_stiffness : float
        Half-range of the relative cornering-stiffness change [-].
    friction : tuple of float
        Range of the road friction factor [-] (1 is the tire's own friction).
    accel_scale : float
        Half-range of the accelerometer scale error [-].
    mount_roll, mount_pitch : float
        Half-ranges of the IMU misalignment [rad].
    """

    mass: float = 0.10
    payload_height: float = 0.6
    cg_height: float = 0.08
    roll_inertia: float = 0.20
    roll_stiffness: float = 0.20
    roll_damping: float = 0.20
    cornering_stiffness: float = 0.15
    friction: tuple[float, float] = (0.8, 1.1)
    accel_scale: float = 0.02
    mount_roll: float = 1.0 * DEG
    mount_pitch: float = 1.0 * DEG

    def __post_init__(self) -> None:
        validate_record(_MismatchRanges, self, "mismatch", MismatchError)

    @classmethod
    def off(cls) -> MismatchSpec:
        """No mismatch: the truth is the nominal vehicle.

        Returns
        -------
        MismatchSpec
        """
        zero = {f.name: 0.0 for f in fields(cls) if f.name not in ("friction", "payload_height")}
        return cls(**zero, friction=(1.0, 1.0))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> MismatchSpec:
        """A spec from a battery's ``[mismatch]`` table.

        Keys are the fields; angles (``mount_roll_deg``, ``mount_pitch_deg``) in degrees;
        ``false`` for a factor switches it off; absent keys keep their defaults.

        Parameters
        ----------
        data : dict
            The table.

        Returns
        -------
        MismatchSpec
        """
        table = validate(_MismatchTable, data, "mismatch", MismatchError)
        kwargs: dict[str, Any] = {}
        for key in table.model_fields_set:
            value = getattr(table, key)
            name = key.removesuffix("_deg")
            if value is False:
                kwargs[name] = (1.0, 1.0) if name == "friction" else 0.0
            elif name == "friction":
                kwargs[name] = (float(value[0]), float(value[1]))
            else:
                kwargs[name] = float(value) * (DEG if key.endswith("_deg") else 1.0)
        return cls(**kwargs)


def _range(hi: float) -> Any:
    """A half-range in [0, hi]."""
    return Field(0.0, ge=0.0, le=hi)


class _MismatchRanges(ConfigModel):
    """The schema of :class:`MismatchSpec`'s values (SI units, angles in radians)."""

    mass: float = _range(0.5)
    payload_height: float = _range(2.0)
    cg_height: float = _range(0.3)
    roll_inertia: float = _range(0.8)
    roll_stiffness: float = _range(0.8)
    roll_damping: float = _range(0.8)
    cornering_stiffness: float = _range(0.8)
    friction: list[float] = Field(
        [1.0, 1.0], min_length=2, max_length=2, json_schema_extra={"allowed": "[low, high]"}
    )
    accel_scale: float = _range(0.2)
    mount_roll: float = _range(10 * DEG)
    mount_pitch: float = _range(10 * DEG)

    @field_validator("friction")
    @classmethod
    def _friction_within(cls, value: list[float]) -> list[float]:
        lo, hi = value
        if not 0.2 <= lo <= hi <= 1.5:
            raise ValueError(f"must be a range within [0.2, 1.5], got ({lo:g}, {hi:g})")
        return value


# a factor in a battery's [mismatch] table: a number, or false for off
_Factor = Annotated[float | Literal[False], Field(json_schema_extra={"allowed": "a number or false"})]


class _MismatchTable(ConfigModel):
    """The schema of a battery's ``[mismatch]`` table (angles in degrees; ranges: the record's)."""

    mass: _Factor = 0.0
    payload_height: _Factor = 0.0
    cg_height: _Factor = 0.0
    roll_inertia: _Factor = 0.0
    roll_stiffness: _Factor = 0.0
    roll_damping: _Factor = 0.0
    cornering_stiffness: _Factor = 0.0
    friction: Annotated[
        Annotated[list[float], Field(min_length=2, max_length=2)] | Literal[False],
        Field(json_schema_extra={"allowed": "[low, high] or false"}),
    ] = False
    accel_scale: _Factor = 0.0
    mount_roll_deg: _Factor = 0.0
    mount_pitch_deg: _Factor = 0.0


@dataclass(frozen=True)
class MismatchDraw:
    """One set of drawn differences between the truth and the nominal vehicle.

    Parameters
    ----------
    payload : float
        Mass added at ``payload_height`` above the CG [kg] (negative: removed).
    payload_height : float
        Its height above the nominal CG [m].
    cg_shift : float
        Further CG-height change [m].
    roll_inertia_factor, roll_stiffness_factor, roll_damping_factor, cornering_factor : float
        Multipliers [-].
    friction : float
        Road friction factor [-].
    accel_scale : float
        Accelerometer scale factor [-].
    mount_roll, mount_pitch : float
        IMU misalignment [rad].
    """

    payload: float = 0.0
    payload_height: float = 0.0
    cg_shift: float = 0.0
    roll_inertia_factor: float = 1.0
    roll_stiffness_factor: float = 1.0
    roll_damping_factor: float = 1.0
    cornering_factor: float = 1.0
    friction: float = 1.0
    accel_scale: float = 1.0
    mount_roll: float = 0.0
    mount_pitch: float = 0.0

    @property
    def is_nominal(self) -> bool:
        """True when nothing differs from the nominal vehicle."""
        return self == MismatchDraw()

    def as_dict(self) -> dict[str, float]:
        """The drawn values, for a run table (angles in degrees, suffixed).

        Returns
        -------
        dict
        """
        d = asdict(self)
        d["mount_roll_deg"] = math.degrees(d.pop("mount_roll"))
        d["mount_pitch_deg"] = math.degrees(d.pop("mount_pitch"))
        d["payload_kg"] = d.pop("payload")
        d["payload_height_m"] = d.pop("payload_height")
        d["cg_shift_m"] = d.pop("cg_shift")
        return {f"mismatch_{k}": float(v) for k, v in d.items()}

    def mounting(self) -> ImuMounting:
        """The IMU mounting the truth's sensors read through.

        Returns
        -------
        ImuMounting
        """
        return ImuMounting(roll=self.mount_roll, pitch=self.mount_pitch, accel_scale=self.accel_scale)

    def vehicle(self, nominal: Vehicle) -> Vehicle:
        """The truth vehicle: the nominal one with the drawn differences.

        Parameters
        ----------
        nominal : Vehicle
            What the monitor is told.

        Returns
        -------
        Vehicle
        """
        if self.is_nominal:
            return nominal
        b, s, t = nominal.body, nominal.suspension, nominal.tire
        # payload as a point mass on the body, payload_height above the nominal CG
        mass = b.mass + self.payload
        if mass <= 0.5 * b.mass:
            raise MismatchError(f"a payload of {self.payload:g} kg leaves {mass:g} kg of a {b.mass:g} kg car")
        dz = self.payload * self.payload_height / mass  # CG rise
        roll_inertia = (
            b.roll_inertia
            + b.mass * dz**2  # the old body about the new CG (parallel axes)
            + self.payload * (self.payload_height - dz) ** 2
        )
        body = {
            "mass": mass,
            "sprung_mass": b.sprung_mass + self.payload,
            "cg_height": b.cg_height + dz + self.cg_shift,
            "roll_inertia": self.roll_inertia_factor * max(roll_inertia, 0.2 * b.roll_inertia),
        }
        suspension = {
            "damping_front": self.roll_damping_factor * s.damping_front,
            "damping_rear": self.roll_damping_factor * s.damping_rear,
            **_anti_roll_for(nominal, self.roll_stiffness_factor),
        }
        tire = {"lateral_b": tuple(self.cornering_factor * c for c in t.lateral_b)}
        try:
            return nominal.with_changes(
                name=f"{nominal.name} (mismatched)", body=body, suspension=suspension, tire=tire
            )
        except VehicleError as exc:
            raise MismatchError(f"the drawn truth vehicle is invalid: {exc}") from exc


def axle_roll_stiffness(vehicle: Vehicle) -> tuple[float, float, float, float]:
    """Roll stiffness of each axle's springs and bars about the static position [N m/rad].

    Each corner spring's local rate at its static load acts over half the track (the tire's
    compliance in series is left out: it is the same for the nominal car and the truth).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    (float, float, float, float)
        Springs front, bars front, springs rear, bars rear.
    """
    b, s = vehicle.body, vehicle.suspension
    comp = vehicle.static_compressions
    k_front = _spring_rate(s.spring_front, comp[0])
    k_rear = _spring_rate(s.spring_rear, comp[2])
    # a roll phi compresses one side by T phi / 2 and extends the other: 2 k (T/2)^2 = k T^2 / 2
    springs_front = 0.5 * k_front * b.track_front**2
    springs_rear = 0.5 * k_rear * b.track_rear**2
    # a bar force ARB * (left - right difference T phi) at each wheel, arm T
    bars_front = s.anti_roll_front * b.track_front**2
    bars_rear = s.anti_roll_rear * b.track_rear**2
    return springs_front, bars_front, springs_rear, bars_rear


def _spring_rate(spring: tuple[float, float, float], compression: float) -> float:
    """d/dH of the thesis spring force C1 exp(C2 (H - C3)) H (2.29): the local wheel rate."""
    c1, c2, c3 = spring
    return c1 * math.exp(c2 * (compression - c3)) * (1.0 + c2 * compression)


def _anti_roll_for(vehicle: Vehicle, factor: float) -> dict[str, float]:
    """Anti-roll bar rates that scale the total roll stiffness by ``factor``, front/rear split kept."""
    if factor == 1.0:
        return {}
    sf, bf, sr, br = axle_roll_stiffness(vehicle)
    total = sf + bf + sr + br
    needed = (factor - 1.0) * total  # change, carried by the bars
    bars = bf + br
    if bars + needed < 0.0:
        raise MismatchError(
            f"roll stiffness x{factor:g} needs more than the anti-roll bars carry "
            f"({bars:.0f} of {total:.0f} N m/rad); narrow the roll_stiffness range"
        )
    # keep each axle's share of the total
    share_front = (sf + bf) / total
    new_bf = bf + needed * share_front
    new_br = br + needed * (1.0 - share_front)
    if new_bf < 0.0 or new_br < 0.0:  # one axle has too thin a bar: put the change on the other
        new_bf, new_br = (0.0, bars + needed) if new_bf < 0.0 else (bars + needed, 0.0)
    b = vehicle.body
    return {"anti_roll_front": new_bf / b.track_front**2, "anti_roll_rear": new_br / b.track_rear**2}


def draw(vehicle: Vehicle, spec: MismatchSpec, seed: int) -> MismatchDraw:
    """Draw one mismatch for a vehicle from ``spec``: the same for the same seed.

    Parameters
    ----------
    vehicle : Vehicle
        The nominal vehicle (the payload is a share of its mass).
    spec : MismatchSpec
        The ranges.
    seed : int
        Seed (the battery's run seed).

    Returns
    -------
    MismatchDraw
    """
    # a stream of its own (key 7 beside the seed), so the sensors' use of the same seed does
    # not correlate with these draws; every factor takes its draw even when off, so switching
    # one factor off leaves the others' values unchanged
    rng = np.random.default_rng([int(seed), 7])
    u = rng.uniform(-1.0, 1.0, size=9)
    lo, hi = spec.friction
    friction = lo + (hi - lo) * rng.uniform()
    return MismatchDraw(
        payload=spec.mass * u[0] * vehicle.body.mass,
        payload_height=spec.payload_height if spec.mass > 0 else 0.0,
        cg_shift=spec.cg_height * u[1],
        roll_inertia_factor=1.0 + spec.roll_inertia * u[2],
        roll_stiffness_factor=1.0 + spec.roll_stiffness * u[3],
        roll_damping_factor=1.0 + spec.roll_damping * u[4],
        cornering_factor=1.0 + spec.cornering_stiffness * u[5],
        friction=float(friction),
        accel_scale=1.0 + spec.accel_scale * u[6],
        mount_roll=spec.mount_roll * u[7],
        mount_pitch=spec.mount_pitch * u[8],
    )
