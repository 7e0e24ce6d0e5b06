"""The grip the car shows: an online estimate of the road friction factor from the samples.

A car that runs out of grip slides: its lateral acceleration and yaw rate stop following the
steer while the model's linear response (what the vehicle file's tires give on a dry road)
keeps rising with it. A car that runs out of roll stability also stops gaining lateral
acceleration, but its load transfer is then near the lift. So the estimate lowers the
friction factor (the road friction row the predictors take, 1 = the file's tires) only while

- the model's linear demand (through a first-order lag of ``response_time``: the achieved
  response lags the steer in any transient) exceeds the achieved lateral acceleration and
  yaw rate both by ``saturation_ratio`` (a sliding car misses both; a sensor bias would
  miss one),
- the achieved lateral acceleration is at least ``min_lateral_acceleration`` (below it the
  tires are far from their limit and the ratio is noise),
- the estimated |LTR| stays below ``max_ltr`` (above it the plateau may be the lift's),

and this has lasted ``hold_time``; it then takes the most grip the car showed in that
saturation (its achieved lateral acceleration over the model's friction-limited one), plus
``slack``, never more than the factor it had when the saturation began. It raises the
factor at once whenever the car achieves more than the factor allows (evidence of grip; the
conservative direction for a rollover warning) and never above 1 (the file's). Bad samples
(non-finite readings) are skipped and leave the estimate where it is.

The model's references are the steady linear single-track model (its understeer gradient
from the file's tires at the static axle loads) and its friction-limited lateral
acceleration: at a lateral acceleration a_y the quasi-static loads of the four tires (each
axle's share of m a_y h over its track moved outward) give each axle's peak lateral force,
and the axle that saturates first limits the car, C(a_y) = min over the axles of
(D(F_z,outer) + D(F_z,inner)) / (m share); a car whose grip is f times the file's tires' holds at
most f C(a_y), so a plateau at a_y reads f = a_y / C(a_y) (the tires' load sensitivity is
in C; the tire's peak over its load at the static loads alone reads a 0.7 road as about
0.62).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics import params as P
from ..physics.tire import cornering_stiffness, peak_force
from ..vehicle.record import Vehicle

# lateral accelerations of the capacity table [m/s^2]
_AY_GRID = np.linspace(0.0, 20.0, 81)


@dataclass(frozen=True)
class GripReference:
    """The vehicle file's grip references.

    Parameters
    ----------
    wheelbase : float
        Wheelbase L [m].
    understeer_gradient : float
        K of the steady single-track model r = v delta / (L + K v^2) [s^2]:
        (m / L) (b / C_f - a / C_r), C the axles' cornering stiffness, a and b the CG's
        distances to the front and rear axles.
    steering_ratio : float
        Handwheel over road-wheel angle.
    ay_grid : numpy.ndarray
        Lateral accelerations of the capacity table [m/s^2].
    capacity : numpy.ndarray
        C(a_y): the lateral acceleration the first axle to saturate allows (its two tires'
        peak lateral forces at those accelerations' quasi-static loads over its share of the
        mass) [m/s^2].
    """

    wheelbase: float
    understeer_gradient: float
    steering_ratio: float
    ay_grid: np.ndarray
    capacity: np.ndarray

    def grip_shown(self, ay: float) -> float:
        """The friction factor a lateral acceleration needs at least: |a_y| / C(|a_y|).

        Parameters
        ----------
        ay : float
            Lateral acceleration [m/s^2].

        Returns
        -------
        float
        """
        a = abs(ay)
        cap = float(np.interp(a, self.ay_grid, self.capacity))
        return a / cap if cap > 0.0 else 0.0

    @classmethod
    def of(cls, vehicle: Vehicle) -> GripReference:
        """The references of a vehicle.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle file the monitor is told.

        Returns
        -------
        GripReference
        """
        b = vehicle.body
        fl, _, rr, _ = vehicle.static_loads
        c_front = 2.0 * cornering_stiffness(vehicle, fl)
        c_rear = 2.0 * cornering_stiffness(vehicle, rr)
        length = vehicle.wheelbase
        k = b.mass / length * (b.cg_to_rear_axle / c_front - b.cg_to_front_axle / c_rear)
        p = P.pack(vehicle)
        block = P.TIRE_LATERAL
        capacity = np.zeros_like(_AY_GRID)
        for i, ay in enumerate(_AY_GRID):
            limits = []
            # each axle carries its share of m a_y and of the load transfer m a_y h (over its
            # own track); the axle that saturates first limits the car (the front: it plows)
            for load, share, track in (
                (fl, b.cg_to_rear_axle / length, b.track_front),
                (rr, b.cg_to_front_axle / length, b.track_rear),
            ):
                moved = b.mass * ay * b.cg_height * share / track
                outer, inner = load + moved, max(load - moved, 0.0)
                limits.append((peak_force(p, block, outer) + peak_force(p, block, inner)) / (b.mass * share))
            capacity[i] = min(limits)
        return cls(length, float(k), float(vehicle.steering.ratio), _AY_GRID.copy(), capacity)

    def linear_yaw_rate(self, speed: float, handwheel: float) -> float:
        """Steady yaw rate of the linear single-track model [rad/s].

        Parameters
        ----------
        speed : float
            Forward speed [m/s].
        handwheel : float
            Handwheel angle [rad].

        Returns
        -------
        float
        """
        delta = handwheel / self.steering_ratio
        return speed * delta / (self.wheelbase + self.understeer_gradient * speed * speed)


@dataclass(frozen=True)
class GripSettings:
    """Gates and bounds of the grip estimate (``rollover.monitor.grip``).

    Parameters
    ----------
    saturation_ratio : float
        Linear demand over achieved (lateral acceleration and yaw rate) that counts as
        sliding: 1.3, beyond the linear model's error at the limit of a dry road.
    min_lateral_acceleration : float
        Achieved |a_y| below which no saturation is read [m/s^2].
    max_ltr : float
        Estimated |LTR| at or above which no saturation is read (the lift's plateau).
    response_time : float
        Time constant of the first-order lag the linear demand passes through before the
        comparison [s]: the tires' relaxation and the yaw response make the achieved lag the
        steer by about this much in a lane change, which is no loss of grip.
    hold_time : float
        How long the saturation must last before the factor drops [s].
    slack : float
        Added to the grip a plateau shows (a car below its peak slip still has a little more;
        and a little too much grip errs towards the lift, the safe side).
    floor : float
        Lowest factor (ice is about 0.1 to 0.2 of a dry road).
    """

    saturation_ratio: float = 1.3
    min_lateral_acceleration: float = 2.0
    max_ltr: float = 0.8
    response_time: float = 0.3
    hold_time: float = 0.15
    slack: float = 0.03
    floor: float = 0.2


class GripEstimate:
    """The friction factor the car shows, one sample at a time.

    Parameters
    ----------
    reference : GripReference
        The vehicle file's references.
    settings : GripSettings, optional
        Gates and bounds.
    """

    def __init__(self, reference: GripReference, settings: GripSettings | None = None):
        self.reference = reference
        self.settings = settings or GripSettings()
        self.factor = 1.0
        self._since = math.nan  # start of the current saturation [s]
        self._before = 1.0  # the factor when it started
        self._peak = 0.0  # the most grip shown in it
        self._t = math.nan  # the last good sample's time [s]
        self._r_demand = 0.0  # the lagged linear yaw rate [rad/s]

    def step(self, t: float, speed: float, ay: float, yaw_rate: float, handwheel: float, ltr: float) -> float:
        """Take one sample; return the friction factor.

        Parameters
        ----------
        t : float
            Time [s].
        speed : float
            Forward speed [m/s].
        ay : float
            Measured lateral acceleration [m/s^2].
        yaw_rate : float
            Measured yaw rate [rad/s].
        handwheel : float
            Handwheel angle [rad].
        ltr : float
            Estimated load-transfer ratio now.

        Returns
        -------
        float
            The factor in [``floor``, 1].
        """
        s = self.settings
        if not all(math.isfinite(v) for v in (t, speed, ay, yaw_rate, handwheel, ltr)):
            return self.factor  # a bad sample says nothing about the road
        ref = self.reference
        shown = ref.grip_shown(ay)
        if shown > self.factor:  # the car holds more than the factor allows: believe it
            self.factor = min(shown, 1.0)
        # the linear demand through the response lag (a step in the steer is no slide)
        dt = t - self._t if math.isfinite(self._t) else math.inf
        self._t = t
        weight = 1.0 - math.exp(-dt / s.response_time) if dt > 0.0 else 0.0
        self._r_demand += weight * (ref.linear_yaw_rate(speed, handwheel) - self._r_demand)
        r_lin = self._r_demand
        ay_lin = abs(speed * r_lin)
        sliding = (
            abs(ay) >= s.min_lateral_acceleration
            and abs(ltr) < s.max_ltr
            and ay_lin >= s.saturation_ratio * abs(ay)
            and abs(r_lin) >= s.saturation_ratio * abs(yaw_rate)
            and ay * r_lin > 0.0  # sliding the way it is steered
        )
        if not sliding:
            self._since = math.nan
            return self.factor
        if not math.isfinite(self._since):  # a saturation starts
            self._since, self._before, self._peak = t, self.factor, shown
        self._peak = max(self._peak, shown)
        if t - self._since >= s.hold_time:
            # the most the car held while sliding is its grip: past the peak slip its force
            # falls, and that fall is not less road
            self.factor = max(min(self._before, self._peak + s.slack), s.floor)
        return self.factor
