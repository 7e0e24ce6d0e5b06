"""What the driver may do next: handwheel continuations weighted by a small driver model.

The held handwheel (the thesis's predictor) cannot see a fishhook's countersteer. Besides
holding, the driver may *return to centre* or *reverse*: steer to the other side at the rate
they are using, up to the largest angle seen. :class:`DriverModel` follows the handwheel
signal online and weights the three continuations by two features of it:

- the *last large steer*: an episode of handwheel rate above ``fast_rate`` that moved the
  wheel by more than ``large_steer``; its peak rate is "the rate the driver is using";
- the *time since that steer ended*, ``s``.

A driver who has just slammed the wheel to a large angle and holds it is likely to reverse
(an evasive steer, the fishhook); one holding a steady angle for seconds is cornering. So

    w_reverse = reverse_weight * exp(-s / memory),
    w_centre = centre_weight * exp(-s / memory),
    w_hold = 1 - w_reverse - w_centre,

and with no large steer yet, holding has weight 1. The reversal starts ``reversal_dwell``
after the steer ended (at once when that has passed): drivers dwell a moment at the angle
before they countersteer (the NHTSA fishhook dwells until the roll rate peaks, 0.2-0.5 s).
A continuation whose profile stays within ``same_angle`` of holding is merged into holding
(no prediction to run while driving straight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .nested_settings import DriverModelSettings

HOLD, CENTRE, REVERSE = 0, 1, 2
CONTINUATIONS = ("hold", "centre", "reverse")


@dataclass(frozen=True)
class Continuation:
    """One plausible handwheel continuation and its weight.

    Attributes
    ----------
    name : str
        ``hold``, ``centre`` or ``reverse``.
    weight : float
        Probability the driver model gives it.
    times : tuple of float
        Breakpoint times from now [s] (the first 0).
    angles : tuple of float
        Handwheel angles at those times [rad]; the last is held.
    """

    name: str
    weight: float
    times: tuple
    angles: tuple


class DriverModel:
    """The handwheel features and the continuations' weights, updated a sample.

    Parameters
    ----------
    settings : DriverModelSettings
        The model's constants.
    """

    def __init__(self, settings: DriverModelSettings):
        self.settings = settings
        self.peak_angle = 0.0  # largest |handwheel| seen [rad]
        self.peak_rate = 0.0  # largest |rate| seen [rad/s]
        self.steer_rate = 0.0  # peak |rate| of the last large steer [rad/s]
        self.steer_end: float | None = None  # when the last large steer ended [s]
        self._episode_start: float | None = None  # handwheel angle when a fast episode began
        self._episode_rate = 0.0
        self._fast = False

    def step(self, t: float, angle: float, rate: float) -> None:
        """Take one sample of the handwheel.

        Parameters
        ----------
        t : float
            Time [s].
        angle : float
            Handwheel angle [rad].
        rate : float
            Low-passed handwheel rate [rad/s].
        """
        s = self.settings
        self.peak_angle = max(self.peak_angle, abs(angle))
        self.peak_rate = max(self.peak_rate, abs(rate))
        fast = abs(rate) >= s.fast_rate
        if fast and not self._fast:
            self._episode_start = angle
            self._episode_rate = 0.0
        if fast:
            self._episode_rate = max(self._episode_rate, abs(rate))
            if self._episode_start is not None and abs(angle - self._episode_start) >= s.large_steer:
                # a large steer under way: it "ends" at its last fast sample
                self.steer_rate = self._episode_rate
                self.steer_end = t
        self._fast = fast

    def weights(self, t: float) -> tuple[float, float, float]:
        """The weights of hold, return to centre and reversal at ``t``.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        (float, float, float)
        """
        s = self.settings
        if self.steer_end is None:
            return 1.0, 0.0, 0.0
        decay = math.exp(-max(t - self.steer_end, 0.0) / s.memory)
        centre = s.centre_weight * decay
        reverse = s.reverse_weight * decay
        return 1.0 - centre - reverse, centre, reverse

    def continuations(self, t: float, angle: float) -> list[Continuation]:
        """The continuations with weight at least ``min_weight``, hold first.

        Parameters
        ----------
        t : float
            Time [s].
        angle : float
            Handwheel angle now [rad].

        Returns
        -------
        list of Continuation
            Their weights sum to 1 (merged ones go to holding).
        """
        s = self.settings
        w_hold, w_centre, w_reverse = self.weights(t)
        rate = max(self.steer_rate, s.min_rate)
        out = []
        if w_centre >= s.min_weight and abs(angle) > s.same_angle:
            out.append(Continuation("centre", w_centre, (0.0, abs(angle) / rate), (angle, 0.0)))
        else:
            w_hold += w_centre
        side = 1.0 if angle >= 0.0 else -1.0
        target = -side * self.peak_angle
        if w_reverse >= s.min_weight and abs(target - angle) > s.same_angle:
            dwell = 0.0 if self.steer_end is None else max(self.steer_end + s.reversal_dwell - t, 0.0)
            ramp = abs(target - angle) / rate
            if dwell > 0.0:
                times, angles = (0.0, dwell, dwell + ramp), (angle, angle, target)
            else:
                times, angles = (0.0, ramp), (angle, target)
            out.append(Continuation("reverse", w_reverse, times, angles))
        else:
            w_hold += w_reverse
        return [Continuation("hold", w_hold, (0.0,), (angle,)), *out]
