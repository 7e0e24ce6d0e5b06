"""Rollover prevention in closed loop: truth, sensors, monitor and a stability controller.

- :mod:`.sensing`: the sensor models of ``rollover.physics.sensors``, one sample at a time, drawing
  the same noise and bias as a log made with the same seed;
- :mod:`.request`: the controller interface (it sees a sensor sample and the monitor's
  status, never the truth) and its request (four brake torques, an engine cap);
- :mod:`.controllers`: the registry of the controllers and the roll stability controllers
  ``rsc`` (triggered by the prediction) and ``reactive`` (a threshold on the estimated
  load-transfer ratio);
- :mod:`.bicycle`: the linear single-track model the ESC takes its references from;
- :mod:`.esc_settings` and :mod:`.esc`: electronic stability control (``esc``), one wheel
  braked on the yaw-rate error and the side slip;
- :mod:`.arbitration`: ESC and roll stability control together (``esc+rsc``), one torque a
  wheel, roll before yaw;
- :mod:`.loop`: the closed loop, sample by sample, with the actuators of
  ``rollover.physics.actuators`` in the truth.

``rollover.evaluation.control`` drives a battery's runs with and without control.
"""

from .arbitration import RollBeforeYaw, arbitrate
from .bicycle import BicycleModel
from .controllers import CONTROLLERS, NoControl, Reactive, Rsc, make_controller
from .esc import Esc
from .esc_settings import EscSettings, EscSettingsError
from .loop import ClosedLoopResult, run_closed_loop
from .request import Controller, ControlRequest
from .sensing import SensorStream

__all__ = [
    "CONTROLLERS",
    "BicycleModel",
    "ClosedLoopResult",
    "ControlRequest",
    "Controller",
    "Esc",
    "EscSettings",
    "EscSettingsError",
    "NoControl",
    "Reactive",
    "RollBeforeYaw",
    "Rsc",
    "SensorStream",
    "arbitrate",
    "make_controller",
    "run_closed_loop",
]
