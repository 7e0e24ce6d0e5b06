"""The separated yaw-roll model of thesis 4.1: a yaw model and a roll model.

**Yaw model** (eq. 4.1): longitudinal, lateral and yaw motion and wheel spin of a bicycle
with two imaginary tires at the axle centres (track widths zero); each imaginary tire is the
axle's two tires with their mean slips, carrying the axle's load. Roll angle, roll rate and
heave are its inputs.

**Roll model** (eq. 4.2): heave, roll and the suspensions of two imaginary sides (wheelbase
zero); each side's spring, damper, anti-roll bar and tire are its front and rear corners' in
parallel (the thesis's "two times stiffer"). The total lateral tire force and the yaw rate
are its inputs.

Both sub-models are written as the rows of one 15-state right-hand side with the full-car
model's signature, so that the same runners integrate it monolithically or by the switching
(ADI-like) scheme of thesis 4.2, which advances the yaw rows with the roll states frozen and
then the roll rows with the fresh yaw states (``YAW_GROUP`` marks the split).

Each sub-model has its measurement function: :func:`yaw_measurements` (longitudinal speed,
lateral acceleration, yaw rate) and :func:`roll_measurements` (suspension deflections of the
two sides), the sensor sets of thesis 4.3.
"""

from __future__ import annotations

import math

import numpy as np

from ..maneuvers.record import SPEED_HOLD, SPEED_TARGET, handwheel_at
from ..physics import params as P
from ..physics.road import gravity_in_road_frame, road_at, road_profile_at
from ..physics.tire import corner_tire_forces, effective_radius, slip_angle, slip_ratio
from ..runtime.interp import table_at
from ..runtime.jit import jit
from ..runtime.slots import SlotLayout
from .full_car import BRAKE_SPEED_SCALE, planar_translation

# -- yaw model states ------------------------------------------------------------------------
X, VX_ROAD, Y, VY_ROAD, YAW, YAW_RATE, ROAD_YAW = 0, 1, 2, 3, 4, 5, 6
WHEEL_SPEED_FRONT, WHEEL_SPEED_REAR = 7, 8
N_YAW = 9
# -- roll model states (offset N_YAW in the combined vector) ---------------------------------
Z, VZ, ROLL, ROLL_RATE = 9, 10, 11, 12
SUSP_LEFT, SUSP_RIGHT = 13, 14  # spring deflection of a side beyond static [m]
N_STATES = 15

STATE_NAMES = (
    "x",
    "vx_road",
    "y",
    "vy_road",
    "yaw",
    "yaw_rate",
    "road_yaw",
    "wheel_speed_front",
    "wheel_speed_rear",
    "z",
    "vz",
    "roll",
    "roll_rate",
    "spring_compression_left",
    "spring_compression_right",
)

YAW_GROUP = np.array([1.0] * N_YAW + [0.0] * (N_STATES - N_YAW))
YAW_GROUP.setflags(write=False)

# -- outputs -----------------------------------------------------------------------------------
# declared once, in slot order; the AUX_* constants are bound to it (plain ints, which numba
# folds), AUX_NAMES is one name a slot
AUX_LAYOUT = SlotLayout(
    "fz_left",  # side normal loads [N]
    "fz_right",
    "fz_front",  # axle loads seen by the yaw model [N]
    "fz_rear",
    "fy_front",  # imaginary-tire forces across the heading [N]
    "fy_rear",
    "fx_front",
    "fx_rear",
    "ax",  # road-plane CG acceleration in the heading frame [m/s^2]
    "ay",
    "ay_body",
    "ltr",
    "vx",
    "vy",
    "steer",
    "handwheel",
    "bank",
    "grade",
    "curvature",
    "tire_defl_left",  # the more deflected of the side's two tires: <= 0 only when both have lifted
    "tire_defl_right",
    "slip_angle_front",
    "slip_angle_rear",
)
AUX_FZ_LEFT = AUX_LAYOUT.offset("fz_left")
AUX_FZ_RIGHT = AUX_LAYOUT.offset("fz_right")
AUX_FZ_FRONT = AUX_LAYOUT.offset("fz_front")
AUX_FZ_REAR = AUX_LAYOUT.offset("fz_rear")
AUX_FY_FRONT = AUX_LAYOUT.offset("fy_front")
AUX_FY_REAR = AUX_LAYOUT.offset("fy_rear")
AUX_FX_FRONT = AUX_LAYOUT.offset("fx_front")
AUX_FX_REAR = AUX_LAYOUT.offset("fx_rear")
AUX_AX = AUX_LAYOUT.offset("ax")
AUX_AY = AUX_LAYOUT.offset("ay")
AUX_AY_BODY = AUX_LAYOUT.offset("ay_body")
AUX_LTR = AUX_LAYOUT.offset("ltr")
AUX_VX = AUX_LAYOUT.offset("vx")
AUX_VY = AUX_LAYOUT.offset("vy")
AUX_STEER = AUX_LAYOUT.offset("steer")
AUX_HANDWHEEL = AUX_LAYOUT.offset("handwheel")
AUX_BANK = AUX_LAYOUT.offset("bank")
AUX_GRADE = AUX_LAYOUT.offset("grade")
AUX_CURVATURE = AUX_LAYOUT.offset("curvature")
AUX_TIRE_DEFL_LEFT = AUX_LAYOUT.offset("tire_defl_left")
AUX_TIRE_DEFL_RIGHT = AUX_LAYOUT.offset("tire_defl_right")
AUX_SLIP_ANGLE_FRONT = AUX_LAYOUT.offset("slip_angle_front")
AUX_SLIP_ANGLE_REAR = AUX_LAYOUT.offset("slip_angle_rear")
N_AUX = len(AUX_LAYOUT)
AUX_NAMES = AUX_LAYOUT.slots


@jit(inline="always")
def side_loads(p, z, roll, s_left, s_right, gz):
    """Normal loads, tire deflections and suspension rates of the two imaginary sides.

    Returns (fz_left, fz_right, ds_left, ds_right, defl_left, defl_right, y_left, y_right),
    where y_* are the heading-frame lateral positions of the sides' contact patches.
    """
    hm = p[P.MOUNT_BELOW_CG]
    kt = p[P.TIRE_VERTICAL_STIFFNESS]
    half = 0.25 * (p[P.TRACK_FRONT] + p[P.TRACK_REAR])
    sf, cf = math.sin(roll), math.cos(roll)
    h0f = p[P.STATIC_COMPRESSION + 0]
    h0r = p[P.STATIC_COMPRESSION + 3]
    t0f = p[P.STATIC_LOAD + 0] / kt
    t0r = p[P.STATIC_LOAD + 3] / kt
    unsprung = p[P.UNSPRUNG_FRONT] + p[P.UNSPRUNG_REAR]
    damping = p[P.DAMPING_FRONT] + p[P.DAMPING_REAR]
    arb = p[P.ANTI_ROLL_FRONT] + p[P.ANTI_ROLL_REAR]
    out = np.empty(8)
    for k in range(2):
        yi = half if k == 0 else -half
        s = s_left if k == 0 else s_right
        s_opp = s_right if k == 0 else s_left
        myh = cf * yi + sf * hm
        mzh = sf * yi - cf * hm
        drop = -(z + mzh + hm)
        tf = t0f + drop - s
        tr = t0r + drop - s
        fz = kt * (max(tf, 0.0) + max(tr, 0.0))
        c1, c2, c3 = p[P.SPRING_FRONT], p[P.SPRING_FRONT + 1], p[P.SPRING_FRONT + 2]
        f_spring = c1 * math.exp(c2 * (h0f + s - c3)) * (h0f + s)
        c1, c2, c3 = p[P.SPRING_REAR], p[P.SPRING_REAR + 1], p[P.SPRING_REAR + 2]
        f_spring += c1 * math.exp(c2 * (h0r + s - c3)) * (h0r + s)
        bump = s - p[P.BUMP_TRAVEL]
        if bump > 0.0:
            f_spring += 2.0 * p[P.BUMP_STIFFNESS] * bump
        rebound = -p[P.REBOUND_TRAVEL] - s
        if rebound > 0.0:
            f_spring -= 2.0 * p[P.REBOUND_STIFFNESS] * rebound
        f_spring += arb * (s - s_opp)
        out[k] = fz
        out[2 + k] = (fz + unsprung * gz - f_spring) / damping
        out[4 + k] = max(tf, tr)  # <= 0 only when both of the side's tires are off the ground
        out[6 + k] = myh
    return out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7]


@jit(inline="always")
def yaw_model_rows(t, x, args, fz_total, aux, dx):
    """The yaw model (4.1): writes rows 0-8 of dx; roll, roll rate, heave and the total
    normal load ``fz_total`` are its inputs. Returns (total lateral tire force across the
    heading, road-frame gravity gy, gz, the heading-frame gravity across the heading)."""
    p = args.p
    settings = args.settings
    g = p[P.GRAVITY_SLOT]
    m = p[P.MASS]
    ix, iy, iz = p[P.ROLL_INERTIA], p[P.PITCH_INERTIA], p[P.YAW_INERTIA]
    # the road's friction factor scales the imaginary tires' grip
    bank, grade, curvature, mu = road_profile_at(args.road, t if args.road_by_time else x[X])
    gx, gy, gz = gravity_in_road_frame(bank, grade, g)
    road_yaw_rate = x[VX_ROAD] * curvature  # (2.41)
    rel_yaw = x[YAW] - x[ROAD_YAW]
    cr, sr = math.cos(rel_yaw), math.sin(rel_yaw)
    u = x[VX_ROAD] * cr + x[VY_ROAD] * sr
    v = -x[VX_ROAD] * sr + x[VY_ROAD] * cr
    r = x[YAW_RATE]
    roll, droll = x[ROLL], x[ROLL_RATE]
    sf, cf = math.sin(roll), math.cos(roll)
    hm = p[P.MOUNT_BELOW_CG]
    cg_height = p[P.CG_HEIGHT] + x[Z]
    static_front = p[P.STATIC_LOAD + 0] + p[P.STATIC_LOAD + 1]
    static_rear = p[P.STATIC_LOAD + 2] + p[P.STATIC_LOAD + 3]
    share_front = static_front / (static_front + static_rear)

    handwheel = handwheel_at(t, args.switch[0], args.steer, args.steer_after)
    delta = handwheel / p[P.STEERING_RATIO]
    dmax = p[P.MAX_ROAD_WHEEL_ANGLE]
    delta = min(max(delta, -dmax), dmax)
    brake_total = max(table_at(args.brake, t), 0.0)
    drive_total = table_at(args.drive, t)
    if settings[SPEED_HOLD] > 0.5:
        drive_total += p[P.SPEED_HOLD_GAIN] * m * p[P.TIRE_RADIUS] * (settings[SPEED_TARGET] - u)
    drive_total = min(max(drive_total, 0.0), p[P.MAX_DRIVE_TORQUE])

    fx_sum = 0.0
    fy_sum = 0.0
    my_h = 0.0
    mz_h = 0.0
    for axle in range(2):
        if axle == 0:
            xi = p[P.CG_TO_FRONT]
            fz_axle = share_front * fz_total
            delta_i = delta - p[P.ROLL_STEER_FRONT] * roll
            omega = x[WHEEL_SPEED_FRONT]
            drive_share = p[P.DRIVE_FRONT_SHARE]
            brake_share = p[P.BRAKE_FRONT_SHARE]
            static_i = p[P.STATIC_LOAD + 0]
        else:
            xi = -p[P.CG_TO_REAR]
            fz_axle = (1.0 - share_front) * fz_total
            delta_i = -p[P.ROLL_STEER_REAR] * roll
            omega = x[WHEEL_SPEED_REAR]
            drive_share = 1.0 - p[P.DRIVE_FRONT_SHARE]
            brake_share = 1.0 - p[P.BRAKE_FRONT_SHARE]
            static_i = p[P.STATIC_LOAD + 2]
        cd, sd = math.cos(delta_i), math.sin(delta_i)
        cy = sf * hm  # contact patch below the axle centre's mount (xi, 0, -hm), rolled
        ui = u - r * cy
        vi = v + r * xi
        uw = ui * cd + vi * sd
        vw = -ui * sd + vi * cd
        re = effective_radius(p, static_i)
        lam = slip_ratio(omega, re, uw)
        alpha = slip_angle(uw, vw)
        # the imaginary tire: the axle's two tires with the mean slips, half the load each
        fa, fb = corner_tire_forces(p, axle == 0, 0.5 * fz_axle, lam, alpha, -roll, mu)
        fa *= 2.0
        fb *= 2.0
        fxi = fa * cd - fb * sd
        fyi = fa * sd + fb * cd
        my_h += -cg_height * fxi - xi * fz_axle
        mz_h += xi * fyi - cy * fxi
        fx_sum += fxi
        fy_sum += fyi
        t_brake = 0.0
        if brake_total > 0.0:
            t_brake = brake_share * brake_total * math.tanh(omega / BRAKE_SPEED_SCALE)
        dx[WHEEL_SPEED_FRONT + axle] = (drive_share * drive_total - t_brake - re * fa) / (
            2.0 * p[P.WHEEL_INERTIA]
        )
        aux[AUX_FZ_FRONT + axle] = fz_axle
        aux[AUX_FY_FRONT + axle] = fyi
        aux[AUX_FX_FRONT + axle] = fxi
        aux[AUX_SLIP_ANGLE_FRONT + axle] = alpha
    # body-frame moments with pitch neglected (R = Rx(roll)), then (3.1)
    myb = cf * my_h + sf * mz_h
    mzb = -sf * my_h + cf * mz_h
    ddyaw = (myb / iy - (ix - iz) / iy * droll * r * cf) * sf + (
        mzb / iz - (iy - ix) / iz * droll * r * sf
    ) * cf
    dvx_road, dvy_road, ahx, ahy = planar_translation(
        fx_sum, fy_sum, cr, sr, m, gx, gy, x[VX_ROAD], x[VY_ROAD], road_yaw_rate
    )
    dx[X] = x[VX_ROAD]
    dx[VX_ROAD] = dvx_road
    dx[Y] = x[VY_ROAD]
    dx[VY_ROAD] = dvy_road
    dx[YAW] = r
    dx[YAW_RATE] = ddyaw
    dx[ROAD_YAW] = road_yaw_rate

    ghy = -gx * sr + gy * cr
    aux[AUX_AX] = ahx
    aux[AUX_AY] = ahy
    aux[AUX_VX] = u
    aux[AUX_VY] = v
    aux[AUX_STEER] = delta
    aux[AUX_HANDWHEEL] = handwheel
    aux[AUX_BANK] = bank
    aux[AUX_GRADE] = grade
    aux[AUX_CURVATURE] = curvature
    return fy_sum, gy, gz, ghy


@jit(inline="always")
def roll_model_rows(t, x, args, fy_sum, yaw_rate, aux, dx):
    """The roll model (4.2): writes rows 9-14 of dx; the total lateral tire force ``fy_sum``
    (across the heading) and the yaw rate are its inputs. Returns the total normal load."""
    p = args.p
    ix, iy, iz = p[P.ROLL_INERTIA], p[P.PITCH_INERTIA], p[P.YAW_INERTIA]
    roll = x[ROLL]
    sf, cf = math.sin(roll), math.cos(roll)
    bank, grade, _ = road_at(args.road, t if args.road_by_time else x[X])
    gz = gravity_in_road_frame(bank, grade, p[P.GRAVITY_SLOT])[2]
    fz_l, fz_r, ds_l, ds_r, defl_l, defl_r, y_l, y_r = side_loads(
        p, x[Z], roll, x[SUSP_LEFT], x[SUSP_RIGHT], gz
    )
    fz_total = fz_l + fz_r
    # moment about the CG of the sides' loads and of the lateral force, which acts at the
    # ground, cg_height below the CG (pitch neglected: heading x = body x)
    cg_height = p[P.CG_HEIGHT] + x[Z]
    mx_roll = y_l * fz_l + y_r * fz_r + cg_height * fy_sum
    lateral_compliance = p[P.LATERAL_COMPLIANCE]
    if lateral_compliance > 0.0 and fz_total > 0.0:
        # the tires' load points move lateral_compliance * F_y,i toward the force (the full
        # car's docs/model.md eq. LC1). The roll model knows only the total force: each tire's
        # share is taken as its share of the load (one friction use for all), a side's load
        # split front/rear as at rest, so sum_i F_y,i F_z,i = F_y q (F_l^2 + F_r^2) / F_z with
        # q = s^2 + (1 - s)^2, s the static front share. Zero compliance: the rigid patches.
        front = p[P.STATIC_LOAD + 0]
        share = front / (front + p[P.STATIC_LOAD + 3])
        q = share * share + (1.0 - share) * (1.0 - share)
        mx_roll += lateral_compliance * fy_sum * q * (fz_l * fz_l + fz_r * fz_r) / fz_total
    dx[Z] = x[VZ]
    dx[VZ] = (fz_total + p[P.MASS] * gz) / p[P.SPRUNG_MASS]
    dx[ROLL] = x[ROLL_RATE]
    dx[ROLL_RATE] = mx_roll / ix - (iz - iy) / ix * yaw_rate * yaw_rate * sf * cf  # (3.1), first line
    dx[SUSP_LEFT] = ds_l
    dx[SUSP_RIGHT] = ds_r
    aux[AUX_FZ_LEFT] = fz_l
    aux[AUX_FZ_RIGHT] = fz_r
    aux[AUX_LTR] = (fz_r - fz_l) / fz_total if fz_total > 0.0 else 0.0
    aux[AUX_TIRE_DEFL_LEFT] = defl_l
    aux[AUX_TIRE_DEFL_RIGHT] = defl_r
    return fz_total


@jit(model=True)
def separated_rhs(t, x, args, aux, dx):
    """Right-hand side of the separated yaw-roll model (yaw rows 0-8, roll rows 9-14).

    The yaw model's total normal load is the roll model's, from the current roll states; the
    roll model's lateral force is the yaw model's, from the current yaw states. ``args`` is a
    :class:`rollover.integration.records.RhsArgs`.
    """
    p = args.p
    roll = x[ROLL]
    bank, grade, _ = road_at(args.road, t if args.road_by_time else x[X])
    gz = gravity_in_road_frame(bank, grade, p[P.GRAVITY_SLOT])[2]
    fz_l, fz_r = side_loads(p, x[Z], roll, x[SUSP_LEFT], x[SUSP_RIGHT], gz)[:2]
    fy_sum, gy, gz, ghy = yaw_model_rows(t, x, args, fz_l + fz_r, aux, dx)
    roll_model_rows(t, x, args, fy_sum, x[YAW_RATE], aux, dx)
    aux[AUX_AY_BODY] = math.cos(roll) * (aux[AUX_AY] - ghy) + math.sin(roll) * (dx[VZ] - gz)


@jit
def yaw_measurements(aux: np.ndarray, out: np.ndarray) -> None:
    """The yaw model's sensors (thesis 4.3.1): longitudinal speed, lateral acceleration."""
    out[0] = aux[AUX_VX]
    out[1] = aux[AUX_AY]


@jit
def roll_measurements(x: np.ndarray, out: np.ndarray) -> None:
    """The roll model's sensors (thesis 4.3.2): suspension deflections, left and right."""
    out[0] = x[SUSP_LEFT]
    out[1] = x[SUSP_RIGHT]


def initial_state(vehicle, speed: float, p: np.ndarray | None = None) -> np.ndarray:
    """Straight-ahead static equilibrium of the separated model at ``speed``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Forward speed [m/s].
    p : numpy.ndarray, optional
        Its packed parameters.

    Returns
    -------
    numpy.ndarray
        The 15-state vector.
    """
    if p is None:
        p = P.pack(vehicle)
    x0 = np.zeros(N_STATES)
    x0[VX_ROAD] = speed
    for axle, wheel in ((WHEEL_SPEED_FRONT, 0), (WHEEL_SPEED_REAR, 2)):
        re = p[P.TIRE_RADIUS] - p[P.STATIC_LOAD + wheel] / p[P.TIRE_VERTICAL_STIFFNESS]
        x0[axle] = speed / re
    return x0


def side_deflections(columns) -> tuple[np.ndarray, np.ndarray]:
    """Left and right imaginary-tire deflections, <= 0 once the side has lifted.

    Parameters
    ----------
    columns : mapping
        The output columns by name (a trajectory table, or a dict of arrays).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Deflections of the left and right sides.
    """
    return np.asarray(columns["tire_defl_left"]), np.asarray(columns["tire_defl_right"])


# -- the model's events, as the run loop takes them (rollover.integration.loop.run_loop) --------


@jit
def roll_stop_reached(x, events):
    """The model's stop: |roll| beyond ``events.roll_stop`` (an ``integration.loop.Events``).

    Parameters
    ----------
    x : numpy.ndarray
        The state.
    events : Events
        The run's events record.

    Returns
    -------
    bool
    """
    return abs(x[ROLL]) > events.roll_stop


@jit
def switch_signal(x):
    """The signal the driver's countersteer switch watches (``maneuvers.record.switch_fires``):
    the roll rate.

    Parameters
    ----------
    x : numpy.ndarray
        The state.

    Returns
    -------
    float
    """
    return x[ROLL_RATE]
