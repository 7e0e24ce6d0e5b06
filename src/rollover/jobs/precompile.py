"""Compile once, share everywhere: every kernel the commands use, into numba's cache.

numba compiles a kernel the first time it is called with a new combination of argument types
and, with ``cache=True`` (:mod:`rollover.runtime.jit`), keeps the machine code on disk. After an
install the first call of each command therefore compiles what that command uses: a minute
or more on a small machine. :func:`compile_kernels` (``rollover compile``) calls the public
entry points the commands call, on tiny inputs, one group of kernels at a time, so that the
very specialisations the commands use are cached; afterwards no command compiles anything
(tests/test_compile.py checks ``rollover run`` and the others against it).

Where the cache goes: beside the package's sources (``__pycache__``, stamped with the
fingerprint of the compiled modules, :func:`rollover.runtime.jit.compiled_sources_fingerprint`), in
``NUMBA_CACHE_DIR`` when it is set, or, where the package folder is read-only (a system
site-packages), in numba's per-user cache (``~/.cache/numba``); :func:`cache_location` says
which.
"""

from __future__ import annotations

import gc
import math
import tempfile
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError


@dataclass(frozen=True)
class KernelGroup:
    """A group of kernels ``rollover compile`` compiles together.

    Parameters
    ----------
    name : str
        Short name (``--only NAME``).
    what : str
        What the group holds and which commands use it (one line).
    run : callable
        Calls the entry points on tiny inputs (the ``work`` folder for scratch files).
    """

    name: str
    what: str
    run: Callable[[Path], None]


# -- tiny inputs ---------------------------------------------------------------------------------

_SAMPLE_ROWS = 120  # 1.2 s of the bundled sample: every observer's step at its sensor rate


def _sample_slice(work: Path, rows: int = _SAMPLE_ROWS) -> Path:
    """The first ``rows`` samples of the bundled sample log, as a CSV log in ``work``."""
    import pandas as pd

    from .log_run import sample_log_path

    path = work / f"sample_{rows}.csv"
    if not path.exists():
        pd.read_csv(sample_log_path()).iloc[:rows].to_csv(path, index=False)
    return path


def _fishhook(vehicle, speed: float):
    """The NHTSA fishhook at its standard amplitude (the reference-angle search included)."""
    from ..standards.procedures import build

    return build("fishhook", vehicle, speed)


# -- the groups ----------------------------------------------------------------------------------


def _full_car(work: Path) -> None:
    from ..physics.road import Road
    from ..sim.simulate import simulate
    from ..standards.procedures import build
    from ..units import KMH
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("tall_suv")
    speed = 80 * KMH
    man = _fishhook(vehicle, speed)  # rollover simulate's default maneuver
    simulate(vehicle, man, speed, duration=0.2)  # exponential RK4, the default
    for method in ("rk4", "rk3", "heun", "euler"):
        simulate(vehicle, man, speed, duration=0.05, method=method)
    road = Road.constant(math.radians(-5.0), math.radians(2.0), 0.01, friction=0.8)
    simulate(vehicle, build("j-turn", vehicle, speed), speed, road, duration=0.05)
    simulate(vehicle, man, 0.0, duration=0.05)  # at rest
    simulate(vehicle, man, speed, duration=0.05, record_interval=0.01)  # the battery's and sensors' rate


def _tilt_table(work: Path) -> None:
    from ..maneuvers.record import Maneuver
    from ..physics.road import Road
    from ..sim.simulate import simulate
    from ..vehicle.record import load_vehicle

    # rollover simulate --maneuver tilt-table and rollover report: the road tilts under the car at rest
    table = Road.tilt_table(rate=math.radians(1.0), max_bank=math.radians(60), start=1.0, friction=1.0)
    maneuver = Maneuver("tilt-table", duration=0.05, description="tilt table")
    vehicle = load_vehicle("thesis")
    simulate(vehicle, maneuver, 0.0, table)  # rollover simulate's default: exponential RK4
    # the report's tilt-table angle (1 ms) and --method: the fixed-step runner
    simulate(vehicle, maneuver, 0.0, table, dt=1e-3, record_every=20)


def _reduced_models(work: Path) -> None:
    from ..analysis.comparison import compare_models
    from ..sim.model_specs import MODELS
    from ..sim.simulate import simulate
    from ..units import KMH
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("tall_suv")
    speed = 80 * KMH
    man = _fishhook(vehicle, speed)
    # rollover compare-models: every model, each with its default scheme, 1 ms
    compare_models(vehicle, man, speed, models=MODELS.names(), duration=0.05)
    for model in MODELS.names():  # rollover simulate --model NAME (--scheme either, where it has both)
        schemes = ("monolithic", "switching") if MODELS[model].group is not None else ("monolithic",)
        for scheme in schemes:
            simulate(vehicle, man, speed, duration=0.05, model=model, scheme=scheme)


def _adaptive(work: Path) -> None:
    from ..sim.simulate import simulate
    from ..units import KMH
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("tall_suv")
    speed = 80 * KMH
    simulate(vehicle, _fishhook(vehicle, speed), speed, duration=0.02, adaptive=True)


def _mf61(work: Path) -> None:
    from ..sim.simulate import simulate
    from ..units import KMH
    from ..vehicle.record import load_vehicle
    from ..vehicle.tire_fit import fit_mf61_to_thesis

    thesis = load_vehicle("thesis")
    tir = work / "fitted.tir"
    tir.write_text(fit_mf61_to_thesis(thesis), encoding="utf-8")
    vehicle = thesis.with_changes(tire={"model": "mf61", "file": str(tir)})
    speed = 80 * KMH
    simulate(vehicle, _fishhook(vehicle, speed), speed, duration=0.05)


def _monitor(work: Path) -> None:
    from ..io.logs import iter_log
    from ..vehicle.record import load_vehicle
    from .log_run import SAMPLE_VEHICLE, monitor_settings, run_log, sample_log_path

    vehicle = load_vehicle(SAMPLE_VEHICLE)
    # rollover run on the whole sample (its warnings need the predictor), as the command reads it
    for model, bank in (("full", "estimate"), ("yaw-roll", "none")):
        chunks = iter_log(sample_log_path(), chunk_rows=5000)
        chunks.peek()
        run_log(chunks, vehicle, work / f"run_{model}", monitor_settings(None, bank, 2.0, model))


def _observers(work: Path) -> None:
    from ..estimation.runner import OBSERVER_BUILDERS, estimate_to_file
    from ..io.logs import iter_log
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("thesis")
    log = _sample_slice(work)
    for name in OBSERVER_BUILDERS.names():  # rollover estimate --observer NAME
        chunks = iter_log(log)
        chunks.peek()
        estimate_to_file(chunks, name, vehicle, work / f"estimate_{name}.csv")


def _cg_height(work: Path) -> None:
    import pandas as pd

    from ..estimation.cg_height import RlsSettings
    from ..estimation.joint import estimate_cg_height_joint
    from ..estimation.mass import estimate_mass
    from ..io.logs import iter_log
    from ..monitor.log_cg_height import estimate_log_cg
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("thesis")
    data = pd.concat(list(iter_log(_sample_slice(work))), ignore_index=True)
    settings = RlsSettings(prior=vehicle.body.cg_height, prior_covariance=0.1**2)
    for roll_source in ("suspension", "observer"):  # rollover estimate-cg --roll-source
        estimate_log_cg(data, vehicle, settings, roll_source=roll_source)
    mass = estimate_mass(data, vehicle)  # rollover estimate-cg --method joint-ekf
    estimate_cg_height_joint(
        data, vehicle, mass=float(mass["mass"].iloc[-1]), mass_sigma=float(mass["mass_sigma"].iloc[-1])
    )


def _cases(work: Path) -> None:
    from ..analysis.cases import CASES, run_case
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("thesis")
    truths = {}
    for case in CASES:  # one case a truth model (yaw-roll, full), both systems
        truths.setdefault(case.truth, case)
    for case in truths.values():
        for ours in (False, True):
            run_case(case, vehicle, ours=ours)


def _closed_loop(work: Path) -> None:
    from dataclasses import replace

    from ..control import run_closed_loop
    from ..sim.simulate import simulate
    from ..standards.iso3888_2 import course_driver
    from ..units import KMH
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("tall_suv")
    speed = 80 * KMH
    man = _fishhook(vehicle, speed)
    for controller in ("none", "rsc", "reactive"):  # rollover simulate --controller
        run_closed_loop(vehicle, man, speed, controller=controller, duration=0.1)
    simulate(vehicle, replace(man, speed_hold=True), speed, duration=0.05)  # --hold-speed
    driver, course = course_driver(vehicle, 60.0)  # the ISO 3888-2 path-following driver
    simulate(vehicle, course, 60 * KMH, duration=0.1, controller=driver, control_dt=0.01)


def _battery(work: Path) -> None:
    from ..evaluation import Battery, RunSpec, control_run, run_one
    from ..evaluation.normal_driving import scenarios

    battery = Battery(vehicles=("tall_suv",), maneuvers=("fishhook",), duration=2.0)
    # rollover evaluate: a threshold run with the truth drawn away (the oracles' predictions
    # included), a normal-driving run, and a run uncontrolled and controlled (--controller)
    threshold = RunSpec(0, "threshold", "tall_suv", "fishhook", 0.0, 22.0, 1, 1.0, True)
    run_one(threshold, battery)
    normal = scenarios()[0]
    run_one(RunSpec(1, "normal", "tall_suv", normal.name, 0.0, normal.speed, 1, math.nan, False), battery)
    control_run(threshold, battery, ("rsc",))


def _analysis(work: Path) -> None:
    from ..analysis.sensor_ranking import achieved_roll_error, rank_sensor_sets
    from ..analysis.vehicle_observability import full_car_modes, trajectory_gramian, yaw_model_modes
    from ..standards.procedures import build
    from ..units import KMH
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle("thesis")
    yaw_model_modes(vehicle, ["ay", "vx"])  # rollover observability
    full_car_modes(vehicle, ["ay", "roll_rate"], horizon=0.1)
    speed = 90 * KMH
    trajectory_gramian(vehicle, build("step", vehicle, speed), speed, ["ay"], points=1, window=0.05)
    man = build("fishhook", vehicle, 60 * KMH)
    short = [(man, 60 * KMH)]
    ranking = rank_sensor_sets(vehicle, short)  # rollover sensors rank [--check]
    achieved_roll_error(vehicle, short, ranking[0]["channels"], seeds=(1,))


GROUPS: tuple[KernelGroup, ...] = (
    KernelGroup(
        "full-car",
        "the full car, exponential RK4 and the fixed-step methods (simulate, sweep, test, report, evaluate)",
        _full_car,
    ),
    KernelGroup(
        "tilt-table",
        "the tilt table with its lip (simulate --maneuver tilt-table, report)",
        _tilt_table,
    ),
    KernelGroup(
        "models",
        "the reduced models and the switching scheme (simulate --model, compare-models)",
        _reduced_models,
    ),
    KernelGroup(
        "adaptive", "the adaptive reference solver's right-hand sides (simulate --adaptive)", _adaptive
    ),
    KernelGroup("mf61", "the MF 6.1 tire (a vehicle with a .tir file)", _mf61),
    KernelGroup(
        "monitor",
        "the monitor: full-car EKF, bank and CG estimates, the predictors (run, evaluate, cases)",
        _monitor,
    ),
    KernelGroup("observers", "every observer of rollover estimate", _observers),
    KernelGroup("cg-height", "the CG-height and mass estimators (estimate-cg, both methods)", _cg_height),
    KernelGroup("cases", "the thesis Cases I-V: the thesis's switching observer and predictor", _cases),
    KernelGroup(
        "closed-loop",
        "actuators, controllers and the path-following driver (simulate --controller, test iso3888-2)",
        _closed_loop,
    ),
    KernelGroup(
        "battery",
        "a scenario battery's runs: truth, sensors, monitor, oracles, controllers (evaluate)",
        _battery,
    ),
    KernelGroup(
        "analysis", "observability gramians and the sensor ranking (observability, sensors)", _analysis
    ),
)


def group_names() -> tuple[str, ...]:
    """The names of the kernel groups, in the order they compile.

    Returns
    -------
    tuple of str
    """
    return tuple(g.name for g in GROUPS)


def _dispatchers() -> list:
    """Every numba dispatcher of this package alive in the process (numba's own overloads,
    compiled inside ours, are not counted).

    ``type(obj)``, not ``isinstance``: the heap holds weak proxies too, and ``isinstance`` on
    a proxy whose object has died raises ReferenceError (it did, in a process that had run a
    battery before ``rollover compile``)."""
    from numba.core.dispatcher import Dispatcher

    return [
        obj
        for obj in gc.get_objects()
        if issubclass(type(obj), Dispatcher) and getattr(obj.py_func, "__module__", "").startswith("rollover")
    ]


def _tally(dispatchers) -> tuple[int, int]:
    """Specialisations compiled (a callee inside a caller's compile too) and loaded from the
    cache, over the dispatchers."""
    compiled = loaded = 0
    for d in dispatchers:
        compiled += sum(getattr(d, "_cache_misses", {}).values())
        loaded += sum(getattr(d, "_cache_hits", {}).values())
    return compiled, loaded


def cache_location() -> str:
    """Where numba keeps the compiled kernels of this package.

    Returns
    -------
    str
        The folder of the full car's right-hand side's cache (``NUMBA_CACHE_DIR``, the
        package's ``__pycache__`` or numba's per-user cache), or ``"none (compiled in memory
        only)"`` when no cache can be written.
    """
    from ..models.full_car import full_car_rhs

    cache = getattr(full_car_rhs, "_cache", None)
    path = getattr(cache, "_cache_path", None)
    return str(path) if path else "none (compiled in memory only)"


def compile_kernels(
    names: Iterable[str] | None = None, progress: Callable[[str, dict | None], None] | None = None
) -> list[dict]:
    """Compile (or load from the cache) every kernel the commands use, a group at a time.

    Parameters
    ----------
    names : iterable of str, optional
        Only these groups (:func:`group_names`); all by default.
    progress : callable, optional
        ``progress(name, None)`` when a group starts and ``progress(name, record)`` when it
        is done (the record below).

    Returns
    -------
    list of dict
        One record a group: ``group``, ``what``, ``seconds`` (wall time), ``compiled`` and
        ``from_cache`` (specialisations compiled now and loaded from the cache).

    Raises
    ------
    InputError
        An unknown group name.
    """
    wanted = None if names is None else list(names)
    if wanted is not None:
        unknown = [n for n in wanted if n not in group_names()]
        if unknown:
            raise InputError(f"unknown kernel group {unknown[0]!r}; known: {', '.join(group_names())}")
    records = []
    with tempfile.TemporaryDirectory(prefix="rollover-compile-") as tmp:
        work = Path(tmp)
        for group in GROUPS:
            if wanted is not None and group.name not in wanted:
                continue
            if progress is not None:
                progress(group.name, None)
            before = _tally(_dispatchers())
            start = time.perf_counter()
            group.run(work)
            seconds = time.perf_counter() - start
            after = _tally(_dispatchers())
            record = {
                "group": group.name,
                "what": group.what,
                "seconds": seconds,
                "compiled": after[0] - before[0],
                "from_cache": after[1] - before[1],
            }
            records.append(record)
            if progress is not None:
                progress(group.name, record)
    return records
