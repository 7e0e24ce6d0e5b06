"""Scenario batteries: does the monitor warn before the wheels lift, and never otherwise?

A battery is vehicles x maneuvers x banks x speeds x sensor-noise seeds x model mismatch,
plus a set of normal-driving runs. Speeds are factors of each (vehicle, maneuver, bank)
combination's *critical speed* -- the lowest entry speed at which the nominal vehicle rolls
over, found by bisection -- so most runs lie near the threshold on both sides. Each run
simulates the truth (the nominal vehicle, or with ``mismatch`` one drawn from the seed:
payload, CG, inertia, stiffness, tires, road friction, IMU mounting; rollover.physics.mismatch),
adds the sensors, and replays the monitor, which keeps the nominal vehicle, over the log.

What a run is judged by (rollover.evaluation.scoring, docs/evaluation.md): tip-up detection (first
alert before the two-wheel lift) and its lead time; rollover detection (first *warning*
before the lift); nuisance alerts (any alert in a run that never lifts) and over-warning (a
warning in a run that lifts but does not roll over); normal-driving alerts; the calibration
of the monitor's probabilities (Brier score and reliability, sampled every
``CALIBRATION_STEP`` from the start of steer); ROC curves of each tier over its threshold;
and the roll-prediction error at horizon tau, the RMS over samples of (nominal predicted
roll at t + tau) - (true roll at t + tau), relative to the run's peak |roll|.

The package, one concept a module (lowest first; pyproject.toml's contract keeps the order):
``battery`` (the :class:`Battery` record and its TOML file), ``scenarios`` (the normal-driving
scenarios a battery drives), ``critical`` (the critical-speed bisection), ``plan``
(:class:`RunSpec`, :func:`plan`), ``judging`` (how one run is judged), ``truth`` (a run's
truth in our family), ``lead_in`` and ``commonroad_run`` (the lead-in drive, one run of the
commonroad truth), ``monitor_run`` (:func:`run_one`: our truth, the monitor and two oracles),
``metrics`` (:func:`summarise` and the figures), ``runner`` (one plan and one engine call for
every battery: :func:`run_battery`, a :class:`BatteryResult`) and ``control`` (the control
battery: :func:`run_control_battery`).
"""

from .battery import (
    COMMONROAD_MANEUVERS,
    DIRECTIONS,
    LEAD_IN_MAX,
    LEAD_IN_MIN,
    LEAD_INS,
    TRUTHS,
    Battery,
    BatteryError,
)
from .commonroad_run import run_one_commonroad
from .control import control_run, control_summary, run_control_battery
from .critical import critical_speed
from .judging import (
    CALIBRATION_STEP,
    HORIZONS,
    LEVEL_RANK,
    NEAR,
    NUISANCE_MARGIN,
    STEER_MOVING,
    STEER_START,
    THRESHOLDS,
    near_threshold,
    steer_onset,
)
from .lead_in import lead_in_prior, lead_in_seed
from .metrics import NEAR_HIGH, NEAR_LOW, battery_metrics, margin_classes, summarise
from .monitor_run import run_one, simplify_profile
from .plan import RunSpec, plan
from .runner import BatteryResult, plan_battery, run_battery, run_key, run_tasks
from .scenarios import commonroad_scenarios
from .truth import RunTruth, run_truth

__all__ = [
    "CALIBRATION_STEP",
    "COMMONROAD_MANEUVERS",
    "DIRECTIONS",
    "HORIZONS",
    "LEAD_INS",
    "LEAD_IN_MAX",
    "LEAD_IN_MIN",
    "LEVEL_RANK",
    "NEAR",
    "NEAR_HIGH",
    "NEAR_LOW",
    "NUISANCE_MARGIN",
    "STEER_MOVING",
    "STEER_START",
    "THRESHOLDS",
    "TRUTHS",
    "Battery",
    "BatteryError",
    "BatteryResult",
    "RunSpec",
    "RunTruth",
    "battery_metrics",
    "commonroad_scenarios",
    "control_run",
    "control_summary",
    "critical_speed",
    "lead_in_prior",
    "lead_in_seed",
    "margin_classes",
    "near_threshold",
    "plan",
    "plan_battery",
    "run_battery",
    "run_control_battery",
    "run_key",
    "run_one",
    "run_one_commonroad",
    "run_tasks",
    "run_truth",
    "simplify_profile",
    "steer_onset",
    "summarise",
]
