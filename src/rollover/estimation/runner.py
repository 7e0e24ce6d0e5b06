"""Run an observer over a whole log (the ``rollover estimate`` command).

The observers by name (:data:`OBSERVER_BUILDERS`, :func:`make_observer`), run over a log at once
(:func:`estimate`) or chunk by chunk (:func:`estimate_stream`; :func:`estimate_to_file` writes the
estimates and tallies the roll error against a truth column, :class:`RollErrorTally`). The roll
sources of the CG-height regression are in :mod:`rollover.estimation.roll_sources`, the
regression over a log in :mod:`rollover.estimation.roll_regression`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..models.roll_plane import RollPlaneParams
from ..registries import Registry
from ..vehicle.record import Vehicle
from . import signals as S
from .complementary import DynamicObserver, GyroIntegrator, KinematicObserver


class EstimationError(RolloverError, ValueError):
    """The log lacks what the observer needs, or no observer has the name asked for."""


def _kinematic(vehicle: Vehicle, **options):
    return KinematicObserver(**options)


def _dynamic(vehicle: Vehicle, **options):
    return DynamicObserver(RollPlaneParams.from_vehicle(vehicle), **options)


def _integrator(vehicle: Vehicle, **options):
    return GyroIntegrator(**options)


def _model_based(name: str) -> Callable[..., object]:
    def build(vehicle: Vehicle, **options):
        from .model_observers import make_model_observer  # the filters load on first use

        return make_model_observer(name, vehicle, **options)

    return build


OBSERVER_BUILDERS: Registry[Callable[..., object]] = Registry("observer", EstimationError)
"""The observers of ``rollover estimate`` by name: ``build(vehicle, **options) -> observer``."""
OBSERVER_BUILDERS.register("kinematic", _kinematic)
OBSERVER_BUILDERS.register("dynamic", _dynamic)
OBSERVER_BUILDERS.register("integrator", _integrator)
for _name in ("ekf", "iekf", "ukf", "ekf-full", "thesis"):
    OBSERVER_BUILDERS.register(_name, _model_based(_name))
del _name
OBSERVERS = OBSERVER_BUILDERS.names()  # the built-in observers


NEEDS = {
    "kinematic": ("meas_roll_rate", "meas_tilt"),
    "dynamic": ("meas_roll_rate", "meas_ay"),
    "integrator": ("meas_roll_rate",),
    "ekf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "ukf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "iekf": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "ekf-full": ("meas_vx", "meas_ay", "meas_roll_rate", "meas_handwheel"),
    "thesis": (
        "meas_vx",
        "meas_ay",
        "meas_susp_fl",
        "meas_susp_fr",
        "meas_susp_rr",
        "meas_susp_rl",
        "meas_handwheel",
    ),
}


def make_observer(name: str, vehicle: Vehicle, **options):
    """Build a named observer for a vehicle.

    Parameters
    ----------
    name : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle (model parameters of the model-based observers).
    **options
        Passed to the observer's constructor.

    Returns
    -------
    object
        An observer with ``step(t, z, bank)``, ``roll`` and ``roll_rate``.
    """
    return OBSERVER_BUILDERS[name](vehicle, **options)


def _bank_series(log: pd.DataFrame, bank: float | None) -> np.ndarray:
    if bank is not None:
        return np.full(len(log), float(bank))
    if "road_bank" in log.columns:
        return log["road_bank"].fillna(0.0).to_numpy(dtype=float)
    return np.zeros(len(log))


def _check_needs(columns, observer: str) -> None:
    if observer not in OBSERVER_BUILDERS:
        raise OBSERVER_BUILDERS.unknown(observer)
    missing = [c for c in NEEDS.get(observer, ()) if c not in columns]
    if missing:
        raise EstimationError(f"observer {observer!r} needs column(s) {', '.join(missing)} in the log")


def _run_chunk(obs, observer: str, log: pd.DataFrame, bank: float | None, last: dict) -> pd.DataFrame:
    """Step ``obs`` over the rows of ``log``; ``last`` carries held values across chunks."""
    z_all = S.measurement_matrix(log)
    banks = _bank_series(log, bank)
    grades = log["road_grade"].fillna(0.0).to_numpy(dtype=float) if "road_grade" in log.columns else None
    with_grade = grades is not None and observer in ("ekf", "iekf", "ukf", "ekf-full", "thesis")
    t = log["t"].to_numpy(dtype=float)
    n = len(t)
    roll = np.empty(n)
    rate = np.empty(n)
    ay = np.empty(n)
    bias = np.empty(n)
    for k in range(n):
        if with_grade:
            obs.step(t[k], z_all[k], banks[k], grades[k])
        else:
            obs.step(t[k], z_all[k], banks[k])
        roll[k] = obs.roll
        rate[k] = obs.roll_rate
        ay[k] = getattr(obs, "lateral_acceleration", z_all[k, S.AY])
        bias[k] = getattr(obs, "gyro_bias", 0.0)
    out = pd.DataFrame(
        {
            "t": t,
            "roll": roll,
            "roll_rate": rate,
            "ay": ay,
            "yaw_rate": z_all[:, S.YAW_RATE],
            "vx": z_all[:, S.VX],
            "gyro_bias": bias,
        }
    )
    # a sensor gap leaves the measured columns NaN: hold the last value and flag it
    for col in ("ay", "yaw_rate", "vx"):
        missing_rows = out[col].isna()
        out[f"{col}_held"] = missing_rows
        out[col] = out[col].ffill().fillna(last.get(col, 0.0))
        last[col] = float(out[col].iloc[-1])
    return out


def estimate(
    log: pd.DataFrame, observer: str, vehicle: Vehicle, bank: float | None = None, **options
) -> pd.DataFrame:
    """Run an observer over a normalised log.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log with ``t`` and ``meas_*`` columns.
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    bank : float, optional
        Known constant road bank [rad]; else the log's ``road_bank`` column, else 0.
    **options
        Observer options.

    Returns
    -------
    pandas.DataFrame
        ``t, roll, roll_rate, ay, yaw_rate, vx`` (SI), ``gyro_bias`` where estimated, and
        ``<column>_held`` flags where a missing sample was held.
    """
    _check_needs(log.columns, observer)
    return _run_chunk(make_observer(observer, vehicle, **options), observer, log, bank, {})


def estimate_stream(chunks, observer: str, vehicle: Vehicle, bank: float | None = None, **options):
    """Run an observer over a log that arrives in chunks (bounded memory).

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised chunks in time order (``rollover.io.logs.iter_log``).
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    bank : float, optional
        Known constant road bank [rad].
    **options
        Observer options.

    Yields
    ------
    pandas.DataFrame
        The estimates of each chunk, as :func:`estimate` returns them.
    """
    obs = None
    last: dict = {}
    for chunk in chunks:
        if obs is None:
            _check_needs(chunk.columns, observer)
            obs = make_observer(observer, vehicle, **options)
        yield _run_chunk(obs, observer, chunk, bank, last)


class RollErrorTally:
    """Running RMS and peak of the roll estimate's error against a log's truth column.

    Chunks add up: the figures over a chunked log equal those over the whole log.
    """

    def __init__(self) -> None:
        self.samples = 0
        self.squared = 0.0
        self.peak = 0.0

    def add(self, estimate_roll: np.ndarray, truth_roll: np.ndarray) -> None:
        """Count a chunk's samples where both estimate and truth are finite.

        Parameters
        ----------
        estimate_roll : numpy.ndarray
            Estimated roll [rad].
        truth_roll : numpy.ndarray
            True roll [rad], the same samples.
        """
        err = np.asarray(estimate_roll, dtype=float) - np.asarray(truth_roll, dtype=float)
        good = np.isfinite(err)
        self.squared += float(np.sum(err[good] ** 2))
        self.peak = max(self.peak, float(np.max(np.abs(err[good]), initial=0.0)))
        self.samples += int(good.sum())

    def summary(self) -> dict:
        """RMS and peak error [deg]; empty when no sample had a truth.

        Returns
        -------
        dict
            ``rms_roll_error_deg`` and ``peak_roll_error_deg``.
        """
        if not self.samples:
            return {}
        return {
            "rms_roll_error_deg": math.degrees(math.sqrt(self.squared / self.samples)),
            "peak_roll_error_deg": math.degrees(self.peak),
        }


def estimate_to_file(
    chunks, observer: str, vehicle: Vehicle, out, bank: float | None = None, progress=None, **options
) -> dict:
    """Run an observer over a chunked log, write the estimates and summarise the roll error.

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised chunks in time order (``rollover.io.logs.iter_log``).
    observer : str
        A registered observer (``OBSERVER_BUILDERS``).
    vehicle : Vehicle
        The vehicle.
    out : str or Path
        Estimates file (``.csv`` or ``.parquet``), written chunk by chunk.
    bank : float, optional
        Known constant road bank [rad].
    progress : callable, optional
        Called with the number of samples done after each chunk.
    **options
        Observer options.

    Returns
    -------
    dict
        ``observer``, ``samples``, ``out`` and, when the log has a ``roll`` column, the RMS
        and peak roll error [deg] against it.
    """
    from ..io.tables import TableWriter

    truth: list = []

    def keep_truth(stream):
        for chunk in stream:
            truth.append(chunk["roll"].to_numpy() if "roll" in chunk.columns else None)
            yield chunk

    tally = RollErrorTally()
    rows = 0
    with TableWriter(out) as writer:
        for est in estimate_stream(keep_truth(chunks), observer, vehicle, bank=bank, **options):
            writer.write(est)
            rows += len(est)
            ref = truth.pop(0)
            if ref is not None:
                tally.add(est["roll"].to_numpy(), ref)
            if progress is not None:
                progress(rows)
    return {"observer": observer, "samples": rows, "out": str(out), **tally.summary()}
