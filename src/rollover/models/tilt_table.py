"""The tilt table's lip (SAE J2180): the full car's right-hand side on a tilt table.

A tilt table has a lip along its low edge: the low-side tires rest against it, so the car
tips instead of sliding off (without one, a car whose SSF is above the tires' friction,
tan(tip angle) > mu, slides first: the rajamani_suv reached 41 m/s sideways). The lip is a
stiff, damped lateral contact on each loaded low-side tire once its contact patch has moved
:data:`LIP_GAP` toward the low edge; it pushes only, and it is added to the full car's
right-hand side here (forces and moments exactly as the model sums a tire's), so no other
maneuver changes. docs/procedures.md, "Tilt table", derives the constants; the runners that
integrate it are :func:`rollover.sim.runners.tilt_table_fixed` and
:func:`rollover.sim.runners.tilt_table_exponential`.
"""

from __future__ import annotations

import math

from ..physics import params as P
from ..runtime.jit import jit
from . import full_car as FC

LIP_GAP = 0.003  # [m] the tire's free travel before it touches the lip
LIP_STIFFNESS = 5.0e6  # [N/m] a tire: under m g sin(50 deg) / 2 of a 2.2 t SUV, 1.7 mm
LIP_DAMPING = 1.0e5  # [N s/m] a tire: about 0.7 of critical on half the car's mass


@jit(model=True)
def tilt_table_lip_rhs(t, x, args, aux, dx):
    """The full car's right-hand side with the tilt table's lip on the low-side tires.

    The lip's lateral force acts at each loaded low-side contact patch once the patch has
    moved :data:`LIP_GAP` toward the low edge (the model's contact kinematics: the CG's
    lateral displacement plus the yaw's), ``k e + c de/dt``, never pulling. Its moments about
    the CG and its share of the translation are added as the model adds a tire's force.
    """
    FC.full_car_rhs(t, x, args, aux, dx)
    bank = aux[FC.AUX_BANK]
    if bank == 0.0:
        return
    side = -1.0 if bank > 0.0 else 1.0  # road-frame y toward the low edge (bank > 0: right)
    p = args.p
    rel_yaw = x[FC.YAW] - x[FC.ROAD_YAW]
    cr, sr = math.cos(rel_yaw), math.sin(rel_yaw)
    sp, cp = math.sin(x[FC.PITCH]), math.cos(x[FC.PITCH])
    sf, cf = math.sin(x[FC.ROLL]), math.cos(x[FC.ROLL])
    hm = p[P.MOUNT_BELOW_CG]
    cg_height = p[P.CG_HEIGHT] + x[FC.Z]
    mx = 0.0
    my = 0.0
    mz = 0.0
    force_y = 0.0
    for i in range(4):
        xi, yi, _, _, _, _ = FC.corner_geometry(p, i)
        if yi * side <= 0.0 or aux[FC.AUX_FZ + i] <= 0.0:
            continue  # a high-side tire, or one off the table
        travel = side * (x[FC.Y] + xi * sr) - LIP_GAP
        if travel <= 0.0:
            continue
        rate = side * (x[FC.VY_ROAD] + xi * cr * x[FC.YAW_RATE])
        push = LIP_STIFFNESS * travel + LIP_DAMPING * rate
        if push <= 0.0:
            continue
        f_road = -side * push  # road-frame y
        fxi = f_road * sr  # in heading axes
        fyi = f_road * cr
        mxh = cp * xi + sp * sf * yi - sp * cf * hm
        myh = cf * yi + sf * hm
        mx += cg_height * fyi
        my -= cg_height * fxi
        mz += mxh * fyi - myh * fxi
        force_y += f_road
    if force_y == 0.0:
        return
    dx[FC.VY_ROAD] += force_y / p[P.MASS]
    # the moment through R^T and Euler's equations: linear in it, as the model does it
    mxb = cp * mx - sp * mz
    myb = sp * sf * mx + cf * my + cp * sf * mz
    mzb = sp * cf * mx - sf * my + cp * cf * mz
    ex = mxb / p[P.ROLL_INERTIA]
    ey = myb / p[P.PITCH_INERTIA]
    ez = mzb / p[P.YAW_INERTIA]
    ddyaw = (ey * sf + ez * cf) / cp
    ddpitch = 0.0 if args.options.pitch_locked else ey * cf - ez * sf
    dx[FC.YAW_RATE] += ddyaw
    dx[FC.PITCH_RATE] += ddpitch
    dx[FC.ROLL_RATE] += ex + ddyaw * sp
