"""The streaming rollover monitor: one call a sample, a status back, every status recorded.

Per sample (thesis 4.5, Fig. 4.4, and past it):

1. **sensor health** (:mod:`.health`) -- each channel is checked for a missing value (NaN), a
   value outside its physical range and a stuck value (the same reading many samples
   running); an unhealthy reading is left out of the update (the filter skips NaN) and
   flagged;
2. **estimate** (:mod:`.observer`) -- an EKF on the full-car model itself, the predictor's
   own model (23 states with the gyro biases; longitudinal speed, lateral acceleration, yaw
   and roll rate, four suspension deflections), or on the thesis's separated yaw-roll model,
   behind one :class:`Observer` protocol; Q, R and P0 by state and measurement name;
3. **road bank** (:mod:`.road_bank`) -- inertial tilt minus suspension roll, low-passed
   (:class:`rollover.estimation.bank.BankEstimator`), fed back to the EKF and the predictor;
4. **predict** -- the full-car model from the estimate over the horizon, handwheel held,
   coasting (:class:`rollover.sim.fast_predictor.FastPredictor`): time to rollover (TTR), time to
   two-wheel lift and the peak load-transfer ratio;
5. **probability** (:mod:`.ensemble`, :mod:`.driver_model`) -- when the nominal prediction
   comes near lift (peak |LTR| above ``MonitorSettings.probability_gate_ltr``), a symmetric
   sigma-point ensemble over what is unknown (the EKF's covariance of roll, roll rate and
   lateral velocity; the CG height and mass priors), each member predicted under the driver
   model's handwheel continuations (hold, return to centre, reversal): the probabilities of
   two-wheel lift and of rollover within the horizon are the continuation-weighted shares of
   members that lift / roll over. Pairs are refreshed ``sigma_per_update`` a sample (all of
   them when the gate opens), so the figures are at most a few samples old; the reachable
   set (:mod:`.reachable`) bounds the earliest lift any admissible steering could cause;
   with ``MonitorSettings.lift_margin`` (off) a prediction lifts for the caution at
   |LTR| >= 1 - m; with ``grip_estimate`` (off) the predictors take the road friction the
   car shows (:mod:`.grip`);
6. **level** -- ``warning`` when the probability of rollover reaches
   ``warning_probability``; ``caution`` when the probability of lift reaches
   ``caution_probability`` or the reachable-set bound lifts within ``reachable.horizon``;
   ``none`` otherwise (``MonitorStatus.raw_level``); then latched
   (``MonitorStatus.level``): a raised alert holds until its raw condition has been clear
   ``alert_hold`` (0.5 s), or until the lift it predicted has passed by
   ``alert_lift_margin`` (0.2 s), whichever is later, so that it does not lapse in the
   lull of a steering reversal before the lift; a higher tier escalates at once. A level
   is an :class:`AlertLevel` (an ``IntEnum``: ``level >= CAUTION``, ``level == WARNING``,
   and ``level == "warning"`` all hold); every alert names its **lift side**
   (``MonitorStatus.lift_side``, ``left`` or ``right``): the held-input prediction's LTR
   sign at its lift, else the probability-weighted vote of the ensemble's lifting members;
7. **black box** (:mod:`.blackbox`) -- every status kept for the table; :func:`replay` runs a
   whole log (:mod:`.replay`).

Every threshold and heuristic is a :class:`MonitorSettings` field (:mod:`.settings`; its
nested records in :mod:`.nested_settings`, checked as TOML tables by :mod:`.settings_toml`); the
defaults are argued in ``docs/evaluation.md``. :class:`RolloverMonitor` (:mod:`.core`) only
coordinates. Inside the package the modules import downwards only: ``status`` <
``health``, ``inputs``, ``observer`` < ``settings_toml`` < ``nested_settings`` < ``settings`` <
``road_bank``, ``cg_height``, ``log_cg_height``, ``cg_height_posterior``, ``ensemble``,
``blackbox``, ``driver_model``, ``reachable``, ``grip`` < ``core`` < ``replay``.
"""

from .blackbox import BlackBox, BlackBoxFile, read_black_box, status_table
from .cg_height_posterior import CgHeightPrior
from .core import RolloverMonitor
from .ensemble import Ensemble
from .health import NEVER_STUCK, SENSOR_RANGE, SensorHealth
from .nested_settings import BankSettings, CgHeightSettings, HandwheelSettings, HealthSettings, NoiseSettings
from .observer import (
    FULL_CAR_MEASUREMENTS,
    FULL_CAR_STATES,
    OBSERVER_KINDS,
    OBSERVERS,
    Observer,
    ObserverKind,
    default_noise,
    make_observer,
    register_observer,
)
from .replay import replay, run_over
from .road_bank import heading_velocity
from .sensor_sets import NEEDED, SENSOR_SETS, channels_in, not_fitted, pick_sensor_set
from .settings import MonitorSettings
from .status import (
    CAUTION,
    LEVELS,
    LIFT_SIDES,
    NONE,
    SENSORS,
    WARNING,
    AlertLevel,
    MonitorError,
    MonitorStatus,
    side_of,
)

__all__ = [
    "CAUTION",
    "FULL_CAR_MEASUREMENTS",
    "FULL_CAR_STATES",
    "LEVELS",
    "LIFT_SIDES",
    "NEEDED",
    "NEVER_STUCK",
    "NONE",
    "OBSERVERS",
    "OBSERVER_KINDS",
    "SENSORS",
    "SENSOR_RANGE",
    "SENSOR_SETS",
    "WARNING",
    "AlertLevel",
    "BankSettings",
    "BlackBox",
    "BlackBoxFile",
    "CgHeightPrior",
    "CgHeightSettings",
    "Ensemble",
    "HandwheelSettings",
    "HealthSettings",
    "MonitorError",
    "MonitorSettings",
    "MonitorStatus",
    "NoiseSettings",
    "Observer",
    "ObserverKind",
    "RolloverMonitor",
    "SensorHealth",
    "channels_in",
    "default_noise",
    "heading_velocity",
    "make_observer",
    "not_fitted",
    "pick_sensor_set",
    "read_black_box",
    "register_observer",
    "replay",
    "run_over",
    "side_of",
    "status_table",
]
