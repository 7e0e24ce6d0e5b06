"""The predictor's compiled kernels: one prediction of the full car from a state, and several
in one call.

:func:`predict_kernel` integrates the full-car model (or the integrated yaw-roll model, the
pitch locked by its options) with the inputs of its record and returns the times to rollover
and to two-wheel lift, the peak |LTR| and the peak |roll|; :func:`predict_pairs` runs many
such predictions, each on its own predictor record and handwheel table, without a Python
round trip a prediction. :mod:`rollover.sim.fast_predictor` holds the classes that call them.
"""

from __future__ import annotations

import numpy as np

from ..integration.records import RhsArgs
from ..integration.solvers import all_finite, rk_step
from ..models import full_car as FC
from ..runtime.jit import jit


@jit
def predict_kernel(
    x0, dt, n_steps, a, b, c, args, rollover_roll, roll_out, ltr_out, stop_at_lift=False, lift_ltr=np.inf
):
    """Integrate the full-car model from ``x0`` with the inputs in ``args``.

    Writes roll and LTR at the start of every step into ``roll_out`` / ``ltr_out`` (length
    at least ``n_steps + 1``) and stops at rollover or a non-finite state, and at the
    two-wheel lift when ``stop_at_lift`` (the reachable set needs no more). The lift is
    both tires of a side unloaded, or |LTR| reaching ``lift_ltr`` (1 - the model-structure
    margin, ``MonitorSettings.lift_margin``; inf: the tires alone). Returns
    (time to rollover, time to two-wheel lift, peak |LTR|, peak |roll|, rows written); the
    times are inf when the event is not reached.
    """
    n = x0.shape[0]
    aux = np.zeros(FC.N_AUX)
    aux_first = np.zeros(FC.N_AUX)
    work = np.zeros((b.shape[0], n))
    stage = np.zeros(n)
    x = x0.copy()
    x_new = x0.copy()
    ttr = np.inf
    t_lift = np.inf
    peak_ltr = 0.0
    peak_roll = 0.0
    rows = 0
    for k in range(n_steps + 1):
        t = k * dt
        if k < n_steps:
            rk_step(FC.full_car_rhs, t, x, dt, a, b, c, args, aux, aux_first, work, stage, x_new)
        else:
            FC.full_car_rhs(t, x, args, aux_first, stage)
        roll = abs(x[FC.ROLL])
        ltr = aux_first[FC.AUX_LTR]
        roll_out[k] = x[FC.ROLL]
        ltr_out[k] = ltr
        rows = k + 1
        peak_ltr = max(peak_ltr, abs(ltr))
        peak_roll = max(peak_roll, roll)
        if t_lift == np.inf:
            d = aux_first[FC.AUX_TIRE_DEFL :]
            # both tires of a side, or the margin's |LTR| (our model lifts late, docs/evaluation.md)
            if max(d[0], d[3]) <= 0.0 or max(d[1], d[2]) <= 0.0 or abs(ltr) >= lift_ltr:
                t_lift = t
                if stop_at_lift:
                    break
        if roll >= rollover_roll:
            if k == 0:
                ttr = 0.0
            else:  # the design notes: first crossing of the rollover angle, interpolated
                r0 = abs(roll_out[k - 1])
                ttr = t - dt + (rollover_roll - r0) / (roll - r0) * dt
            break
        if k == n_steps or not all_finite(x_new):
            break
        x, x_new = x_new, x
    return ttr, t_lift, peak_ltr, peak_roll, rows


# the columns of ``predict_pairs``'s results
PAIR_TTR, PAIR_LIFT, PAIR_PEAK_LTR, PAIR_PEAK_ROLL, PAIR_ROWS = range(5)


@jit
def predict_pairs(
    x0s,
    dt,
    n_steps,
    a,
    b,
    c,
    args_list,
    which,
    held,
    hold_steer,
    profile_steer,
    stop_at_lift,
    rollover_roll,
    lift_ltr,
    roll_out,
    ltr_out,
    results,
):
    """Several predictions in one call: pair ``k`` runs :func:`predict_kernel` from ``x0s[k]``
    on the predictor record ``args_list[which[k]]`` with its handwheel table replaced by
    ``hold_steer[k]`` (``held[k]``: the two-breakpoint table of a held or extrapolated angle)
    or ``profile_steer[k]`` (a continuation's), for ``n_steps[k]`` steps. Each pair's roll and
    LTR go to row ``k`` of ``roll_out`` / ``ltr_out``, its (ttr, time to lift, peak |LTR|, peak
    |roll|, rows) to row ``k`` of ``results`` (``PAIR_*`` columns). The arithmetic is the
    single call's: the same answers bit for bit, without a Python round trip a pair.
    """
    for k in range(x0s.shape[0]):
        base = args_list[which[k]]
        steer = hold_steer[k] if held[k] else profile_steer[k]
        args = RhsArgs(
            base.p,
            base.road,
            base.road_by_time,
            steer,
            base.steer_after,
            base.brake,
            base.drive,
            base.settings,
            base.switch,
            base.options,
            base.command,
        )
        ttr, t_lift, peak_ltr, peak_roll, rows = predict_kernel(
            x0s[k],
            dt,
            n_steps[k],
            a,
            b,
            c,
            args,
            rollover_roll,
            roll_out[k],
            ltr_out[k],
            stop_at_lift[k],
            lift_ltr,
        )
        results[k, PAIR_TTR] = ttr
        results[k, PAIR_LIFT] = t_lift
        results[k, PAIR_PEAK_LTR] = peak_ltr
        results[k, PAIR_PEAK_ROLL] = peak_roll
        results[k, PAIR_ROWS] = rows
