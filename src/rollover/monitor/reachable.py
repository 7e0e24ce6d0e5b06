"""A reachable-set bound on the two-wheel lift, for ``caution`` only.

The earliest two-wheel lift that any admissible steering within the next ``horizon`` could
cause, from the current estimate: |handwheel| <= the angle bound, |rate| <= the rate bound.
The bound is searched over a bang-bang family, which holds the extremes of a bounded-rate
input: steer to +-bound at the largest rate, hold, and reverse to -+bound at the largest
rate at one of ``switch_times`` (or never), plus holding the wheel where it is (so the bound
is never later than the held-input prediction's lift).

The bounds (``MonitorSettings.reachable``):

- angle: the largest |handwheel| seen in the run (``angle = "seen"``, what this driver has
  shown they reach) or a fixed angle, never above the steering's ``angle_limit``;
- rate: ``rate`` (720 deg/s, the NHTSA steering robot's rate, above what drivers reach in
  emergency steering), or the largest rate seen if that is higher.

The family has ``2 * (len(switch_times) + 1)`` members; ``per_update`` of them are refreshed a
sample (each result kept with its age), and only while the nominal prediction's peak |LTR|
reaches ``gate_ltr``, so the cost stays a few predictions a sample.
"""

from __future__ import annotations

import math

import numpy as np

from ..sim.fast_predictor import FastPredictor, PredictionBatch
from ..sim.predictor_kernels import PAIR_LIFT
from .nested_settings import ReachableSettings


def bang_bang(angle: float, bound: float, rate: float, sign: float, switch: float) -> tuple[tuple, tuple]:
    """A bang-bang handwheel profile: to ``sign * bound`` at ``rate``, reversing at ``switch``.

    Parameters
    ----------
    angle : float
        Handwheel angle now [rad].
    bound : float
        Angle bound [rad].
    rate : float
        Rate bound [rad/s].
    sign : float
        Direction of the first steer (+1 or -1).
    switch : float
        Time of the reversal [s]; inf: never.

    Returns
    -------
    (tuple, tuple)
        Breakpoint times [s] and angles [rad].
    """
    first = sign * bound
    t1 = abs(first - angle) / rate
    if not math.isfinite(switch):
        return ((0.0, t1), (angle, first)) if t1 > 0.0 else ((0.0,), (angle,))
    eps = 1e-9
    if switch < t1 - eps:  # reverses before reaching the bound
        at_switch = angle + (first - angle) * switch / t1
        times, angles = [0.0], [angle]
        if switch > eps:
            times.append(switch)
            angles.append(at_switch)
    else:
        at_switch = first
        times, angles = [0.0], [angle]
        if t1 > eps:
            times.append(t1)
            angles.append(first)
        if switch > times[-1] + eps:  # holds the bound until the switch
            times.append(switch)
            angles.append(first)
    back = abs(-first - at_switch) / rate
    if back > eps:
        times.append(times[-1] + back)
        angles.append(-first)
    return tuple(times), tuple(angles)


class ReachableSet:
    """The reachable-set bound on the time to two-wheel lift.

    Parameters
    ----------
    settings : ReachableSettings
        Bounds, family and rate.
    """

    def __init__(self, settings: ReachableSettings):
        self.settings = settings
        self.family = [(sign, sw) for sign in (1.0, -1.0) for sw in (math.inf, *settings.switch_times)]
        n = len(self.family)
        self.lift_at = np.full(n, math.inf)  # absolute predicted lift time of each member [s]
        self.fresh = False
        self.next = 0
        self.time_to_lift = math.inf
        self._own: PredictionBatch | None = None

    def bounds(self, peak_angle: float, peak_rate: float) -> tuple[float, float]:
        """The admissible angle and rate bounds.

        Parameters
        ----------
        peak_angle : float
            Largest |handwheel| seen [rad].
        peak_rate : float
            Largest |handwheel rate| seen [rad/s].

        Returns
        -------
        (float, float)
            Angle [rad] and rate [rad/s] bounds.
        """
        s = self.settings
        angle = peak_angle if s.angle == "seen" else float(s.angle)
        return min(angle, s.angle_limit), max(s.rate, peak_rate)

    def _batch(self, predictor: FastPredictor | PredictionBatch) -> PredictionBatch:
        """A batch to run the family on: the ensemble's (its predictor 0), or one of our own
        around a lone predictor (kept while the predictor is the same)."""
        if isinstance(predictor, PredictionBatch):
            return predictor
        if self._own is None or self._own.predictors[0] is not predictor:
            self._own = PredictionBatch([predictor], len(self.family))
        return self._own

    def step(
        self,
        t: float,
        predictor: FastPredictor | PredictionBatch,
        x_full: np.ndarray,
        angle: float,
        bank: float,
        peak_angle: float,
        peak_rate: float,
        nominal_lift: float,
        nominal_peak_ltr: float,
    ) -> float:
        """Refresh some of the family and return the bound on the time to lift [s].

        Parameters
        ----------
        t : float
            Time [s].
        predictor : FastPredictor or PredictionBatch
            A predictor to run the family on, or a batch whose predictor 0 it is (the
            ensemble's: the family's members then run in one compiled call).
        x_full : numpy.ndarray
            The estimate as full-car states.
        angle : float
            Handwheel angle now [rad].
        bank : float
            Road bank [rad].
        peak_angle, peak_rate : float
            Largest |handwheel| [rad] and |rate| [rad/s] seen.
        nominal_lift : float
            The held-input prediction's time to lift [s].
        nominal_peak_ltr : float
            The held-input prediction's peak |LTR| (the gate).

        Returns
        -------
        float
            Earliest time to two-wheel lift [s] over the family and holding; inf if none
            within the horizon.
        """
        s = self.settings
        if nominal_peak_ltr < s.gate_ltr:
            self.fresh = False
            self.lift_at[:] = math.inf
            self.time_to_lift = nominal_lift
            return self.time_to_lift
        bound, rate = self.bounds(max(peak_angle, abs(angle)), peak_rate)
        n = len(self.family)
        if not self.fresh:
            todo = range(n)
            self.fresh = True
        else:
            todo = [(self.next + k) % n for k in range(min(s.per_update, n))]
            self.next = (self.next + s.per_update) % n
        batch = self._batch(predictor)
        batch.clear()
        for i in todo:
            sign, sw = self.family[i]
            times, angles = bang_bang(angle, bound, rate, sign, sw)
            batch.add_profile(0, x_full, times, angles, horizon=s.horizon, stop_at_lift=True)
        results = batch.run(bank)  # the family's members in one compiled call
        for k, i in enumerate(todo):
            self.lift_at[i] = t + float(results[k, PAIR_LIFT])
        earliest = float(np.min(self.lift_at)) - t
        earliest = max(earliest, 0.0) if math.isfinite(earliest) else math.inf
        self.time_to_lift = min(earliest, nominal_lift)
        return self.time_to_lift
