"""The roll-plane model of Rajamani et al. (2011), eq. (15), and its steady state (18).

(I_xx + m h_R^2) phi'' = m a_y h_R cos(phi) + m g h_R sin(phi)
                         - (k l_s^2 / 2) sin(phi) - (c l_s^2 / 2) cos(phi) phi'

One degree of freedom: roll about a roll centre, driven by the lateral acceleration. Its
parameters are either Rajamani's Table I as printed (:meth:`RollPlaneParams.table_i`, the
soft spring of errata R1) or the equivalent of a full vehicle (:meth:`RollPlaneParams.from_vehicle`:
linearised roll stiffness and damping of springs, anti-roll bars and tires).

In a simulation (``--model roll-plane``) the lateral acceleration comes from the separated
model's yaw model (the bicycle), whose roll inputs come back from this model; on a banked
road the roll-plane sees the lateral specific force a_y - g_y and the normal gravity g_n. The
road's friction factor acts on the yaw model's tires (it bounds a_y), not on the roll plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..physics import params as P
from ..physics.road import gravity_in_road_frame, road_at
from ..runtime.jit import jit
from ..vehicle.record import GRAVITY, Vehicle
from . import separated as S

RP_MASS, RP_INERTIA, RP_HEIGHT, RP_STIFFNESS, RP_DAMPING, RP_SPACING, RP_TRACK, RP_GRAVITY_ARM = range(8)


@dataclass(frozen=True)
class RollPlaneParams:
    """Parameters of Rajamani's roll-plane model (Table I symbols in comments).

    Parameters
    ----------
    mass : float
        m [kg].
    roll_inertia : float
        I_xx about the CG [kg m^2].
    cg_height : float
        h_R, CG height above the roll centre [m].
    stiffness : float
        k, suspension stiffness of one side [N/m].
    damping : float
        c, suspension damping of one side [N s/m].
    spring_spacing : float
        l_s, distance between the left and right suspensions [m].
    track : float
        l_w, track width [m].
    gravity_arm : float, optional
        Height above the roll axis of the point whose sideways shift as the body rolls moves
        the weight, the arm of the destabilising m g (.) sin(phi) term [m]. Rajamani's model
        rolls the whole mass about the roll centre, so it is h_R (the default, None). In the
        full-car model of the thesis the tire patches follow the suspension mounts, so the
        weight shifts by the mounts' height below the CG: the vehicle equivalent sets it.
    """

    mass: float
    roll_inertia: float
    cg_height: float
    stiffness: float
    damping: float
    spring_spacing: float
    track: float
    gravity_arm: float | None = None

    @property
    def weight_arm(self) -> float:
        """The arm of the gravity term: ``gravity_arm``, or h_R when it is None."""
        return self.cg_height if self.gravity_arm is None else self.gravity_arm

    def __post_init__(self) -> None:
        for name in ("mass", "roll_inertia", "cg_height", "stiffness", "damping", "spring_spacing", "track"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"roll-plane {name} must be positive and finite, got {value!r}")
        if self.gravity_arm is not None and not (math.isfinite(self.gravity_arm) and self.gravity_arm >= 0):
            raise InputError(f"roll-plane gravity_arm must be >= 0 and finite, got {self.gravity_arm!r}")

    @classmethod
    def table_i(cls) -> RollPlaneParams:
        """Rajamani et al. (2011) Table I, as printed.

        Returns
        -------
        RollPlaneParams
        """
        return cls(2205.0, 5512.5, 0.7, 20000.0, 3900.0, 1.5, 1.75)

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> RollPlaneParams:
        """The roll-plane equivalent of a full vehicle.

        Roll stiffness per axle: the springs' local rate at static load and the anti-roll bar,
        in series with the tires; damping from the dampers; l_s = l_w = mean track; h_R =
        CG height (the full-car model's roll axis lies on the ground); the gravity arm is the
        mounts' depth below the CG (see ``gravity_arm``).

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle.

        Returns
        -------
        RollPlaneParams
        """
        from ..vehicle.record import spring_force

        b, s = vehicle.body, vehicle.suspension
        kt = vehicle.tire.vertical_stiffness
        k_roll = 0.0
        c_roll = 0.0
        for axle, track in (("front", b.track_front), ("rear", b.track_rear)):
            h0 = vehicle.static_compressions[0 if axle == "front" else 2]
            spring = getattr(s, f"spring_{axle}")
            rate = (spring_force(spring, h0 + 1e-7) - spring_force(spring, h0 - 1e-7)) / 2e-7
            suspension = rate * track**2 / 2 + getattr(s, f"anti_roll_{axle}") * track**2
            tire = kt * track**2 / 2
            k_roll += suspension * tire / (suspension + tire)
            c_roll += getattr(s, f"damping_{axle}") * track**2 / 2
        t = vehicle.track
        return cls(
            b.mass, b.roll_inertia, b.cg_height, 2 * k_roll / t**2, 2 * c_roll / t**2, t, t, b.mount_below_cg
        )

    def pack(self) -> np.ndarray:
        """The parameters as the compiled model reads them (``RP_*`` slots).

        Returns
        -------
        numpy.ndarray
            Eight float64 values, read-only; the ``roll_plane`` field of
            :class:`rollover.integration.records.ModelOptions`.
        """
        q = np.array(
            [
                self.mass,
                self.roll_inertia,
                self.cg_height,
                self.stiffness,
                self.damping,
                self.spring_spacing,
                self.track,
                self.weight_arm,
            ],
            dtype=np.float64,
        )
        q.setflags(write=False)
        return q

    @property
    def roll_stiffness(self) -> float:
        """k l_s^2 / 2 [N m/rad]."""
        return 0.5 * self.stiffness * self.spring_spacing**2

    def steady_state_roll(self, lateral_acceleration: float, exact: bool = False) -> float:
        """Steady roll angle under constant lateral acceleration.

        Parameters
        ----------
        lateral_acceleration : float
            a_y [m/s^2].
        exact : bool
            Solve the nonlinear balance (26) instead of the small-angle eq. (18).

        Returns
        -------
        float
            Roll angle [rad].
        """
        m, h, k, hg = self.mass, self.cg_height, self.roll_stiffness, self.weight_arm
        if not exact:
            # (18): a_y / (k l_s^2 / (2 m h_R) - g) when the gravity arm is h_R
            return lateral_acceleration * m * h / (k - m * GRAVITY * hg)
        from scipy.optimize import brentq

        def f(phi):  # (26)
            return (
                m * lateral_acceleration * h * math.cos(phi)
                + m * GRAVITY * hg * math.sin(phi)
                - k * math.sin(phi)
            )

        guess = self.steady_state_roll(lateral_acceleration)
        lo, hi = sorted((0.0, 2.0 * guess if guess != 0 else 1e-9))
        return float(brentq(f, lo - 1e-12, hi + 1e-12)) if lateral_acceleration != 0 else 0.0


@jit(inline="always")
def roll_plane_accel(rp, a_y, g_n, phi, dphi):
    """phi'' of Rajamani (15) from the packed roll-plane parameters ``rp`` (RP_* slots)."""
    m = rp[RP_MASS]
    h = rp[RP_HEIGHT]
    ls2 = rp[RP_SPACING] ** 2
    moment = (
        m * a_y * h * math.cos(phi)
        + m * g_n * rp[RP_GRAVITY_ARM] * math.sin(phi)
        - 0.5 * rp[RP_STIFFNESS] * ls2 * math.sin(phi)
        - 0.5 * rp[RP_DAMPING] * ls2 * math.cos(phi) * dphi
    )
    return moment / (rp[RP_INERTIA] + m * h * h)


@jit(model=True)
def roll_plane_rhs(t, x, args, aux, dx):
    """Separated yaw model (bicycle) with Rajamani's roll-plane model for roll (15 states;
    heave and the side suspensions stay at zero). The roll-plane parameters are
    ``args.options.roll_plane``."""
    p = args.p
    rp = args.options.roll_plane
    g = p[P.GRAVITY_SLOT]
    phi, dphi = x[S.ROLL], x[S.ROLL_RATE]
    m = p[P.MASS]
    bank, grade, _ = road_at(args.road, t if args.road_by_time else x[S.X])
    g_n = -gravity_in_road_frame(bank, grade, g)[2]
    # side loads from the roll-plane's load transfer, Rajamani (2) with the model's a_y
    fz_total = m * g_n
    fy_sum, gy, gz, ghy = S.yaw_model_rows(t, x, args, fz_total, aux, dx)
    f_lat = aux[S.AUX_AY] - ghy  # lateral specific force in the road plane
    dx[S.Z] = 0.0
    dx[S.VZ] = 0.0
    dx[S.ROLL] = dphi
    dx[S.ROLL_RATE] = roll_plane_accel(rp, f_lat, g_n, phi, dphi)
    dx[S.SUSP_LEFT] = 0.0
    dx[S.SUSP_RIGHT] = 0.0
    h = rp[RP_HEIGHT]
    ltr = 2.0 * h * (f_lat * math.cos(phi) + g_n * math.sin(phi)) / (rp[RP_TRACK] * g_n)
    ltr = min(max(ltr, -1.0), 1.0)
    aux[S.AUX_LTR] = ltr
    aux[S.AUX_FZ_LEFT] = 0.5 * fz_total * (1.0 - ltr)
    aux[S.AUX_FZ_RIGHT] = 0.5 * fz_total * (1.0 + ltr)
    aux[S.AUX_TIRE_DEFL_LEFT] = 1.0 - ltr  # positive while the side carries load
    aux[S.AUX_TIRE_DEFL_RIGHT] = 1.0 + ltr
    aux[S.AUX_AY_BODY] = math.cos(phi) * f_lat + math.sin(phi) * g_n


@jit(model=True)
def _constant_ay_rhs(t, x, args, aux, dx):
    rp, a_y, g = args
    dx[0] = x[1]
    dx[1] = roll_plane_accel(rp, a_y, g, x[0], x[1])
    aux[0] = x[0]


def constant_lateral_acceleration_response(
    params: RollPlaneParams, lateral_acceleration: float, duration: float = 20.0, dt: float = 1e-3
) -> tuple[np.ndarray, np.ndarray]:
    """Roll of the bare roll-plane model (15) under a constant lateral acceleration.

    Parameters
    ----------
    params : RollPlaneParams
        Model parameters.
    lateral_acceleration : float
        a_y [m/s^2], applied from t = 0 with the vehicle upright and at rest in roll.
    duration : float
        Simulated time [s].
    dt : float
        RK4 step [s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Times [s] and roll angles [rad].
    """
    from ..integration.loop import events, run_config, run_fixed_step, slot_events
    from ..integration.solvers import RK4
    from ..maneuvers.record import N_SETTINGS, NEVER

    rp = params.pack()
    n = int(round(duration / dt))
    config = run_config(dt, n, n_aux=1)
    args = (rp, float(lateral_acceleration), GRAVITY)
    stop, signal = slot_events(0, 1)  # roll, roll rate
    ev = events(np.array([NEVER]), np.zeros(N_SETTINGS), 10.0)
    t, x, _, rows, _ = run_fixed_step(
        _constant_ay_rhs, stop, signal, np.zeros(2), 0.0, config, RK4.arrays, args, ev
    )
    return t[:rows], x[:rows, 0]
