"""The lead-in (``Battery.lead_in``): ordinary driving before a run whose log the monitor's
estimators take in, handing their CG-height estimate to the run's monitor."""

from __future__ import annotations

import hashlib

from ..estimation import signals as S
from ..monitor import SENSOR_SETS, CgHeightPrior, MonitorSettings, RolloverMonitor, not_fitted
from ..monitor.inputs import log_inputs
from ..physics.mismatch import MismatchDraw
from ..physics.mismatch import draw as mismatch_draw
from ..physics.road import Road
from ..physics.sensors import with_measurements
from ..sim.simulate import simulate
from .battery import Battery
from .normal_driving import LEAD_IN_SPEED, lead_in, stop_and_go
from .plan import RunSpec, _vehicle

_LEAD_IN_CACHE: dict[str, CgHeightPrior] = {}


def lead_in_seed(seed: int) -> int:
    """The sensor-noise seed of a run's lead-in drive: fixed by the run's seed, apart from it.

    Parameters
    ----------
    seed : int
        The run's seed.

    Returns
    -------
    int
    """
    return int.from_bytes(hashlib.sha1(f"lead-in {seed}".encode()).digest()[:4], "little")


def lead_in_prior(spec: RunSpec, battery: Battery) -> CgHeightPrior:
    """The CG-height estimate a run's monitor starts from after the battery's lead-in drive.

    The run's truth (the nominal vehicle, or the one drawn from the run's seed, with its road
    friction and IMU mounting) drives ``battery.lead_in_s`` of ordinary driving on a flat road
    (:func:`rollover.evaluation.normal_driving.lead_in`, steered for the nominal vehicle); the sensors
    read it with the seed :func:`lead_in_seed` (the run's own log keeps its seed); a monitor on
    the nominal vehicle with the battery's settings and online CG height takes the log into its
    estimators (:meth:`rollover.monitor.RolloverMonitor.observe`) and hands its estimate on.
    The lead-in depends on the vehicle, the seed and the mismatch only, so runs that share
    them share it (computed once a process).

    Parameters
    ----------
    spec : RunSpec
        The run.
    battery : Battery
        Lead-in length, mismatch ranges, sensor set and monitor settings.

    Returns
    -------
    CgHeightPrior
    """
    settings = MonitorSettings.from_dict({**battery.monitor, "record": 0, "cg_height_online": True})
    key = repr(
        (spec.vehicle, spec.seed, spec.mismatched, battery.lead_in, battery.lead_in_s)
        + (battery.mismatch_spec, battery.sensor_set, settings)
    )
    if key in _LEAD_IN_CACHE:
        return _LEAD_IN_CACHE[key]
    nominal = _vehicle(spec.vehicle)
    draw = mismatch_draw(nominal, battery.mismatch_spec, spec.seed) if spec.mismatched else MismatchDraw()
    man = lead_in(nominal, battery.lead_in_s)
    road = Road.constant(bank=0.0, friction=draw.friction)
    res = simulate(
        draw.vehicle(nominal), man, LEAD_IN_SPEED, road, duration=battery.lead_in_s, record_interval=0.01
    )
    log = with_measurements(
        res.table, seed=lead_in_seed(spec.seed), mounting=None if draw.is_nominal else draw.mounting()
    )
    log = log.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
    logs = [log]
    if battery.lead_in == "speed-change":
        # then straight: slow down and speed up again (the pitch the CG estimate learns from)
        man = stop_and_go(nominal)
        res = simulate(
            draw.vehicle(nominal), man, LEAD_IN_SPEED, road, duration=man.duration, record_interval=0.01
        )
        more = with_measurements(
            res.table, seed=lead_in_seed(spec.seed) + 1, mounting=None if draw.is_nominal else draw.mounting()
        )
        more = more.drop(columns=[f"meas_{c}" for c in not_fitted(SENSOR_SETS[battery.sensor_set])])
        more["t"] = more["t"] + float(log["t"].iloc[-1]) + 0.01
        logs.append(more)
    mon = RolloverMonitor(nominal, settings)
    for part in logs:
        t = part["t"].to_numpy()
        z_all = S.measurement_matrix(part)
        for k, inputs in zip(range(len(t)), log_inputs(part), strict=True):
            mon.observe(float(t[k]), z_all[k], inputs)
    prior = mon.cg_height_prior
    _LEAD_IN_CACHE[key] = prior
    return prior
