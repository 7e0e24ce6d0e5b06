"""Rollover prevention in closed loop: truth, sensors, monitor and a stability controller.

- :mod:`.sensing`: the sensor models of ``rollover.sensors``, one sample at a time, drawing
  the same noise and bias as a log made with the same seed;
- :mod:`.controllers`: the controller interface (it sees a sensor sample and the monitor's
  status, never the truth) and the controllers ``rsc`` (roll stability control triggered by
  the prediction) and ``reactive`` (a threshold on the estimated load-transfer ratio);
- :mod:`.loop`: the closed loop, sample by sample, with the actuators of
  ``rollover.actuators`` in the truth.

``rollover.evaluation.control`` drives a battery's runs with and without control.
"""

from .controllers import CONTROLLERS, Controller, ControlRequest, NoControl, Reactive, Rsc, make_controller
from .loop import ClosedLoopResult, run_closed_loop
from .sensing import SensorStream

__all__ = [
    "CONTROLLERS",
    "ClosedLoopResult",
    "ControlRequest",
    "Controller",
    "NoControl",
    "Reactive",
    "Rsc",
    "SensorStream",
    "make_controller",
    "run_closed_loop",
]
