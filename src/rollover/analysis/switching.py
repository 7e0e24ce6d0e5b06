"""The error of the switching (ADI-like) scheme of thesis 4.2, measured.

The thesis proves that switching between the yaw and roll groups is stable for a proper
interval tau and that, with an exact inner integrator, its error is O(tau^2) (the close of
4.2.4). That is a *local* (one-interval) error; over a fixed time it accumulates to a global
error O(tau), first order, as for any Lie-type splitting. :func:`switching_error_study`
measures both on the integrated yaw-roll model split into its planar and body groups,
against monolithic RK4 of the same model with a fine step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..integration.loop import events, run_fixed_step, run_switching
from ..integration.records import rhs_arguments
from ..integration.solvers import RK4
from ..maneuvers.record import NEVER, Maneuver
from ..physics import params as P
from ..physics.road import Road
from ..sim.model_specs import MODELS
from ..vehicle.record import Vehicle

DEFAULT_TAUS = (0.0005, 0.001, 0.002, 0.004, 0.008, 0.016)


@dataclass
class SwitchingStudy:
    """Errors of the switching scheme against the monolithic reference.

    Attributes
    ----------
    taus : numpy.ndarray
        Switching intervals [s].
    global_error : numpy.ndarray
        Largest roll-angle error over the run [rad], one per tau.
    local_error : numpy.ndarray
        Largest one-interval error of the roll rate [rad/s] from points along the reference
        (the roll angle, one integration further from the coupling, errs a power of tau
        less after one interval).
    global_order, local_order : float
        Slopes of log error against log tau (least squares).
    stable : numpy.ndarray
        Whether the run stayed bounded, one per tau.
    """

    taus: np.ndarray
    global_error: np.ndarray
    local_error: np.ndarray
    global_order: float
    local_order: float
    stable: np.ndarray


def _setup(vehicle, maneuver, speed, road):
    spec = MODELS["yaw-roll"]
    p = P.pack(vehicle)
    x0 = spec.initial_state(vehicle, speed, p)
    args = rhs_arguments(p, road, maneuver, speed, spec.options(vehicle))
    settings, switch = args.settings, args.switch
    group = MODELS["separated-pitch"].group  # planar rows | body rows of the full-car layout
    return spec, x0, args, settings, switch, group


def _slope(taus, errors):
    good = errors > 0
    return float(np.polyfit(np.log(taus[good]), np.log(errors[good]), 1)[0])


def switching_error_study(
    vehicle: Vehicle,
    maneuver: Maneuver,
    speed: float,
    road: Road | None = None,
    taus=DEFAULT_TAUS,
    duration: float = 4.0,
    inner_step: float = 2.5e-4,
    reference_dt: float = 1.25e-4,
    local_points: int = 12,
) -> SwitchingStudy:
    """Measure global and local errors of switching integration as functions of tau.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    maneuver : Maneuver
        Driver inputs (a smooth one shows the asymptotic orders best).
    speed : float
        Entry speed [m/s].
    road : Road, optional
        Road; flat by default.
    taus : sequence of float
        Switching intervals [s]; each should be a multiple of ``reference_dt``.
    duration : float
        Simulated time [s].
    inner_step : float
        Largest RK4 step inside an interval [s], small so the inner integration is nearly
        exact, as the thesis's (4.17) assumes.
    reference_dt : float
        Step of the monolithic RK4 reference [s].
    local_points : int
        Number of points along the reference from which one interval is taken.

    Returns
    -------
    SwitchingStudy
    """
    road = road or Road.flat()
    spec, x0, args, settings, switch, group = _setup(vehicle, maneuver, speed, road)
    n_ref = int(round(duration / reference_dt))
    ref_config = spec.run_config(reference_dt, n_ref)
    ev = events(switch, settings, 10.0)
    model = (spec.rhs, spec.stop, spec.switch_signal)
    ref_t, ref_x, _, rows, _ = run_fixed_step(*model, x0, 0.0, ref_config, RK4.arrays, args, ev)
    ref_t, ref_x = ref_t[:rows], ref_x[:rows]
    taus = np.asarray(taus, dtype=float)
    g_err, l_err, stable = [], [], []
    starts = np.linspace(0.15 * rows, 0.85 * rows, local_points).astype(int)
    for tau in taus:
        n_inner = max(1, math.ceil(tau / inner_step - 1e-9))
        n_steps = int(round(duration / tau))
        switch[0] = NEVER
        config = spec.run_config(tau, n_steps)
        split = (RK4.arrays, group, n_inner)
        t, x, _, r, status = run_switching(*model, x0, 0.0, config, split, args, ev)
        t, x = t[:r], x[:r]
        ok = status == 0 and np.all(np.isfinite(x))
        stable.append(ok)
        ref_on = np.interp(t, ref_t, ref_x[:, spec.roll_slot])
        g_err.append(float(np.max(np.abs(x[:, spec.roll_slot] - ref_on))) if ok else math.inf)
        # local: one interval from reference states, against the reference after tau
        k_tau = int(round(tau / reference_dt))
        one = spec.run_config(tau, 1)  # a single interval
        worst = 0.0
        for s in starts:
            if s + k_tau >= rows:
                continue
            switch[0] = NEVER
            _, xs, _, rr, _ = run_switching(*model, ref_x[s], ref_t[s], one, split, args, ev)
            worst = max(worst, abs(xs[rr - 1, spec.roll_rate_slot] - ref_x[s + k_tau, spec.roll_rate_slot]))
        l_err.append(worst)
    g_err, l_err = np.array(g_err), np.array(l_err)
    return SwitchingStudy(taus, g_err, l_err, _slope(taus, g_err), _slope(taus, l_err), np.array(stable))
