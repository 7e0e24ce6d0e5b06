"""The streaming monitor's predictor: the full car integrated by one compiled kernel.

:class:`FastPredictor` integrates the full-car model (or the integrated yaw-roll model) from
the observer's estimate, allocation-free, and returns the times to rollover and to two-wheel
lift and the peak LTR; :class:`PredictionBatch` runs the predictions of several predictors
(an ensemble's members) in one compiled call, bit for bit the single calls. :func:`lean_at`
reads the side a prediction lifts.
"""

from __future__ import annotations

import math

import numpy as np
from numba.typed import List

from ..errors import InputError
from ..integration.records import model_options, rhs_arguments
from ..integration.solvers import HEUN, KUTTA3, RK4
from ..maneuvers.record import Maneuver
from ..models import full_car as FC
from ..physics import params as P
from ..physics.road import ROAD_BANK, Road
from ..vehicle.record import Vehicle
from .handwheel_tables import FAR, N_STEER_BREAKS, hold_table, profile_table
from .predictor_kernels import PAIR_LIFT, PAIR_ROWS, predict_kernel, predict_pairs

PREDICTOR_METHODS = {"heun": HEUN, "kutta3": KUTTA3, "rk4": RK4}


class FastPredictor:
    """Allocation-light predictor for the streaming monitor.

    The full-car model (``model="full"``, our improvement: thesis 6.2's yaw-roll-pitch
    dynamics) or the integrated yaw-roll model (``model="yaw-roll"``, the thesis's
    predictor of 4.5) integrated by one compiled kernel from a full-car state with the
    handwheel held and the wheels coasting, on a road of constant bank.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (with the online CG height when there is one).
    horizon : float
        Prediction horizon [s].
    dt : float
        Step [s].
    method : {"heun", "kutta3", "rk4"}
        Explicit Runge-Kutta method.
    model : {"full", "yaw-roll"}
        Predictor model.
    rollover_roll : float, optional
        Rollover angle [rad]; the static tip angle by default.
    free_rolling : bool
        Hold the wheels at free rolling (quasi-static wheel spin, exact for coasting): the
        wheel-spin mode, several hundred 1/s under load, would otherwise need steps of a
        few ms.
    state_vehicle : Vehicle, optional
        The vehicle whose static spring compressions the states handed to the predictor are
        measured on (the observer's, the vehicle file's); each corner's spring state is moved
        by the difference of the two static compressions, so that a member of another mass
        starts from the same deflections, not from springs pushed off its own static state.
        None: the predictor's own vehicle.
    lift_ltr : float
        |LTR| at which the prediction counts as lifting, besides both tires of a side leaving
        the road: 1 - the model-structure margin (``MonitorSettings.lift_margin``); inf (the
        default) counts the tires alone.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        horizon: float = 2.0,
        dt: float = 0.01,
        method: str = "heun",
        model: str = "full",
        rollover_roll: float | None = None,
        free_rolling: bool = True,
        state_vehicle: Vehicle | None = None,
        lift_ltr: float = math.inf,
    ):
        if not lift_ltr > 0.0:  # NaN fails too
            raise InputError(f"lift_ltr must be above 0 (inf: the tires alone), got {lift_ltr!r}")
        self.lift_ltr = float(lift_ltr)
        if not (math.isfinite(horizon) and 0 < horizon <= 30):
            raise InputError(f"horizon must be in (0, 30] s, got {horizon!r}")
        if not (math.isfinite(dt) and 1e-4 <= dt <= 0.05 and dt < horizon):
            raise InputError(f"dt must be in [0.1, 50] ms and below the horizon, got {dt!r} s")
        if method not in PREDICTOR_METHODS:
            raise InputError(f"method must be one of {', '.join(PREDICTOR_METHODS)}, got {method!r}")
        if model not in ("full", "yaw-roll"):
            raise InputError(f"model must be 'full' or 'yaw-roll', got {model!r}")
        self.vehicle = vehicle
        self.model = model
        self.horizon = float(horizon)
        self.dt = float(dt)
        self.n_steps = int(math.ceil(horizon / dt - 1e-9))
        self.rollover_roll = vehicle.critical_roll if rollover_roll is None else float(rollover_roll)
        self.tableau = PREDICTOR_METHODS[method]
        self.p = P.pack(vehicle)
        # the spring states of the observer's vehicle on this one's static compressions
        springs = slice(P.STATIC_COMPRESSION, P.STATIC_COMPRESSION + 4)
        own = self.p[springs]
        ref = own if state_vehicle is None else P.pack(state_vehicle)[springs]
        self.spring_offset = np.array(own - ref, dtype=float)
        self.shifts_springs = bool(self.spring_offset.any())  # once, not a numpy call a prediction
        self.man = Maneuver("held", steer=np.zeros((2, 2)), duration=self.horizon, speed_hold=False)
        self.road = Road.flat().table().copy()
        options = model_options(pitch_locked=model == "yaw-roll", free_rolling=free_rolling)
        args = rhs_arguments(self.p, Road.flat(), self.man, 0.0, options)
        self.steer = args.steer
        self.args = args._replace(road=self.road)
        # the profiles' table has its own record: a held or extrapolated handwheel keeps the
        # two-breakpoint table, bit for bit the thesis's predictor
        self.profile_steer = np.zeros((2, N_STEER_BREAKS))
        self.profile_steer[0] = FAR * np.arange(N_STEER_BREAKS)
        self.profile_args = self.args._replace(steer=self.profile_steer)
        self.roll = np.zeros(self.n_steps + 1)
        self.ltr = np.zeros(self.n_steps + 1)
        self.rows = 0

    @property
    def t(self) -> np.ndarray:
        """Times of the last prediction's rows [s]."""
        return np.arange(self.rows) * self.dt

    def predict(
        self,
        state: np.ndarray,
        handwheel: float,
        bank: float = 0.0,
        handwheel_rate: float = 0.0,
        rate_time: float = 0.0,
    ) -> tuple[float, float, float]:
        """Times to rollover and to two-wheel lift, and the peak |LTR|, from a full-car state.

        The handwheel is held (the thesis's predictor), or continues at ``handwheel_rate``
        for ``rate_time`` seconds and is held from there.

        The roll and LTR trajectories of the call stay in ``self.roll[: self.rows]`` and
        ``self.ltr[: self.rows]`` until the next call.

        Parameters
        ----------
        state : numpy.ndarray
            The 21 full-car states now.
        handwheel : float
            Handwheel angle held over the horizon [rad].
        bank : float
            Road bank ahead [rad].
        handwheel_rate : float
            Handwheel rate now [rad/s].
        rate_time : float
            How long the rate is extrapolated [s]; 0 holds the angle.

        Returns
        -------
        (float, float, float)
            Time to rollover [s] (inf if none within the horizon), time to two-wheel lift [s]
            (inf if none), peak |LTR| over the horizon.
        """
        hold_table(handwheel, handwheel_rate, rate_time, self.steer)
        return self._run(state, bank, self.n_steps, False, self.args)

    def predict_profile(
        self,
        state: np.ndarray,
        times,
        angles,
        bank: float = 0.0,
        horizon: float | None = None,
        stop_at_lift: bool = False,
    ) -> tuple[float, float, float]:
        """Like :meth:`predict`, with the handwheel a piecewise-linear profile.

        The profile is at most ``N_STEER_BREAKS`` breakpoints (times from now, angles),
        held after the last; it is written into the predictor's own steer table, so the
        compiled kernel allocates nothing for it.

        Parameters
        ----------
        state : numpy.ndarray
            The 21 full-car states now.
        times : sequence of float
            Strictly increasing breakpoint times from now [s], the first 0.
        angles : sequence of float
            Handwheel angles at those times [rad].
        bank : float
            Road bank ahead [rad].
        horizon : float, optional
            A shorter horizon for this call [s]; the predictor's by default.
        stop_at_lift : bool
            Stop at the two-wheel lift (the peak |LTR| and the time to rollover then cover
            only the time up to it).

        Returns
        -------
        (float, float, float)
            Time to rollover [s], time to two-wheel lift [s] (inf if none), peak |LTR|.
        """
        profile_table(times, angles, self.profile_steer)
        return self._run(state, bank, self.steps_for(horizon), stop_at_lift, self.profile_args)

    def steps_for(self, horizon: float | None) -> int:
        """The steps of a prediction over ``horizon`` (the predictor's own when None).

        Parameters
        ----------
        horizon : float or None
            Horizon [s]; at most the predictor's.

        Returns
        -------
        int
        """
        if horizon is None:
            return self.n_steps
        return min(self.n_steps, int(math.ceil(horizon / self.dt - 1e-9)))

    def _run(self, state: np.ndarray, bank: float, n_steps: int, stop_at_lift: bool, args) -> tuple:
        self.road[ROAD_BANK, :] = bank
        tab = self.tableau
        x0 = np.asarray(state, dtype=float)
        if self.shifts_springs:
            x0 = x0.copy()
            x0[FC.SPRING : FC.SPRING + 4] += self.spring_offset
        ttr, t_lift, peak_ltr, _, rows = predict_kernel(
            x0,
            self.dt,
            n_steps,
            tab.a,
            tab.b,
            tab.c,
            args,
            self.rollover_roll,
            self.roll,
            self.ltr,
            stop_at_lift,
            self.lift_ltr,
        )
        self.rows = rows
        return float(ttr), float(t_lift), float(peak_ltr)


class PredictionBatch:
    """Predictions of several predictors run in one compiled call (:func:`predict_pairs`).

    The predictors must share the step, the horizon, the method, the rollover angle and the
    lift threshold (an ensemble's do); each pair names its predictor by index. The records
    the kernel reads are the predictors' own (their parameter and road tables, shared, not
    copied): a friction or bank written into a predictor's road table is what its pairs see.

    Parameters
    ----------
    predictors : sequence of FastPredictor
        The predictors pairs may run on.
    capacity : int
        The pairs one run is expected to hold (the buffers grow past it when needed).
    """

    def __init__(self, predictors, capacity: int):
        first = predictors[0]
        for pred in predictors[1:]:
            same = (pred.dt, pred.n_steps, pred.tableau.name, pred.rollover_roll, pred.lift_ltr)
            if same != (first.dt, first.n_steps, first.tableau.name, first.rollover_roll, first.lift_ltr):
                raise InputError(
                    "a prediction batch needs predictors of one step, horizon, method and limits"
                )
        self.predictors = list(predictors)
        self.first = first
        self.records = List()
        for pred in self.predictors:
            self.records.append(pred.args)
        self.size = 0
        self._allocate(max(int(capacity), 1))

    def _allocate(self, capacity: int) -> None:
        """(Re)allocate the buffers for ``capacity`` pairs, keeping the queued ones."""
        n = self.first.n_steps + 1
        old = getattr(self, "x0", None)
        fields = {
            "x0": np.zeros((capacity, FC.N_STATES)),
            "which": np.zeros(capacity, dtype=np.int64),
            "held": np.zeros(capacity, dtype=np.bool_),
            "hold_steer": np.zeros((capacity, 2, 2)),
            "profile_steer": np.zeros((capacity, 2, N_STEER_BREAKS)),
            "n_steps": np.zeros(capacity, dtype=np.int64),
            "stop_at_lift": np.zeros(capacity, dtype=np.bool_),
            "roll": np.zeros((capacity, n)),
            "ltr": np.zeros((capacity, n)),
            "results": np.zeros((capacity, 5)),
        }
        fields["profile_steer"][:, 0] = FAR * np.arange(N_STEER_BREAKS)
        for name, buffer in fields.items():
            if old is not None:
                buffer[: self.size] = getattr(self, name)[: self.size]
            setattr(self, name, buffer)

    def clear(self) -> None:
        """Empty the batch (the buffers stay)."""
        self.size = 0

    def _slot(self, index: int, state: np.ndarray, held: bool, horizon, stop_at_lift: bool) -> int:
        k = self.size
        if k >= self.x0.shape[0]:
            self._allocate(2 * self.x0.shape[0])  # more pairs than planned: grow, never refuse
        pred = self.predictors[index]
        self.x0[k] = state
        if pred.shifts_springs:
            self.x0[k, FC.SPRING : FC.SPRING + 4] += pred.spring_offset
        self.which[k] = index
        self.held[k] = held
        self.n_steps[k] = pred.steps_for(horizon)
        self.stop_at_lift[k] = stop_at_lift
        self.size = k + 1
        return k

    def add_hold(
        self,
        index: int,
        state: np.ndarray,
        handwheel: float,
        handwheel_rate: float = 0.0,
        rate_time: float = 0.0,
    ) -> int:
        """Queue a held-input prediction (:meth:`FastPredictor.predict`).

        Parameters
        ----------
        index : int
            The predictor's index.
        state : numpy.ndarray
            The 21 full-car states now.
        handwheel : float
            Handwheel angle [rad].
        handwheel_rate : float
            Handwheel rate now [rad/s].
        rate_time : float
            How long the rate is extrapolated [s].

        Returns
        -------
        int
            The pair's row.
        """
        k = self._slot(index, state, True, None, False)
        hold_table(handwheel, handwheel_rate, rate_time, self.hold_steer[k])
        return k

    def add_profile(
        self,
        index: int,
        state: np.ndarray,
        times,
        angles,
        horizon: float | None = None,
        stop_at_lift: bool = False,
    ) -> int:
        """Queue a handwheel-profile prediction (:meth:`FastPredictor.predict_profile`).

        Parameters
        ----------
        index : int
            The predictor's index.
        state : numpy.ndarray
            The 21 full-car states now.
        times, angles : sequence of float
            The profile's breakpoints (:func:`profile_table`).
        horizon : float, optional
            A shorter horizon [s].
        stop_at_lift : bool
            Stop at the two-wheel lift.

        Returns
        -------
        int
            The pair's row.
        """
        k = self._slot(index, state, False, horizon, stop_at_lift)
        profile_table(times, angles, self.profile_steer[k])
        return k

    def run(self, bank: float) -> np.ndarray:
        """Run the queued pairs on a road of constant bank.

        Parameters
        ----------
        bank : float
            Road bank ahead [rad], written into every predictor's road table.

        Returns
        -------
        numpy.ndarray
            ``results[:size]``: a row a pair, the ``PAIR_*`` columns; each pair's roll and LTR
            in ``roll[k, :rows]`` and ``ltr[k, :rows]``.
        """
        n = self.size
        if n == 0:
            return self.results[:0]
        for pred in self.predictors:
            pred.road[ROAD_BANK, :] = bank
        tab = self.first.tableau
        predict_pairs(
            self.x0[:n],
            self.first.dt,
            self.n_steps[:n],
            tab.a,
            tab.b,
            tab.c,
            self.records,
            self.which[:n],
            self.held[:n],
            self.hold_steer[:n],
            self.profile_steer[:n],
            self.stop_at_lift[:n],
            self.first.rollover_roll,
            self.first.lift_ltr,
            self.roll,
            self.ltr,
            self.results,
        )
        return self.results[:n]

    def side(self, k: int) -> float:
        """Pair ``k``'s lift side, as :func:`rollover.monitor.ensemble.trajectory_side` reads a
        predictor's last prediction: the sign of the LTR where it lifts, else at its peak.

        Parameters
        ----------
        k : int
            The pair's row.

        Returns
        -------
        float
            +1.0 (left), -1.0 (right) or 0.0.
        """
        rows = int(self.results[k, PAIR_ROWS])
        return lean_at(
            self.roll[k, :rows], self.ltr[k, :rows], float(self.results[k, PAIR_LIFT]), self.first.dt
        )


def lean_at(roll: np.ndarray, ltr: np.ndarray, t_lift: float, dt: float) -> float:
    """The sign of a predicted LTR where it lifts, or at its peak |LTR| if it does not.

    Positive: the left wheels lift. Where the LTR is level (the start), the roll's sign.

    Parameters
    ----------
    roll, ltr : numpy.ndarray
        The prediction's roll [rad] and LTR, a row a step.
    t_lift : float
        Its time to two-wheel lift [s] (inf if none).
    dt : float
        Its step [s].

    Returns
    -------
    float
        +1.0, -1.0, or 0.0 for an empty or level prediction.
    """
    rows = ltr.shape[0]
    if rows == 0:
        return 0.0
    if math.isfinite(t_lift):
        k = min(int(round(t_lift / dt)), rows - 1)
    else:
        k = int(np.argmax(np.abs(ltr)))
    value = float(ltr[k])
    if value == 0.0:  # a level LTR (the start): the roll leans the same way
        value = float(roll[k])
    return float(np.sign(value)) if math.isfinite(value) else 0.0
