"""The 21-state full-car model of thesis chapter 2 on a banked, graded, curved road.

States (thesis Table 3.1 order; names in ``STATE_NAMES``): the CG position along, across
and normal to the road and its rates in the road frame (2.40); yaw, pitch and roll Euler
angles and rates (2.8); the road heading (the thesis lists its rate, which (2.41) makes
algebraic: we carry the angle, needed for the relative yaw of (2.38)); four wheel spin
rates (2.36); four spring compressions (2.29), which are states because each corner has
the tire's vertical compliance in series with the spring and damper (see docs/model.md).

The body is one rigid body for translation along the road and for rotation about its CG,
with tire forces acting at the contact patches (2.9)-(2.20); the sprung mass alone heaves.
Gravity enters through the road frame (2.37). All angles in radians, ISO 8855 axes: x
forward, y left, z up; roll positive right side down, so a left turn rolls it positive.
"""

from __future__ import annotations

import math

import numpy as np

from ..maneuvers.record import SPEED_HOLD, SPEED_TARGET, handwheel_at
from ..physics import command as C
from ..physics import params as P
from ..physics.road import gravity_in_road_frame, road_profile_at
from ..physics.suspension import spring_force
from ..physics.tire import corner_tire_forces, effective_radius, slip_angle, slip_ratio
from ..runtime.interp import table_at
from ..runtime.jit import jit
from ..runtime.slots import WHEELS, SlotLayout

STATE_NAMES = (
    "x",
    "vx_road",
    "y",
    "vy_road",
    "z",
    "vz",
    "yaw",
    "yaw_rate",
    "pitch",
    "pitch_rate",
    "roll",
    "roll_rate",
    "road_yaw",
    "wheel_speed_fl",
    "wheel_speed_fr",
    "wheel_speed_rr",
    "wheel_speed_rl",
    "spring_compression_fl",
    "spring_compression_fr",
    "spring_compression_rr",
    "spring_compression_rl",
)
X, VX_ROAD, Y, VY_ROAD, Z, VZ = 0, 1, 2, 3, 4, 5
YAW, YAW_RATE, PITCH, PITCH_RATE, ROLL, ROLL_RATE = 6, 7, 8, 9, 10, 11
ROAD_YAW = 12
WHEEL_SPEED = 13  # 4 slots, wheels 1-4 (FL, FR, RR, RL)
SPRING = 17  # 4 slots, spring compressions H_1..H_4
N_STATES = 21

# -- auxiliary outputs written by the right-hand side ---------------------------------------
# declared once, in slot order; the AUX_* constants below are bound to it (plain ints, which
# numba folds), AUX_NAMES is one name a slot
AUX_LAYOUT = SlotLayout(
    ("fz", WHEELS),  # tire normal loads [N]
    ("fx", WHEELS),  # tire forces along the vehicle heading [N]
    ("fy", WHEELS),  # tire forces across the vehicle heading [N]
    ("slip_ratio", WHEELS),
    ("slip_angle", WHEELS),  # [rad]
    "steer",  # mean front road-wheel angle [rad]
    "steer_fl",
    "steer_fr",
    "ax",  # CG acceleration along the heading, in the road plane [m/s^2]
    "ay",  # CG acceleration across the heading, in the road plane [m/s^2]
    "ax_body",  # accelerometer on the body (specific force, gravity included) [m/s^2]
    "ay_body",
    "az_body",
    "ltr",  # load-transfer ratio (right - left) / total
    "bank",
    "grade",
    "curvature",
    "vx",  # CG velocity along the heading [m/s]
    "vy",  # CG velocity across the heading [m/s]
    "handwheel",
    "drive_torque",  # total drive torque [N m]
    "brake_torque",  # total brake torque [N m]
    ("susp_defl", WHEELS),  # spring compression beyond static [m]
    ("tire_defl", WHEELS),  # tire deflection [m], negative when lifted
    "roll_rate_body",  # body-frame angular rates (gyros) [rad/s]
    "pitch_rate_body",
    "yaw_rate_body",
)
AUX_FZ = AUX_LAYOUT.offset("fz")
AUX_FX = AUX_LAYOUT.offset("fx")
AUX_FY = AUX_LAYOUT.offset("fy")
AUX_SLIP_RATIO = AUX_LAYOUT.offset("slip_ratio")
AUX_SLIP_ANGLE = AUX_LAYOUT.offset("slip_angle")
AUX_STEER = AUX_LAYOUT.offset("steer")
AUX_STEER_FL = AUX_LAYOUT.offset("steer_fl")
AUX_STEER_FR = AUX_LAYOUT.offset("steer_fr")
AUX_AX = AUX_LAYOUT.offset("ax")
AUX_AY = AUX_LAYOUT.offset("ay")
AUX_AX_BODY = AUX_LAYOUT.offset("ax_body")
AUX_AY_BODY = AUX_LAYOUT.offset("ay_body")
AUX_AZ_BODY = AUX_LAYOUT.offset("az_body")
AUX_LTR = AUX_LAYOUT.offset("ltr")
AUX_BANK = AUX_LAYOUT.offset("bank")
AUX_GRADE = AUX_LAYOUT.offset("grade")
AUX_CURVATURE = AUX_LAYOUT.offset("curvature")
AUX_VX = AUX_LAYOUT.offset("vx")
AUX_VY = AUX_LAYOUT.offset("vy")
AUX_HANDWHEEL = AUX_LAYOUT.offset("handwheel")
AUX_DRIVE = AUX_LAYOUT.offset("drive_torque")
AUX_BRAKE = AUX_LAYOUT.offset("brake_torque")
AUX_SUSP_DEFL = AUX_LAYOUT.offset("susp_defl")
AUX_TIRE_DEFL = AUX_LAYOUT.offset("tire_defl")
AUX_ROLL_RATE_BODY = AUX_LAYOUT.offset("roll_rate_body")
AUX_PITCH_RATE_BODY = AUX_LAYOUT.offset("pitch_rate_body")
AUX_YAW_RATE_BODY = AUX_LAYOUT.offset("yaw_rate_body")
N_AUX = len(AUX_LAYOUT)
AUX_NAMES = AUX_LAYOUT.slots

# the yaw-roll-pitch split of the switching scheme (thesis 6.2): planar rows first, body rows second
PLANAR_GROUP = np.zeros(N_STATES)
for _slot in (X, VX_ROAD, Y, VY_ROAD, YAW, YAW_RATE, ROAD_YAW, *range(WHEEL_SPEED, WHEEL_SPEED + 4)):
    PLANAR_GROUP[_slot] = 1.0
PLANAR_GROUP.setflags(write=False)

BRAKE_SPEED_SCALE = 0.5  # rad/s: brake torque fades in over this wheel speed (no chatter)


@jit(inline="always")
def corner_geometry(p: np.ndarray, i: int) -> tuple[float, float, int, int, int, int]:
    """Body-frame x, y of corner i and the slots of its axle's parameters."""
    if i < 2:
        x = p[P.CG_TO_FRONT]
        half = 0.5 * p[P.TRACK_FRONT]
        front = 1
    else:
        x = -p[P.CG_TO_REAR]
        half = 0.5 * p[P.TRACK_REAR]
        front = 0
    y = half if (i == 0 or i == 3) else -half  # wheels 1 and 4 are on the left
    opposite = i ^ 1  # FL <-> FR, RR <-> RL (a tuple lookup adds a raise path: refcounts stay)
    if front == 1:
        return x, y, P.SPRING_FRONT, P.DAMPING_FRONT, P.ANTI_ROLL_FRONT, opposite
    return x, y, P.SPRING_REAR, P.DAMPING_REAR, P.ANTI_ROLL_REAR, opposite


@jit(inline="always")
def planar_translation(fx_sum, fy_sum, cr, sr, m, gx, gy, vx_road, vy_road, road_yaw_rate):
    """Translation in the road plane (2.38)-(2.40) and the CG acceleration (2.39).

    Tire force sums are along and across the heading; (cr, sr) are cos and sin of the
    relative yaw. Returns (dvx_road, dvy_road, a_x, a_y) with the accelerations in the
    heading frame.
    """
    frx = fx_sum * cr - fy_sum * sr
    fry = fx_sum * sr + fy_sum * cr
    dvx_road = frx / m + gx + vy_road * road_yaw_rate
    dvy_road = fry / m + gy - vx_road * road_yaw_rate
    arx = dvx_road - vy_road * road_yaw_rate
    ary = dvy_road + vx_road * road_yaw_rate
    return dvx_road, dvy_road, arx * cr + ary * sr, -arx * sr + ary * cr


@jit(inline="always")
def ackermann_angles(p: np.ndarray, delta: float) -> tuple[float, float]:
    """Front-left and front-right road-wheel angles from the mean angle, thesis (2.27).

    cot(outer) - cot(inner) = sb_1 / (l_1 + l_2), split symmetrically about the mean.
    """
    if p[P.ACKERMANN] < 0.5:
        return delta, delta
    wb = p[P.CG_TO_FRONT] + p[P.CG_TO_REAR]
    half = 0.5 * p[P.TRACK_FRONT]
    tn = math.tan(delta)
    left = math.atan(wb * tn / (wb - half * tn))
    right = math.atan(wb * tn / (wb + half * tn))
    return left, right


@jit(model=True)
def full_car_rhs(t, x, args, aux, dx):
    """Right-hand side dx/dt of the full-car model, written into ``dx``; outputs into ``aux``.

    ``args`` is a :class:`rollover.integration.records.RhsArgs`; ``args.switch[0]`` is the time the
    maneuver's countersteer switch fired (``NEVER`` before). ``args.options.pitch_locked``
    makes it the integrated yaw-roll model, ``args.options.free_rolling`` holds the wheels at
    free rolling.
    """
    p = args.p
    settings = args.settings
    g = p[P.GRAVITY_SLOT]
    m = p[P.MASS]

    # -- road (2.37), (2.41); its friction factor scales every tire's grip -----------------
    bank, grade, curvature, mu = road_profile_at(args.road, t if args.road_by_time else x[X])
    gx, gy, gz = gravity_in_road_frame(bank, grade, g)
    road_yaw_rate = x[VX_ROAD] * curvature  # (2.41)
    rel_yaw = x[YAW] - x[ROAD_YAW]  # epsilon_r of (2.38)
    cr, sr = math.cos(rel_yaw), math.sin(rel_yaw)

    # -- velocities in the heading frame (road plane, along the vehicle's x) ---------------
    u = x[VX_ROAD] * cr + x[VY_ROAD] * sr
    v = -x[VX_ROAD] * sr + x[VY_ROAD] * cr
    r = x[YAW_RATE]

    # -- body attitude relative to the road: R = Ry(pitch) Rx(roll) (2.11) ------------------
    sp, cp = math.sin(x[PITCH]), math.cos(x[PITCH])
    sf, cf = math.sin(x[ROLL]), math.cos(x[ROLL])
    hm = p[P.MOUNT_BELOW_CG]
    cg_height = p[P.CG_HEIGHT] + x[Z]

    # -- driver ----------------------------------------------------------------------------
    command = args.command
    if command[C.STEER_ACTIVE] > 0.5:  # a closed-loop driver steers
        handwheel = command[C.HANDWHEEL]
    else:
        handwheel = handwheel_at(t, args.switch[0], args.steer, args.steer_after)
    delta = handwheel / p[P.STEERING_RATIO]
    dmax = p[P.MAX_ROAD_WHEEL_ANGLE]
    delta = min(max(delta, -dmax), dmax)
    delta_fl, delta_fr = ackermann_angles(p, delta) if delta != 0.0 else (0.0, 0.0)
    brake_total = max(table_at(args.brake, t), 0.0)
    if command[C.DRIVE_ACTIVE] > 0.5:  # a closed-loop speed controller drives
        drive_total = command[C.DRIVE]
    else:
        drive_total = table_at(args.drive, t)
        if settings[SPEED_HOLD] > 0.5:
            # speed hold: proportional drive torque, never braking
            drive_total += p[P.SPEED_HOLD_GAIN] * m * p[P.TIRE_RADIUS] * (settings[SPEED_TARGET] - u)
    drive_total = min(max(drive_total, 0.0), p[P.MAX_DRIVE_TORQUE], command[C.DRIVE_LIMIT])
    front_drive = p[P.DRIVE_FRONT_SHARE]
    front_brake = p[P.BRAKE_FRONT_SHARE]
    # a coasting prediction may hold the wheels at free rolling: the wheel-spin mode
    # (several hundred 1/s under load) then no longer limits the step
    free_rolling = args.options.free_rolling

    # -- corners: suspension (2.29)-(2.30), tire (2.31)-(2.35), wheel (2.36) ------------------
    kt = p[P.TIRE_VERTICAL_STIFFNESS]
    lateral_compliance = p[P.LATERAL_COMPLIANCE]  # [m/N], 0: rigid contact patch
    fx_sum = 0.0
    fy_sum = 0.0
    fz_sum = 0.0
    mx = 0.0
    my = 0.0
    mz = 0.0
    fz_left = 0.0
    fz_right = 0.0
    brake_applied = 0.0
    for i in range(4):
        xi, yi, spring_slot, damp_slot, arb_slot, opp = corner_geometry(p, i)
        # mount point (xi, yi, -hm) in heading axes
        mxh = cp * xi + sp * sf * yi - sp * cf * hm
        myh = cf * yi + sf * hm
        mzh = -sp * xi + cp * sf * yi - cp * cf * hm
        drop = -(x[Z] + mzh + hm)  # corner displacement toward the road since static
        h = x[SPRING + i]
        h0 = p[P.STATIC_COMPRESSION + i]
        fz0 = p[P.STATIC_LOAD + i]
        tire_defl = fz0 / kt + drop - (h - h0)
        fz = kt * tire_defl if tire_defl > 0.0 else 0.0
        unsprung = p[P.UNSPRUNG_FRONT] if i < 2 else p[P.UNSPRUNG_REAR]
        f_spring = spring_force(p, spring_slot, h, h0) + p[arb_slot] * (h - x[SPRING + opp])
        # massless wheel: tire load = spring + damper + wheel weight; solve for the damper rate
        dx[SPRING + i] = (fz + unsprung * gz - f_spring) / p[damp_slot]

        # steering, roll steer (2.35); camber follows the body roll
        if i == 0:
            delta_i = delta_fl
        elif i == 1:
            delta_i = delta_fr
        else:
            delta_i = 0.0
        kappa = p[P.ROLL_STEER_FRONT] if i < 2 else p[P.ROLL_STEER_REAR]
        delta_i -= kappa * x[ROLL]
        cd, sd = math.cos(delta_i), math.sin(delta_i)
        # contact patch velocity (2.34), wheel-plane components
        ui = u - r * myh
        vi = v + r * mxh
        uw = ui * cd + vi * sd
        vw = -ui * sd + vi * cd
        # (2.31) at the wheel's static load by default: with the instantaneous load the
        # rolling radius closes an unstable loop through pitch (docs/errata.md, T10)
        re = effective_radius(p, fz0 + p[P.ROLLING_RADIUS_LOAD_SHARE] * (fz - fz0))
        omega = x[WHEEL_SPEED + i]
        lam = 0.0 if free_rolling else slip_ratio(omega, re, uw)
        alpha = slip_angle(uw, vw)
        fa, fb = corner_tire_forces(p, i < 2, fz, lam, alpha, -x[ROLL], mu)
        # wheel frame -> heading frame (2.28)
        fxi = fa * cd - fb * sd
        fyi = fa * sd + fb * cd
        # the load point: below the mount, moved by the lateral compliance of tire, wheel
        # and suspension along the wheel's lateral axis, toward the force (docs/model.md,
        # "Lateral compliance", eq. LC1): inward on a cornering tire, so the loaded tire's
        # arm shortens. Only the moment arms move; the slips stay at the mount (no algebraic
        # loop). Zero compliance skips it: exactly the rigid patch.
        px = mxh
        py = myh
        if lateral_compliance > 0.0:
            shift = lateral_compliance * fb
            px -= shift * sd
            py += shift * cd
        # moments about the CG of the force at the contact patch (px, py, -cg_height)
        mx += py * fz - (-cg_height) * fyi
        my += (-cg_height) * fxi - px * fz
        mz += px * fyi - py * fxi
        fx_sum += fxi
        fy_sum += fyi
        fz_sum += fz
        if i == 0 or i == 3:
            fz_left += fz
        else:
            fz_right += fz
        # wheel spin (2.36)
        share_drive = 0.5 * (front_drive if i < 2 else 1.0 - front_drive)
        share_brake = 0.5 * (front_brake if i < 2 else 1.0 - front_brake)
        wheel_brake = share_brake * brake_total + max(command[C.BRAKE + i], 0.0)
        t_brake = 0.0
        if wheel_brake > 0.0:
            t_brake = wheel_brake * math.tanh(omega / BRAKE_SPEED_SCALE)
        brake_applied += wheel_brake
        dx[WHEEL_SPEED + i] = (
            0.0 if free_rolling else (share_drive * drive_total - t_brake - re * fa) / p[P.WHEEL_INERTIA]
        )

        aux[AUX_FZ + i] = fz
        aux[AUX_FX + i] = fxi
        aux[AUX_FY + i] = fyi
        aux[AUX_SLIP_RATIO + i] = lam
        aux[AUX_SLIP_ANGLE + i] = alpha
        aux[AUX_SUSP_DEFL + i] = h - h0
        aux[AUX_TIRE_DEFL + i] = tire_defl

    # -- rotational dynamics: Euler's equations (2.7) in Euler angles (2.4), (2.5), (2.8) ---
    # moment from heading axes to body axes: M_b = R^T M_h
    mxb = cp * mx - sp * mz
    myb = sp * sf * mx + cf * my + cp * sf * mz
    mzb = sp * cf * mx - sf * my + cp * cf * mz
    ix, iy, iz = p[P.ROLL_INERTIA], p[P.PITCH_INERTIA], p[P.YAW_INERTIA]
    dyaw, dpitch, droll = x[YAW_RATE], x[PITCH_RATE], x[ROLL_RATE]
    wx = droll - dyaw * sp  # (2.4)
    wy = dpitch * cf + dyaw * cp * sf
    wz = -dpitch * sf + dyaw * cp * cf
    dwx = (mxb + (iy - iz) * wy * wz) / ix  # (2.7)
    dwy = (myb + (iz - ix) * wz * wx) / iy
    dwz = (mzb + (ix - iy) * wx * wy) / iz
    # subtract the Euler-rate products of (2.5), then invert the kinematic matrix
    ex = dwx + dyaw * dpitch * cp
    ey = dwy + dpitch * droll * sf + dyaw * dpitch * sp * sf - dyaw * droll * cp * cf
    ez = dwz + dpitch * droll * cf + dyaw * dpitch * sp * cf + dyaw * droll * cp * sf
    ddpitch = ey * cf - ez * sf
    ddyaw = (ey * sf + ez * cf) / cp  # with pitch = 0 this is thesis (3.1), second line
    ddroll = ex + ddyaw * sp  # with pitch = 0: (3.1), first line
    if args.options.pitch_locked:
        # integrated yaw-roll model (thesis 3.4): Euler pitch and its rate stay zero
        dpitch = 0.0
        ddpitch = 0.0

    # -- translational dynamics in the road frame (2.38)-(2.40) ------------------------------
    dvx_road, dvy_road, ahx, ahy = planar_translation(
        fx_sum, fy_sum, cr, sr, m, gx, gy, x[VX_ROAD], x[VY_ROAD], road_yaw_rate
    )
    dvz = (fz_sum + m * gz) / p[P.SPRUNG_MASS]  # unsprung masses do not heave

    dx[X] = x[VX_ROAD]
    dx[VX_ROAD] = dvx_road
    dx[Y] = x[VY_ROAD]
    dx[VY_ROAD] = dvy_road
    dx[Z] = x[VZ]
    dx[VZ] = dvz
    dx[YAW] = dyaw
    dx[YAW_RATE] = ddyaw
    dx[PITCH] = dpitch
    dx[PITCH_RATE] = ddpitch
    dx[ROLL] = droll
    dx[ROLL_RATE] = ddroll
    dx[ROAD_YAW] = road_yaw_rate

    # -- outputs -----------------------------------------------------------------------------
    # specific force (acceleration minus gravity) in heading, then body axes
    ghx = gx * cr + gy * sr
    ghy = -gx * sr + gy * cr
    fhx, fhy, fhz = ahx - ghx, ahy - ghy, dvz - gz
    aux[AUX_AX] = ahx
    aux[AUX_AY] = ahy
    aux[AUX_AX_BODY] = cp * fhx - sp * fhz
    aux[AUX_AY_BODY] = sp * sf * fhx + cf * fhy + cp * sf * fhz
    aux[AUX_AZ_BODY] = sp * cf * fhx - sf * fhy + cp * cf * fhz
    aux[AUX_LTR] = (fz_right - fz_left) / fz_sum if fz_sum > 0.0 else 0.0
    aux[AUX_STEER] = delta
    aux[AUX_STEER_FL] = delta_fl
    aux[AUX_STEER_FR] = delta_fr
    aux[AUX_BANK] = bank
    aux[AUX_GRADE] = grade
    aux[AUX_CURVATURE] = curvature
    aux[AUX_VX] = u
    aux[AUX_VY] = v
    aux[AUX_HANDWHEEL] = handwheel
    aux[AUX_DRIVE] = drive_total
    aux[AUX_BRAKE] = brake_applied
    aux[AUX_ROLL_RATE_BODY] = wx
    aux[AUX_PITCH_RATE_BODY] = wy
    aux[AUX_YAW_RATE_BODY] = wz


def initial_state(vehicle, speed: float, p: np.ndarray | None = None) -> np.ndarray:
    """Static equilibrium on a flat road moving straight ahead at ``speed``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Forward speed [m/s].
    p : numpy.ndarray, optional
        Its packed parameters (packed here when omitted).

    Returns
    -------
    numpy.ndarray
        The 21-state vector: springs at their static compression, wheels rolling freely.
    """
    if p is None:
        p = P.pack(vehicle)
    x0 = np.zeros(N_STATES)
    x0[VX_ROAD] = speed
    for i in range(4):
        x0[SPRING + i] = p[P.STATIC_COMPRESSION + i]
        re = p[P.TIRE_RADIUS] - p[P.STATIC_LOAD + i] / p[P.TIRE_VERTICAL_STIFFNESS]
        x0[WHEEL_SPEED + i] = speed / re
    return x0


def side_deflections(columns) -> tuple[np.ndarray, np.ndarray]:
    """Left and right tire deflections that fall to <= 0 once both tires of a side have lifted.

    Parameters
    ----------
    columns : mapping
        The output columns by name (a trajectory table, or a dict of arrays).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The larger deflection of each side's two tires [m].
    """
    left = np.maximum(np.asarray(columns["tire_defl_fl"]), np.asarray(columns["tire_defl_rl"]))
    right = np.maximum(np.asarray(columns["tire_defl_fr"]), np.asarray(columns["tire_defl_rr"]))
    return left, right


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
