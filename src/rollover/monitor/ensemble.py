"""The prediction ensemble: the nominal prediction, the sigma-point members over what is
unknown, the probabilities of two-wheel lift and of rollover within the horizon, and the fan.

What is unknown, and how it enters (one axis each, symmetric sigma points at +-sqrt(n) sigma
with equal weights, n the number of axes):

- the estimate: roll, roll rate and lateral velocity along the Cholesky columns of their
  EKF covariance (plus the optional floors, 0 by default);
- the vehicle: the CG height (``cg_height_std``), the mass (``mass_std``, the sprung mass
  and roll inertia with it), the roll stiffness (``roll_stiffness_std``, on the anti-roll
  bars as ``rollover.physics.mismatch`` realises it) and, once the road table has a friction row,
  the road friction (``friction_std``).

Each member is predicted under each of the driver model's handwheel continuations
(:mod:`.driver_model`); the probability of lift (of rollover) is the sum over the
continuations of their weight times the share of members that lift (roll over) within the
horizon. The ensemble runs while the nominal peak |LTR| reaches
``MonitorSettings.probability_gate_ltr``; every pair is run when the gate opens and
``sigma_per_update`` pairs a sample after that, so the figures are at most a few samples old.
"""

from __future__ import annotations

import math

import numpy as np

from ..models import full_car as FC
from ..physics import road as road_module
from ..physics.mismatch import MismatchDraw, axle_roll_stiffness
from ..sim.fast_predictor import FastPredictor, PredictionBatch, lean_at
from ..sim.predictor_kernels import PAIR_LIFT, PAIR_TTR
from ..vehicle.record import Vehicle
from .driver_model import CONTINUATIONS, Continuation
from .observer import Observer
from .settings import MonitorSettings

N_STATE_AXES = 3  # roll, roll rate, lateral velocity


def trajectory_side(pred: FastPredictor, t_lift: float) -> float:
    """The sign of a prediction's LTR where it lifts, or at its peak |LTR| if it does not.

    Positive: the left wheels lift (``rollover.monitor.status.side_of``). The LTR at the
    lift row (the kernel's lift test is the tire deflections; the LTR row is that step's);
    without a lift, the row of the peak |LTR| (the side the prediction leans to).

    Parameters
    ----------
    pred : FastPredictor
        The predictor, holding the prediction of its last call.
    t_lift : float
        That prediction's time to two-wheel lift [s] (inf if none).

    Returns
    -------
    float
        +1.0, -1.0, or 0.0 for an empty or level prediction.
    """
    rows = pred.rows
    return lean_at(pred.roll[:rows], pred.ltr[:rows], t_lift, pred.dt)


def with_mass(vehicle: Vehicle, factor: float) -> Vehicle:
    """The vehicle with its mass scaled by ``factor`` (the sprung mass and roll inertia with it).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    factor : float
        Mass factor.

    Returns
    -------
    Vehicle
    """
    b = vehicle.body
    extra = (factor - 1.0) * b.mass
    return vehicle.with_changes(
        body={
            "mass": b.mass + extra,
            "sprung_mass": b.sprung_mass + extra,
            "roll_inertia": b.roll_inertia * (b.sprung_mass + extra) / b.sprung_mass,
        }
    )


def _roll_stiffness(vehicle: Vehicle) -> float:
    return float(sum(axle_roll_stiffness(vehicle)))


def with_roll_stiffness(vehicle: Vehicle, factor: float) -> Vehicle:
    """The vehicle with its total roll stiffness scaled by ``factor`` on the anti-roll bars.

    The factor is limited to what the bars can give: a softer car than the springs alone make
    keeps 10 % of its bars' rate (``rollover.physics.mismatch`` refuses such a draw).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    factor : float
        Roll-stiffness factor (> 0).

    Returns
    -------
    Vehicle
    """
    springs_front, bars_front, springs_rear, bars_rear = axle_roll_stiffness(vehicle)
    bars = (bars_front + bars_rear) / (springs_front + bars_front + springs_rear + bars_rear)
    factor = max(factor, 1.0 - 0.9 * bars)
    if factor == 1.0:
        return vehicle
    return MismatchDraw(roll_stiffness_factor=factor).vehicle(vehicle)


class Ensemble:
    """The predictors at the monitor's CG height and the ensemble's members.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings
        The monitor's settings (horizon, step, method, model, the ensemble's fields).
    cg_height : float
        CG height the predictors take [m].
    """

    def __init__(self, vehicle: Vehicle, settings: MonitorSettings, cg_height: float):
        self.vehicle = vehicle
        self.settings = settings
        s = settings
        self.axes = (
            N_STATE_AXES + 2 + (1 if s.roll_stiffness_std > 0 else 0) + (1 if s.friction_std > 0 else 0)
        )
        self.spread = math.sqrt(self.axes)
        self.n_members = 2 * self.axes
        n_cont = len(CONTINUATIONS)
        self.lifts = np.zeros((self.n_members, n_cont), dtype=bool)
        self.rolls = np.zeros((self.n_members, n_cont), dtype=bool)
        # each pair's lift side (+1 left, -1 right) and time from the sample it ran at [s]
        self.sides = np.zeros((self.n_members, n_cont))
        self.lift_times = np.full((self.n_members, n_cont), math.inf)
        self.weights: dict[int, float] = {}  # the last evaluation's continuation weights
        self.fresh = np.zeros(n_cont, dtype=bool)
        self.next_pair = 0
        self.probability_lift = 0.0
        self.friction = 1.0  # the road friction factor every predictor takes (the grip estimate)
        self.rebuild(cg_height)

    # the old name of the outcome flags (the share of members that roll over, held input)
    @property
    def member_rolls(self) -> np.ndarray:
        """Whether each member rolls over with the handwheel held (last evaluation)."""
        return self.rolls[:, 0]

    def rebuild(
        self,
        cg_height: float,
        cg_height_std: float | None = None,
        mass_factor: float = 1.0,
        roll_stiffness_factor: float = 1.0,
    ) -> None:
        """Build the predictors at a CG height.

        Parameters
        ----------
        cg_height : float
            CG height [m].
        cg_height_std : float, optional
            Standard deviation of the CG height the CG members spread over [m] (the online
            estimate's sigma); default the settings' ``cg_height_std``.
        mass_factor : float
            Mass over the vehicle file's the predictors take (the online estimate's; the
            sprung mass and roll inertia with it, :func:`with_mass`).
        roll_stiffness_factor : float
            Total roll stiffness over the vehicle file's the predictors take (springs and bars
            about the static position, ``rollover.physics.mismatch.axle_roll_stiffness``; the change
            on the anti-roll bars, as ``rollover.physics.mismatch`` realises it, after the mass has
            stiffened the progressive springs).

        Every stiffness a member takes is kept within what the bars can give (at least 10 %
        of their rate left), so no factor makes an invalid vehicle.
        """
        s = self.settings
        args = {
            "horizon": s.horizon,
            "dt": s.dt,
            "method": s.method,
            "model": s.model,
            "rollover_roll": self.vehicle.critical_roll,
            "state_vehicle": self.vehicle,  # the observer's states are on the file's springs
            # the model-structure margin: the caution's lift at |LTR| = 1 - m
            "lift_ltr": 1.0 - s.lift_margin if s.lift_margin > 0 else math.inf,
        }
        base = (
            self.vehicle
            if cg_height == self.vehicle.body.cg_height
            else self.vehicle.with_changes(body={"cg_height": cg_height})
        )
        if mass_factor != 1.0:
            base = with_mass(base, mass_factor)
        if roll_stiffness_factor != 1.0 or mass_factor != 1.0:
            # the total the file's stiffness times the factor, on the mass-loaded springs
            factor = roll_stiffness_factor * _roll_stiffness(self.vehicle) / _roll_stiffness(base)
            base = with_roll_stiffness(base, factor)

        def at(h):
            v = base if h == cg_height else base.with_changes(body={"cg_height": h})
            return FastPredictor(v, **args)

        self.nominal = at(cg_height)
        # the state members run on their own predictor, so that the nominal trajectory
        # stays in ``self.nominal`` after the sample (the fan figure, the evaluation)
        self.members_predictor = at(cg_height)
        d = self.spread * (s.cg_height_std if cg_height_std is None else cg_height_std)
        self.high = at(cg_height + d)
        self.low = at(max(cg_height - d, s.cg_height_estimate.floor(self.vehicle)))
        m = min(self.spread * s.mass_std, 0.9)
        self.heavy = FastPredictor(with_mass(base, 1.0 + m), **args)
        self.light = FastPredictor(with_mass(base, 1.0 - m), **args)
        self.parameter_members = [self.high, self.low, self.heavy, self.light]
        if s.roll_stiffness_std > 0:  # springs and bars as the mismatch draws them (on the bars)
            k = min(self.spread * s.roll_stiffness_std, 0.9)
            for sign in (1.0, -1.0):
                stiff = with_roll_stiffness(base, 1.0 + sign * k)
                self.parameter_members.append(FastPredictor(stiff, **args))
        # each predictor with its friction over the ensemble's factor (the friction members')
        self._friction_scales = [
            (p, 1.0) for p in (self.nominal, self.members_predictor, *self.parameter_members)
        ]
        if s.friction_std > 0:  # the road friction hook (needs rollover.physics.road.ROAD_FRICTION)
            for sign in (1.0, -1.0):
                pred = at(cg_height)
                self._friction_scales.append((pred, max(1.0 + sign * self.spread * s.friction_std, 0.05)))
                self.parameter_members.append(pred)
        self.cg_height = cg_height
        # every (member, continuation) pair of a sample in one compiled call: the state members
        # on predictor 0, the parameter members after it
        self.batch = PredictionBatch(
            [self.members_predictor, *self.parameter_members], self.n_members * len(CONTINUATIONS)
        )
        self.set_friction(self.friction)
        self.fresh[:] = False

    def set_friction(self, factor: float) -> None:
        """Set the road friction factor every predictor takes (the friction members spread
        around it).

        Parameters
        ----------
        factor : float
            Road friction over the vehicle file's tires' (1 = the file's; the grip estimate,
            :mod:`.grip`).
        """
        row = road_module.ROAD_FRICTION
        self.friction = float(factor)
        for pred, scale in self._friction_scales:
            pred.road[row, :] = max(scale * self.friction, 0.05)

    def members(self, obs: Observer, x_full: np.ndarray) -> list[tuple[FastPredictor, np.ndarray]]:
        """The sigma points, each with the predictor to run it on.

        Parameters
        ----------
        obs : Observer
            The observer (its roll covariance).
        x_full : numpy.ndarray
            The estimate as full-car states.

        Returns
        -------
        list of (FastPredictor, numpy.ndarray)
        """
        offsets = self._state_offsets(obs, x_full)
        predictors = self.batch.predictors
        return [
            (predictors[i], x) for i, x in (self._member(m, x_full, offsets) for m in range(self.n_members))
        ]

    def _state_offsets(self, obs: Observer, x_full: np.ndarray) -> np.ndarray:
        """The state members' offsets: row j for the +j / -j pair, columns roll, roll rate,
        and the road-frame velocities (the lateral velocity's column in road axes)."""
        s = self.settings
        cov = obs.roll_covariance()
        floors = (s.roll_std_floor, s.roll_rate_std_floor, s.lateral_velocity_std_floor)
        for i, f in enumerate(floors):
            cov[i, i] += f * f
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            chol = np.diag(np.sqrt(np.maximum(np.diag(cov), 0.0)))
        rel_yaw = x_full[FC.YAW] - x_full[FC.ROAD_YAW]
        across = (-math.sin(rel_yaw), math.cos(rel_yaw))  # the heading frame's y in road axes
        k = self.spread
        offsets = np.empty((N_STATE_AXES, 4))
        for j in range(N_STATE_AXES):
            offsets[j] = (
                k * chol[0, j],
                k * chol[1, j],
                k * chol[2, j] * across[0],
                k * chol[2, j] * across[1],
            )
        return offsets

    def _member(self, m: int, x_full: np.ndarray, offsets: np.ndarray | None) -> tuple[int, np.ndarray]:
        """Member ``m`` as (its predictor's index in ``batch``, its state): the state sigma
        points first (+ then - along each axis) on predictor 0, then the parameter members on
        the estimate itself."""
        n_state = 2 * N_STATE_AXES
        if m >= n_state:
            return 1 + m - n_state, x_full
        j, sign = divmod(m, 2)
        d = offsets[j]
        x = x_full.copy()
        if sign == 0:
            x[FC.ROLL] += d[0]
            x[FC.ROLL_RATE] += d[1]
            x[FC.VX_ROAD] += d[2]
            x[FC.VY_ROAD] += d[3]
        else:
            x[FC.ROLL] += -d[0]
            x[FC.ROLL_RATE] += -d[1]
            x[FC.VX_ROAD] += -d[2]
            x[FC.VY_ROAD] += -d[3]
        return 0, x

    def probability(
        self,
        obs: Observer,
        x_full: np.ndarray,
        inputs: tuple,
        peak_ltr: float,
        continuations: list[Continuation] | None = None,
    ) -> float:
        """Probability of rollover within the horizon (0 while the gate is shut).

        The probability of two-wheel lift within the horizon is left in
        ``self.probability_lift``.

        Parameters
        ----------
        obs : Observer
            The observer.
        x_full : numpy.ndarray
            The estimate as full-car states.
        inputs : tuple
            The predictor's driver inputs (handwheel, bank, handwheel rate, extrapolation).
        peak_ltr : float
            Peak |LTR| of the nominal prediction (the largest over the continuations).
        continuations : list of Continuation, optional
            The driver model's continuations; the held handwheel (``inputs``) alone by default.

        Returns
        -------
        float
        """
        s = self.settings
        if peak_ltr < s.probability_gate_ltr:
            self.fresh[:] = False
            self.lifts[:] = False
            self.rolls[:] = False
            self.lift_times[:] = math.inf
            self.weights = {}
            self.probability_lift = 0.0
            return 0.0
        if continuations is None:
            continuations = [Continuation("hold", 1.0, (0.0,), (inputs[0],))]
        active = [CONTINUATIONS.index(c.name) for c in continuations]
        pairs = []
        stale = []
        for c in active:
            if not self.fresh[c]:  # the gate just opened, or a continuation just appeared
                pairs.extend((m, c) for m in range(self.n_members))
                self.fresh[c] = True
            else:
                stale.extend((m, c) for m in range(self.n_members))
        if stale:
            n = len(stale)
            start = self.next_pair % n
            pairs.extend(stale[(start + k) % n] for k in range(min(s.sigma_per_update, n)))
            self.next_pair = (start + s.sigma_per_update) % n
        for c in set(range(len(CONTINUATIONS))) - set(active):
            self.fresh[c] = False
        by_index = dict(zip(active, continuations, strict=True))
        # only the members this sample runs are built (the Cholesky factor once, if a state
        # member is among them)
        n_state = 2 * N_STATE_AXES
        offsets = self._state_offsets(obs, x_full) if any(m < n_state for m, _ in pairs) else None
        batch = self.batch
        batch.clear()
        handwheel, bank, handwheel_rate, rate_time = inputs
        for m, c in pairs:
            index, x = self._member(m, x_full, offsets)
            cont = by_index[c]
            if cont.name == "hold":
                batch.add_hold(index, x, handwheel, handwheel_rate, rate_time)
            else:
                batch.add_profile(index, x, cont.times, cont.angles)
        results = batch.run(bank)
        for k, (m, c) in enumerate(pairs):
            lift = float(results[k, PAIR_LIFT])
            self.lifts[m, c] = math.isfinite(lift)
            self.rolls[m, c] = math.isfinite(results[k, PAIR_TTR])
            self.lift_times[m, c] = lift
            # only a lifting pair votes on the side (lift_side): skip the others' search
            self.sides[m, c] = batch.side(k) if math.isfinite(lift) else 0.0
        self.weights = {c: cont.weight for c, cont in by_index.items()}
        n = self.n_members  # the shares as np.mean would give them, without its overhead
        p_lift = sum(cont.weight * (np.count_nonzero(self.lifts[:, c]) / n) for c, cont in by_index.items())
        p_roll = sum(cont.weight * (np.count_nonzero(self.rolls[:, c]) / n) for c, cont in by_index.items())
        self.probability_lift = float(min(max(p_lift, 0.0), 1.0))
        return float(min(max(p_roll, 0.0), 1.0))

    def lift_side(self) -> float:
        """The weighted vote of the lifting pairs on the lift side (last evaluation).

        Each (member, continuation) pair that lifts votes its side (+1 left, -1 right) with
        its share of the probability of lift (the continuation's weight over the members).

        Returns
        -------
        float
            In [-1, 1]: positive for the left side, 0 when no pair lifts.
        """
        vote = 0.0
        for c, weight in self.weights.items():
            vote += weight * float(np.mean(self.lifts[:, c] * self.sides[:, c]))
        return vote

    def earliest_lift(self) -> float:
        """The earliest time to lift over the lifting pairs of the last evaluation [s].

        Each pair's time is from the sample it last ran at (at most a few samples old).

        Returns
        -------
        float
            inf when no pair lifts.
        """
        active = list(self.weights)
        if not active:
            return math.inf
        return float(np.min(self.lift_times[:, active]))

    def fan(self, t: float, obs: Observer, x_full: np.ndarray, inputs: tuple) -> dict:
        """Every member's predicted roll, and the nominal's (for the fan figure).

        Parameters
        ----------
        t : float
            Time of the sample [s].
        obs : Observer
            The observer.
        x_full : numpy.ndarray
            The estimate as full-car states.
        inputs : tuple
            The predictor's driver inputs.

        Returns
        -------
        dict
            ``t0``, ``nominal`` (t, roll) and ``members`` (a list of (t, roll)).
        """
        nominal = self.nominal  # holds this sample's nominal prediction
        fan = {
            "t0": float(t),
            "nominal": (nominal.t.copy(), nominal.roll[: nominal.rows].copy()),
            "members": [],
        }
        for pred, x in self.members(obs, x_full):
            pred.predict(x, *inputs)
            fan["members"].append((pred.t.copy(), pred.roll[: pred.rows].copy()))
        return fan
