"""Cached entry points of the runners, one per production model and scheme (the registry,
:mod:`rollover.registry`, hands them out as ``ModelSpec.fixed`` and ``ModelSpec.switching``).

``rollover.integrate.run_fixed_step`` and ``run_switching`` take the model's right-hand side as
an argument, which numba cannot cache across processes. These wrappers call them with a fixed
right-hand side, so their signatures hold no function and numba caches them: a fresh process
starts a simulation in about two seconds instead of seven. Their ``args`` is a
:class:`rollover.inputs.RhsArgs`.
"""

from __future__ import annotations

import math

from . import params as P
from ._jit import jit
from .integrate import run_exponential, run_fixed_step, run_switching
from .models import full_car as FC
from .models import roll_plane as RP
from .models import separated as SEP

# Explicit one-liners, not made by a factory: numba keys a cache entry by the function's
# source location, which all the functions of one factory share. Each takes ``(x0, t0,
# config, method, args)``: ``config`` a RunConfig, ``method`` the loop's TableauArrays (its
# stiff rows for the exponential, its (tableau, group, n_inner) for the switching runners),
# ``args`` an RhsArgs, whose switch and settings the loop reads.


@jit
def full_car_fixed(x0, t0, config, tableau, args):
    """``run_fixed_step`` of the full-car model (and the yaw-roll model, pitch locked in p)."""
    return run_fixed_step(FC.full_car_rhs, x0, t0, config, tableau, args, args.switch, args.settings)


@jit
def full_car_exponential(x0, t0, config, stiff_rows, args):
    """``run_exponential`` of the full-car model (ETDRK4, the wheel spins exponential)."""
    return run_exponential(FC.full_car_rhs, x0, t0, config, stiff_rows, args, args.switch, args.settings)


@jit
def full_car_switching(x0, t0, config, split, args):
    """``run_switching`` of the full-car model (the separated yaw-roll-pitch model)."""
    tableau, group, n_inner = split
    return run_switching(
        FC.full_car_rhs, x0, t0, config, tableau, group, n_inner, args, args.switch, args.settings
    )


@jit
def separated_fixed(x0, t0, config, tableau, args):
    """``run_fixed_step`` of the separated yaw-roll model."""
    return run_fixed_step(SEP.separated_rhs, x0, t0, config, tableau, args, args.switch, args.settings)


@jit
def separated_switching(x0, t0, config, split, args):
    """``run_switching`` of the separated yaw-roll model."""
    tableau, group, n_inner = split
    return run_switching(
        SEP.separated_rhs, x0, t0, config, tableau, group, n_inner, args, args.switch, args.settings
    )


@jit
def roll_plane_fixed(x0, t0, config, tableau, args):
    """``run_fixed_step`` of the yaw model with Rajamani's roll-plane model."""
    return run_fixed_step(RP.roll_plane_rhs, x0, t0, config, tableau, args, args.switch, args.settings)


# -- the tilt table's lip (SAE J2180) ---------------------------------------------------------
# A tilt table has a lip along its low edge: the low-side tires rest against it, so the car
# tips instead of sliding off (without one, a car whose SSF is above the tires' friction,
# tan(tip angle) > mu, slides first: the rajamani_suv reached 41 m/s sideways). The lip is a
# stiff, damped lateral contact on each loaded low-side tire once its contact patch has moved
# LIP_GAP toward the low edge; it pushes only, and it is added to the full car's right-hand
# side here (forces and moments exactly as the model sums a tire's), so no other maneuver
# changes. docs/procedures.md, "Tilt table", derives the constants.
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


# not cached: numba refuses these two (its "dynamic globals" check trips on the lip's right-
# hand side passed as an argument), so a process compiles them on its first tilt table, ~20 s
@jit(cache=False)
def tilt_table_fixed(x0, t0, config, tableau, args):
    """``run_fixed_step`` of the full car on a tilt table with its lip."""
    return run_fixed_step(tilt_table_lip_rhs, x0, t0, config, tableau, args, args.switch, args.settings)


@jit(cache=False)
def tilt_table_exponential(x0, t0, config, stiff_rows, args):
    """``run_exponential`` of the full car on a tilt table with its lip."""
    return run_exponential(tilt_table_lip_rhs, x0, t0, config, stiff_rows, args, args.switch, args.settings)
