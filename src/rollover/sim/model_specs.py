"""The model registry: one :class:`ModelSpec` per command-line model name.

A spec owns everything a runner, the simulator, the predictor or a filter needs to use a
model: its right-hand side, the state and output layouts, its options, its fixed-step and
switching runners and its filter functions. ``MODELS`` holds the registered specs:

- ``full``: the 21-state full-car model, thesis ch. 2;
- ``yaw-roll``: the integrated yaw-roll model, the full car with Euler pitch neglected
  (thesis 3.4; 21 states with pitch held at zero);
- ``separated``: the yaw model and the roll model with imaginary tires (thesis 4.1), 15
  states, integrated by the switching scheme;
- ``separated-pitch``: thesis 6.2's yaw-roll-pitch model: the full car's own equations split
  into a planar group (position, yaw, wheel spin) and a body group (heave, roll, pitch,
  suspensions), integrated by the switching scheme;
- ``roll-plane``: the yaw model with Rajamani's roll-plane model (15) for roll.

Adding a model is one module (its rhs, slots and initial state, see ``docs/architecture.md``)
and one :func:`register_model` call; :func:`registered` does it for the length of a ``with``
block (the tests' extra models). An unknown name raises :class:`UnknownModelError`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..estimation import kernels as K
from ..integration.loop import (
    Events,
    RunConfig,
    events,
    run_config,
    run_exponential,
    run_fixed_step,
    run_switching,
    slot_events,
)
from ..integration.records import ModelOptions, RhsArgs, model_options
from ..integration.solvers import ButcherTableau
from ..models import full_car, roll_plane, separated
from ..models.roll_plane import RollPlaneParams
from ..registries import Registry, UnknownNameError
from .runners import (
    full_car_exponential,
    full_car_fixed,
    full_car_switching,
    roll_plane_fixed,
    separated_fixed,
    separated_switching,
)


class UnknownModelError(UnknownNameError):
    """No model is registered under a name (a ``KeyError`` and a ``ValueError``)."""


@dataclass(frozen=True)
class _BoundRunner:
    """``run_fixed_step``, ``run_exponential`` or ``run_switching`` of ``rhs`` and its events
    with the cached runners' signature ``(x0, t0, config, method, args, events)`` (compiled once
    per process; a class, not a closure, so that a spec pickles)."""

    runner: Callable
    rhs: Callable
    stop: Callable
    switch_signal: Callable

    def __call__(self, x0, t0, config, method, args, events):
        return self.runner(self.rhs, self.stop, self.switch_signal, x0, t0, config, method, args, events)


@dataclass(frozen=True)
class ModelSpec:
    """How to run one model.

    Parameters
    ----------
    name : str
        Command-line name.
    description : str
        One line for reports.
    rhs : callable
        Compiled right-hand side ``rhs(t, x, args, aux, dx)``, ``args`` a
        :class:`~rollover.integration.records.RhsArgs`.
    state_names : tuple of str
        Names of the state slots, in slot order.
    aux_names : mapping
        Output name to slot of the output vector ``aux``.
    n_aux : int
        Length of the output vector.
    roll_slot, roll_rate_slot : int
        Slots of roll and roll rate (the adaptive solver's events, the analyses).
    initial_state : callable
        ``(vehicle, speed, p) -> x0``: straight-ahead equilibrium at ``speed``.
    side_deflections : callable
        ``columns -> (left, right)`` arrays that fall to <= 0 when a side's tires have lifted.
    pitch_locked : bool
        Run with Euler pitch neglected (``ModelOptions.pitch_locked``).
    uses_roll_plane : bool
        The model reads roll-plane parameters (``ModelOptions.roll_plane``).
    group : numpy.ndarray, optional
        1.0 for the rows of the first switching group; None for a monolithic model.
    fixed : callable, optional
        Cached fixed-step runner ``(x0, t0, config, tableau, args, events)``: ``run_fixed_step``
        of ``rhs`` and the model's events (a :class:`~rollover.integration.loop.RunConfig`, the
        method's :class:`~rollover.integration.solvers.TableauArrays`, an
        :class:`~rollover.integration.loop.Events`, as in :mod:`rollover.sim.runners`). By
        default ``run_fixed_step`` itself with ``rhs``, ``stop`` and ``switch_signal`` bound
        (compiled once per process).
    switching : callable, optional
        Cached switching runner ``(x0, t0, config, (tableau, group, n_inner), args, events)``
        (``run_switching`` of ``rhs``); by default ``run_switching`` with ``rhs`` bound when
        the model has a ``group``.
    filters : mapping, optional
        The model's filter functions by name: ``(fx, hx)`` pairs of
        :mod:`rollover.estimation.kernels` that the observers' cached steps call.
    stiff_rows : tuple of int
        State slots of fast, nearly linear decays (the wheel spins) that the exponential
        runner integrates exactly; a model with some defaults to it (``rollover.simulate``).
    exponential : callable, optional
        Cached exponential runner ``(x0, t0, config, stiff_rows, args)``:
        ``run_exponential`` of ``rhs``; by default ``run_exponential`` with ``rhs`` bound.
    stop : callable, optional
        The model's stop event, compiled: ``stop(x, events) -> bool`` (|roll| beyond
        ``events.roll_stop``); by default one on ``roll_slot``
        (:func:`rollover.integration.loop.slot_events`, compiled once per process).
    switch_signal : callable, optional
        What the driver's countersteer switch watches, compiled: ``switch_signal(x) -> float``
        (the roll rate); by default ``x[roll_rate_slot]``.
    """

    name: str
    description: str
    rhs: Callable
    state_names: tuple[str, ...]
    aux_names: Mapping[str, int]
    n_aux: int
    roll_slot: int
    roll_rate_slot: int
    initial_state: Callable
    side_deflections: Callable
    pitch_locked: bool = False
    uses_roll_plane: bool = False
    group: np.ndarray | None = None
    fixed: Callable | None = None
    switching: Callable | None = None
    filters: Mapping[str, tuple[Callable, Callable]] = field(default_factory=dict)
    stiff_rows: tuple[int, ...] = ()
    exponential: Callable | None = None
    stop: Callable | None = None
    switch_signal: Callable | None = None

    def __post_init__(self) -> None:
        if not self.name or not isinstance(self.name, str):
            raise ValueError(f"a model needs a name, got {self.name!r}")
        if len(set(self.state_names)) != len(self.state_names):
            raise ValueError(f"model {self.name!r}: state names must be unique")
        if not (0 <= self.roll_slot < self.n_states and 0 <= self.roll_rate_slot < self.n_states):
            raise ValueError(f"model {self.name!r}: roll and roll-rate slots must be state slots")
        if self.aux_names and max(self.aux_names.values()) >= self.n_aux:
            raise ValueError(f"model {self.name!r}: an output slot lies beyond n_aux = {self.n_aux}")
        if self.group is not None and np.shape(self.group) != (self.n_states,):
            raise ValueError(f"model {self.name!r}: the switching group needs one entry a state")
        default_stop, default_signal = slot_events(int(self.roll_slot), int(self.roll_rate_slot))
        if self.stop is None:
            object.__setattr__(self, "stop", default_stop)
        if self.switch_signal is None:
            object.__setattr__(self, "switch_signal", default_signal)
        bound = (self.rhs, self.stop, self.switch_signal)
        if self.fixed is None:
            object.__setattr__(self, "fixed", _BoundRunner(run_fixed_step, *bound))
        if any(not 0 <= r < self.n_states for r in self.stiff_rows):
            raise ValueError(f"model {self.name!r}: a stiff row lies outside the state")
        if self.exponential is None:
            object.__setattr__(self, "exponential", _BoundRunner(run_exponential, *bound))
        if self.switching is None and self.group is not None:
            object.__setattr__(self, "switching", _BoundRunner(run_switching, *bound))
        object.__setattr__(self, "aux_names", MappingProxyType(dict(self.aux_names)))
        object.__setattr__(self, "filters", MappingProxyType(dict(self.filters)))

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    def filter(self, name: str) -> tuple[Callable, Callable]:
        """The ``(fx, hx)`` pair of one of the model's filters.

        Parameters
        ----------
        name : str
            The filter's name (a key of ``filters``).

        Returns
        -------
        (callable, callable)
            Transition ``fx(x, dt, args)`` and measurement ``hx(x, args)``.

        Raises
        ------
        KeyError
            Naming the model's filters when it has none of that name.
        """
        try:
            return self.filters[name]
        except KeyError:
            known = ", ".join(self.filters) or "none"
            raise KeyError(f"model {self.name!r} has no filter {name!r}; its filters: {known}") from None

    def options(self, vehicle, roll_plane: RollPlaneParams | None = None) -> ModelOptions:
        """The model's options for a vehicle.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle.
        roll_plane : RollPlaneParams, optional
            Parameters of the roll-plane model (models that use one); default the vehicle's
            equivalent.

        Returns
        -------
        ModelOptions
        """
        rp = None
        if self.uses_roll_plane:
            rp = (roll_plane or RollPlaneParams.from_vehicle(vehicle)).pack()
        return model_options(pitch_locked=self.pitch_locked, roll_plane=rp)

    def run_config(self, dt: float, n_steps: int, record_every: int = 1) -> RunConfig:
        """The run loop's record for this model: its step, steps and output length.

        Parameters
        ----------
        dt : float
            Step (the switching interval) [s].
        n_steps : int
            Number of steps.
        record_every : int
            Keep every n-th step.

        Returns
        -------
        rollover.integration.loop.RunConfig
        """
        return run_config(dt, n_steps, self.n_aux, record_every)

    @staticmethod
    def run_events(args: RhsArgs, roll_stop: float) -> Events:
        """The run loop's events record for a run: the switch and settings of ``args``.

        Parameters
        ----------
        args : RhsArgs
            The right-hand side's record.
        roll_stop : float
            Stop when |roll| exceeds this [rad].

        Returns
        -------
        rollover.integration.loop.Events
        """
        return events(args.switch, args.settings, roll_stop)

    def run_fixed(
        self,
        x0: np.ndarray,
        t0: float,
        dt: float,
        n_steps: int,
        tableau: ButcherTableau,
        args: RhsArgs,
        roll_stop: float,
        record_every: int = 1,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Integrate fixed steps of an explicit Runge-Kutta method.

        Parameters
        ----------
        x0 : numpy.ndarray
            Initial state.
        t0 : float
            Initial time [s].
        dt : float
            Step [s].
        n_steps : int
            Number of steps.
        tableau : ButcherTableau
            The method.
        args : RhsArgs
            The right-hand side's record; ``args.switch`` receives the switch time.
        roll_stop : float
            Stop when |roll| exceeds this [rad].
        record_every : int
            Keep every n-th step.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray, int)
            Times, states and outputs of the recorded rows, and the run status
            (``rollover.integration.loop.STATUS_*``).
        """
        config = self.run_config(dt, n_steps, record_every)
        t, x, out, rows, status = self.fixed(
            x0, float(t0), config, tableau.arrays, args, self.run_events(args, roll_stop)
        )
        return t[:rows], x[:rows], out[:rows], int(status)

    def run_exponential(
        self,
        x0: np.ndarray,
        t0: float,
        dt: float,
        n_steps: int,
        args: RhsArgs,
        roll_stop: float,
        record_every: int = 1,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Integrate fixed steps of exponential RK4 (ETDRK4), exact on ``stiff_rows``' decay.

        Parameters
        ----------
        x0 : numpy.ndarray
            Initial state.
        t0 : float
            Initial time [s].
        dt : float
            Step [s].
        n_steps : int
            Number of steps.
        args : RhsArgs
            The right-hand side's record; ``args.switch`` receives the switch time.
        roll_stop : float
            Stop when |roll| exceeds this [rad].
        record_every : int
            Keep every n-th step.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray, int)
            As :meth:`run_fixed`.
        """
        config = self.run_config(dt, n_steps, record_every)
        stiff_rows = np.asarray(self.stiff_rows, dtype=np.int64)
        ev = self.run_events(args, roll_stop)
        t, x, out, rows, status = self.exponential(x0, float(t0), config, stiff_rows, args, ev)
        return t[:rows], x[:rows], out[:rows], int(status)

    def run_switching(
        self,
        x0: np.ndarray,
        t0: float,
        tau: float,
        n_steps: int,
        n_inner: int,
        tableau: ButcherTableau,
        args: RhsArgs,
        roll_stop: float,
        record_every: int = 1,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Integrate by the switching scheme of thesis 4.2 over the model's ``group`` split.

        Parameters
        ----------
        x0 : numpy.ndarray
            Initial state.
        t0 : float
            Initial time [s].
        tau : float
            Switching interval [s].
        n_steps : int
            Number of intervals.
        n_inner : int
            Steps of ``tableau`` each group takes inside one interval.
        tableau : ButcherTableau
            The inner method.
        args : RhsArgs
            The right-hand side's record.
        roll_stop : float
            Stop when |roll| exceeds this [rad].
        record_every : int
            Keep every n-th interval.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray, numpy.ndarray, int)
            As :meth:`run_fixed`.
        """
        if self.switching is None:
            raise ValueError(f"model {self.name!r} has no switching split")
        config = self.run_config(tau, n_steps, record_every)
        split = (tableau.arrays, self.group, int(n_inner))
        ev = self.run_events(args, roll_stop)
        t, x, out, rows, status = self.switching(x0, float(t0), config, split, args, ev)
        return t[:rows], x[:rows], out[:rows], int(status)


MODELS: Registry[ModelSpec] = Registry("model", UnknownModelError)
"""The registered models by command-line name (read it; change it through register_model)."""


def register_model(spec: ModelSpec, replace: bool = False) -> ModelSpec:
    """Register a model under ``spec.name``.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    replace : bool
        Allow replacing a model of the same name.

    Returns
    -------
    ModelSpec
        ``spec``.

    Raises
    ------
    rollover.registries.NameTakenError
        A ``ValueError``: the name is taken and ``replace`` is false.
    """
    return MODELS.register(spec.name, spec, replace=replace)


def unregister_model(name: str) -> ModelSpec:
    """Remove a registered model.

    Parameters
    ----------
    name : str
        Its name.

    Returns
    -------
    ModelSpec
        The removed spec.

    Raises
    ------
    UnknownModelError
        If no model has that name.
    """
    return MODELS.unregister(name)


@contextmanager
def registered(spec: ModelSpec) -> Iterator[ModelSpec]:
    """Register a model for the length of a ``with`` block.

    Parameters
    ----------
    spec : ModelSpec
        The model; its name must be free.

    Yields
    ------
    ModelSpec
        ``spec``.
    """
    with MODELS.registered(spec.name, spec):
        yield spec


def get_model(name: str) -> ModelSpec:
    """The registered model of a name.

    Parameters
    ----------
    name : str
        Command-line name.

    Returns
    -------
    ModelSpec

    Raises
    ------
    UnknownModelError
        Naming the known models.
    """
    return MODELS[name]


# -- the production models ---------------------------------------------------------------------

_FULL = {
    "rhs": full_car.full_car_rhs,
    "state_names": full_car.STATE_NAMES,
    "aux_names": full_car.AUX_NAMES,
    "n_aux": full_car.N_AUX,
    "roll_slot": full_car.ROLL,
    "roll_rate_slot": full_car.ROLL_RATE,
    "stop": full_car.roll_stop_reached,
    "switch_signal": full_car.switch_signal,
    "initial_state": full_car.initial_state,
    "side_deflections": full_car.side_deflections,
    "fixed": full_car_fixed,
    "switching": full_car_switching,
    # the wheel spins: -200 to -1500 1/s against -100 1/s for the next mode (docs/scale.md)
    "stiff_rows": tuple(range(full_car.WHEEL_SPEED, full_car.WHEEL_SPEED + 4)),
    "exponential": full_car_exponential,
}
_SEPARATED = {
    "state_names": separated.STATE_NAMES,
    "aux_names": separated.AUX_NAMES,
    "n_aux": separated.N_AUX,
    "roll_slot": separated.ROLL,
    "roll_rate_slot": separated.ROLL_RATE,
    "stop": separated.roll_stop_reached,
    "switch_signal": separated.switch_signal,
    "initial_state": separated.initial_state,
    "side_deflections": separated.side_deflections,
    "pitch_locked": True,
}

register_model(
    ModelSpec(
        "full",
        "full-car model (21 states)",
        filters={"full-car": (K.fx_full_car, K.hx_full_car)},
        **_FULL,
    )
)
register_model(
    ModelSpec("yaw-roll", "integrated yaw-roll model (pitch neglected)", pitch_locked=True, **_FULL)
)
register_model(
    ModelSpec(
        "separated",
        "separated yaw-roll model (switching)",
        rhs=separated.separated_rhs,
        group=separated.YAW_GROUP,
        fixed=separated_fixed,
        switching=separated_switching,
        filters={
            "separated": (K.fx_full, K.hx_full),
            "yaw": (K.fx_group, K.hx_yaw),
            "roll": (K.fx_group, K.hx_roll),
        },
        **_SEPARATED,
    )
)
register_model(
    ModelSpec(
        "separated-pitch",
        "separated yaw-roll-pitch model (switching)",
        group=full_car.PLANAR_GROUP,
        **_FULL,
    )
)
register_model(
    ModelSpec(
        "roll-plane",
        "yaw model + Rajamani roll-plane model (15)",
        rhs=roll_plane.roll_plane_rhs,
        uses_roll_plane=True,
        fixed=roll_plane_fixed,
        **_SEPARATED,
    )
)
