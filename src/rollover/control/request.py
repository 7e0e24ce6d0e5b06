"""The controller interface: what a stability controller reads and what it commands.

A controller is called once a sensor sample with that sample (the ``meas_*`` readings a log
would carry, nothing else) and the monitor's status after it (None when no monitor runs); it
returns a :class:`ControlRequest`: four brake torque requests and a cap on the engine torque.
The closed loop (``rollover.control.loop``) applies a request from the next sample on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..monitor.status import MonitorStatus
from ..physics.command import NO_LIMIT

# wheel indices, the thesis's numbering (the design notes): front-left, front-right, rear-right, rear-left
FL, FR, RR, RL = 0, 1, 2, 3


@dataclass(frozen=True)
class ControlRequest:
    """A controller's output for one sample.

    Parameters
    ----------
    brake : numpy.ndarray
        Brake torque requests [N m], wheels FL, FR, RR, RL.
    engine_limit : float
        Cap on the engine torque [N m]; ``rollover.physics.command.NO_LIMIT`` for none.
    """

    brake: np.ndarray = field(default_factory=lambda: np.zeros(4))
    engine_limit: float = NO_LIMIT

    @property
    def active(self) -> bool:
        """Whether the request brakes a wheel or cuts the engine."""
        return bool(np.any(self.brake > 0.0)) or self.engine_limit < NO_LIMIT


RELEASED = ControlRequest()


class Controller(Protocol):
    """What the closed loop calls: ``step(t, sample, status) -> ControlRequest``.

    Attributes
    ----------
    name : str
        The controller's name (its ``CONTROLLERS`` entry).
    needs_monitor : bool
        Whether it reads the monitor's status: the closed loop runs the monitor only for a
        controller that does (one that leaves the attribute out is taken to).
    esc_fitted : bool
        Whether it contains electronic stability control (FMVSS 126 applies to the vehicle;
        False when left out).
    """

    name: str
    needs_monitor: bool
    esc_fitted: bool

    def step(self, t: float, sample: Mapping[str, float], status: MonitorStatus | None) -> ControlRequest:
        """One sample's request.

        Parameters
        ----------
        t : float
            Time of the sample [s].
        sample : Mapping
            The sensor readings (``meas_*``), as a log carries them.
        status : MonitorStatus or None
            The monitor's status after the sample (None when no monitor runs).

        Returns
        -------
        ControlRequest
        """
        ...
