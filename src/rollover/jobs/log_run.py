"""The main job: the monitor over a sensor log, a timeline, a summary and figures.

``rollover run [LOG]`` reads the log in chunks, feeds every sample to a
:class:`rollover.monitor.RolloverMonitor`, writes each chunk's statuses to
``monitor.csv`` as it goes (memory stays bounded for long logs) and keeps only the few
columns the figures and the summary need. The summary (:func:`summarise`) says when the
monitor alerted, on which side, in which episodes, and how close the run came: the peak
|LTR| and roll, the least time to rollover and to lift, the peak probabilities, and whether
and when the wheels lifted where the log can tell (its truth columns ``ltr`` and ``roll``
from a simulation, else its suspension deflections, :func:`suspension_lift`), with the lead
of each alert tier before that lift.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..io.tables import OutputDir, TableWriter, json_text
from ..monitor import LEVELS, SENSORS, MonitorError, MonitorSettings, RolloverMonitor, run_over, side_of
from ..units import GRAVITY
from ..vehicle.record import Vehicle, spring_force

SAMPLE_LOG = "fishhook_tall_suv_50mph.csv"
SAMPLE_VEHICLE = "tall_suv"
LIFT_LTR = 1.0 - 1e-9  # |LTR| = 1 exactly when a side's tires carry nothing
SUSP_COLUMNS = ("meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl")
# suspension evidence of a lift: both wheels of a side carry at most this share of their
# static load by the suspension's force balance (see suspension_lift)
SUSPENSION_LIFT_SHARE = 0.05
SIDE_CODE = {"left": 1, "right": -1, "none": 0}  # the series keep the side as a number
# the columns a run keeps for the figures and the summary, in the series' order
_KEPT = (
    *("t", "roll", "ttr", "time_to_lift", "probability", "level", "truth_roll", "tilt", "ltr"),
    *("estimated_ltr", "probability_lift", "raw_level", "lift_side", "susp"),
)


def sample_log_path() -> Path:
    """Path of the bundled sample log (``tall_suv``, NHTSA fishhook at 50 mph, tips up).

    Returns
    -------
    pathlib.Path
    """
    return Path(str(resources.files("rollover") / "data" / SAMPLE_LOG))


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    idx = np.flatnonzero(mask)
    return float(t[idx[0]]) if idx.size else None


class BlindRunError(RolloverError, ValueError):
    """The log cannot give a result worth trusting (needed channels absent or never healthy,
    an implausible speed); the message names the channels."""


FLUSH_PERIOD = 1.0  # s of samples between black-box flushes (the most a kill can lose)


def _pieces(t: np.ndarray, period: float):
    """Index ranges of ``t`` each spanning less than ``period`` seconds of samples."""
    start = 0
    while start < len(t):
        end = max(int(np.searchsorted(t, t[start] + period, side="left")), start + 1)
        yield start, end
        start = end


def run_log(
    chunks,
    vehicle: Vehicle,
    out_dir: str | Path,
    settings: MonitorSettings | None = None,
    progress=None,
    allow_degraded: bool = False,
    plot: bool = False,
    black_box: bool = True,
    warn=None,
):
    """Run the monitor over a chunked log and write ``monitor.csv``, ``summary.json``
    (and ``monitor.png``; ``blackbox.csv`` while it runs).

    Nothing half-written: the first chunk is read and checked before ``out_dir`` is
    created; ``monitor.csv``, ``summary.json`` and ``monitor.png`` are written under
    temporary names and renamed together at the end; on an error (or Ctrl-C) they and the
    directory are removed. The black box ``blackbox.csv`` is the exception: append-only,
    flushed after every second of samples, it survives anything (SIGKILL included) and
    reads back with :func:`rollover.monitor.read_black_box`.

    Refuses blind results: a needed channel (:data:`rollover.monitor.NEEDED`) absent from
    the log or never healthy, or a speed negative or implausible over the whole log, raises
    :class:`BlindRunError` naming them, unless ``allow_degraded``; then the run goes on and
    every row whose needed channels are not all healthy, and the summary, say ``degraded``.

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised log chunks in time order (``rollover.io.logs.iter_log``).
    vehicle : Vehicle
        The vehicle.
    out_dir : str or Path
        Output directory (created, with its parents, once the log's first chunk is good).
    settings : MonitorSettings, optional
        Monitor settings.
    progress : callable, optional
        Called with the number of samples done after each chunk.
    allow_degraded : bool
        Run on with needed channels absent or never healthy, marking the outputs degraded.
    plot : bool
        Also write ``monitor.png`` (:func:`rollover.plotting.monitor.monitor_figure`).
    black_box : bool
        Write ``blackbox.csv`` while the run goes on: it survives a kill, and a run that
        finishes removes it (``monitor.csv`` then holds the same rows).
    warn : callable, optional
        Called with each warning's text (the CLI prints them on stderr).

    Returns
    -------
    (dict, dict)
        The summary (also in ``summary.json``) and the series the figures use.

    Raises
    ------
    BlindRunError
        Needed channels absent or never healthy, or an implausible speed (unless
        ``allow_degraded``).
    """
    import itertools

    from ..io.logs import LogError
    from ..monitor import NEEDED, BlackBoxFile, channels_in, pick_sensor_set

    warn = warn or (lambda message: None)
    reader_report = getattr(chunks, "report", None)  # a rollover.io.readers.LogStream's
    chunks = iter(chunks)
    first = next(chunks, None)
    if first is None:
        raise LogError("the log has no samples")
    fitted = channels_in(first.columns)
    sensor_set = pick_sensor_set(fitted)
    absent = [s for s in NEEDED if s not in fitted]
    if absent and not allow_degraded:
        raise BlindRunError(
            f"the log lacks channel(s) the monitor needs: {', '.join('meas_' + s for s in absent)} "
            "(map them with --signals or --map, or run anyway with --allow-degraded)"
        )
    out = Path(out_dir)
    monitor = RolloverMonitor(vehicle, settings)
    tally = _Tally()
    needed_ok = [f"ok_{s}" for s in NEEDED]
    with OutputDir(out) as outputs:
        box = BlackBoxFile(outputs.direct("blackbox.csv")) if black_box else None
        try:
            with TableWriter(out / "monitor.csv", tmp=outputs.stage("monitor.csv")) as writer:
                for chunk in itertools.chain([first], chunks):
                    for i, j in _pieces(chunk["t"].to_numpy(dtype=float), FLUSH_PERIOD):
                        run_over(monitor, chunk.iloc[i:j])
                        table = monitor.drain()
                        table["degraded"] = ~table[needed_ok].all(axis=1).to_numpy()
                        if box is not None:
                            box.append(table)
                        writer.write(table)
                        tally.add_statuses(table)
                    tally.add_log(chunk)
                    if progress is not None:
                        progress(tally.samples)
        finally:
            if box is not None:
                box.close()
        series = {k: (np.concatenate(v) if v else np.zeros(0)) for k, v in tally.keep.items()}
        series["fan"] = monitor.fan
        truth = tally.truth
        summary = summarise(series, vehicle, truth["roll"], truth["ltr"], monitor, has_susp=truth["susp"])
        summary["samples"] = tally.samples
        _judge_health(summary, tally, sensor_set, fitted, absent, reader_report, warn, allow_degraded)
        if absent:
            warn(f"no {', '.join('meas_' + s for s in absent)} in the log; every row is marked degraded")
        if summary["samples_with_unhealthy_sensor"]:
            warn(f"{summary['samples_with_unhealthy_sensor']} samples had an unhealthy sensor")
        outputs.stage("summary.json").write_text(json_text(summary, indent=2) + "\n")
        if plot:
            from ..plotting.monitor import monitor_figure  # matplotlib only when drawing

            monitor_figure(series, summary, outputs.stage("monitor.png"))
    if box is not None:
        # the black box is the record of a run that did not finish (a kill, a crash, a power
        # cut); once monitor.csv is complete it holds the same rows, so a finished run keeps
        # one table, and a blackbox.csv in OUT always means the run stopped early (issue 26)
        (Path(out) / "blackbox.csv").unlink(missing_ok=True)
    return summary, series


class _Tally:
    """What a run keeps: the columns the figures and the summary need, truth, health, speed."""

    def __init__(self):
        self.keep: dict[str, list] = {k: [] for k in _KEPT}
        self.truth = {"roll": False, "ltr": False, "susp": False}
        self.samples = 0
        self.degraded_rows = 0
        self.health: list[np.ndarray] = []
        self.speed = {"finite": 0, "forward": 0, "plausible": 0, "min": math.inf, "max": -math.inf}

    def add_statuses(self, table: pd.DataFrame) -> None:
        """Keep a piece of the monitor's statuses (``degraded`` marked)."""
        keep = self.keep
        self.degraded_rows += int(table["degraded"].sum())
        self.samples += len(table)
        self.health.append(table[[c for c in table.columns if c.startswith("ok_")]].to_numpy(dtype=bool))
        for k in ("t", "roll", "ttr", "time_to_lift", "probability"):
            keep[k].append(table[k].to_numpy())
        keep["level"].append(table["level"].map(LEVELS.index).to_numpy())
        keep["raw_level"].append(table["raw_level"].map(LEVELS.index).to_numpy())
        keep["lift_side"].append(table["lift_side"].map(SIDE_CODE).to_numpy(dtype=np.int8))
        keep["estimated_ltr"].append(table["ltr"].to_numpy(dtype=float))
        keep["probability_lift"].append(table["probability_lift"].to_numpy(dtype=float))

    def add_log(self, chunk: pd.DataFrame) -> None:
        """Keep a log chunk's truth, suspension and tilt columns and its speed's range."""
        keep, truth, speed = self.keep, self.truth, self.speed
        missing = np.full(len(chunk), np.nan)
        for col in ("roll", "ltr"):
            present = col in chunk.columns
            truth[col] = truth[col] or present
            keep["truth_roll" if col == "roll" else "ltr"].append(
                chunk[col].to_numpy(dtype=float) if present else missing
            )
        # the suspension deflections: the lift evidence of a log without truth
        has_susp = all(c in chunk.columns for c in SUSP_COLUMNS)
        truth["susp"] = truth["susp"] or has_susp
        keep["susp"].append(
            chunk[list(SUSP_COLUMNS)].to_numpy(dtype=float) if has_susp else np.full((len(chunk), 4), np.nan)
        )
        tilt = chunk["meas_tilt"].to_numpy(dtype=float) if "meas_tilt" in chunk.columns else missing
        keep["tilt"].append(tilt)
        if "meas_vx" in chunk.columns:
            vx = chunk["meas_vx"].to_numpy(dtype=float)
            vx = vx[np.isfinite(vx)]
            speed["finite"] += vx.size
            speed["forward"] += int((vx > 0.5).sum())
            speed["plausible"] += int(((vx >= -5.0) & (vx <= 80.0)).sum())
            speed["min"] = min(speed["min"], float(vx.min(initial=math.inf)))
            speed["max"] = max(speed["max"], float(vx.max(initial=-math.inf)))


def _judge_health(summary, tally: _Tally, sensor_set, fitted, absent, reader_report, warn, allow_degraded):
    """Add the sensors' health, the log's plausibility (warned through ``warn``) and whether it
    is degraded to ``summary``; refuse a blind run (a speed, a dead channel) unless ``allow_degraded``."""
    from ..monitor import NEEDED, not_fitted

    # a channel never healthy is absent from the log (or dead from the start): name it once
    # instead of counting every sample against it
    ok = np.concatenate(tally.health) if tally.health else np.zeros((0, len(SENSORS)), dtype=bool)
    present = ok.any(axis=0)
    never = [name for name, p in zip(SENSORS, present, strict=True) if not p]
    summary["sensors_never_healthy"] = never
    summary["samples_with_unhealthy_sensor"] = int((~ok[:, present]).any(axis=1).sum())
    summary["sensor_set"] = sensor_set
    if reader_report and reader_report.get("mounting"):
        summary["imu_mounting"] = reader_report["mounting"]
    summary["sensors_not_fitted"] = not_fitted(fitted)
    speed = tally.speed
    problems = []
    if speed["finite"] and speed["forward"] == 0 and speed["min"] < -0.5:
        problems.append(
            f"meas_vx is negative for the whole log (down to {speed['min']:g} m/s): a sign slip? "
            "(sign = -1 in the signal map)"
        )
    elif speed["finite"] and speed["plausible"] == 0:
        problems.append(
            f"meas_vx is implausible for the whole log ({speed['min']:g} to {speed['max']:g} m/s): "
            "check its unit"
        )
    dead = [s for s in NEEDED if s in never and s in fitted]
    if dead:
        problems.append(f"channel(s) never healthy: {', '.join('meas_' + s for s in dead)}")
    blind = absent + dead
    summary["degraded"] = bool(blind or problems)
    summary["degraded_channels"] = blind
    summary["degraded_samples"] = tally.degraded_rows
    if reader_report is not None:  # issue 26: the log's plausibility and clock, from rollover.io.logs
        from ..io.logs import PLAUSIBILITY_KEYS

        summary.update({key: reader_report[key] for key in PLAUSIBILITY_KEYS if key in reader_report})
        for message in reader_report.get("plausibility_warnings", []):
            warn(f"plausibility: {message}")
        summary["degraded"] = summary["degraded"] or bool(reader_report.get("plausibility_overridden"))
    if problems and not allow_degraded:
        raise BlindRunError("; ".join(problems) + " (run anyway with --allow-degraded)")
    for message in problems:
        warn(message + "; the outputs are marked degraded")


def suspension_lift(
    t: np.ndarray, deflections: np.ndarray, vehicle: Vehicle, share: float = SUSPENSION_LIFT_SHARE
) -> tuple[float | None, str | None, np.ndarray]:
    """The two-wheel lift a log's suspension deflections show, without truth columns.

    Each corner's tire load from the suspension's force balance, quasi-static: the spring
    (the vehicle file's progressive spring at its static compression plus the deflection),
    the anti-roll bar k (H_i - H_opposite), the damper D dH/dt (the deflection's rate by
    central differences) and the wheel's weight; the unsprung mass's own acceleration, the
    bump and rebound stops and the tire's deflection are left out. A lift is the first
    sample at which both wheels of one side carry at most ``share`` of their static load
    (5 %: on the sample log the balance's LTR follows the truth's to 0.05, and the first
    steer's deepest unloading left one wheel with 10 %). A spring fully extended is not the
    sign: on the sample the lifted side's springs keep a third of their static compression,
    the bars carrying the load transfer.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    deflections : numpy.ndarray
        (n, 4) deflections beyond static, compression positive, FL, FR, RR, RL [m]
        (``meas_susp_*``); NaN where missing.
    vehicle : Vehicle
        The vehicle (springs, bars, dampers, unsprung masses).
    share : float
        Share of the static load below which a wheel counts as off the road.

    Returns
    -------
    (float or None, str or None, numpy.ndarray)
        The lift time [s] and side (None when it does not lift), and the balance's
        load-transfer ratio at every sample.
    """
    s, b = vehicle.suspension, vehicle.body
    d = np.asarray(deflections, dtype=float).reshape(len(t), 4)
    static = np.asarray(vehicle.static_compressions)
    springs = (s.spring_front, s.spring_front, s.spring_rear, s.spring_rear)
    bars = np.array([s.anti_roll_front] * 2 + [s.anti_roll_rear] * 2)
    dampers = np.array([s.damping_front] * 2 + [s.damping_rear] * 2)
    wheels = np.array([b.unsprung_mass_front] * 2 + [b.unsprung_mass_rear] * 2) * GRAVITY
    rate = np.gradient(d, t, axis=0) if len(t) > 1 else np.zeros_like(d)
    opposite = [1, 0, 3, 2]
    load = np.empty_like(d)
    for i in range(4):
        h = static[i] + d[:, i]
        load[:, i] = (
            np.array([spring_force(springs[i], x) for x in h])
            + bars[i] * (d[:, i] - d[:, opposite[i]])
            + dampers[i] * rate[:, i]
            + wheels[i]
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        left, right = load[:, 0] + load[:, 3], load[:, 1] + load[:, 2]
        ltr = (right - left) / (right + left)
        off = load <= share * np.asarray(vehicle.static_loads)
    # NaN compares False: a missing deflection never shows a lift
    off_left, off_right = off[:, 0] & off[:, 3], off[:, 1] & off[:, 2]
    k = np.flatnonzero(off_left | off_right)
    if not k.size:
        return None, None, ltr
    i = int(k[0])
    return float(t[i]), "left" if off_left[i] else "right", ltr


def _at(t: np.ndarray, values: np.ndarray, pick) -> tuple[float | None, float | None, int | None]:
    """(value, time, index) of ``pick`` (np.nanargmax, np.nanargmin) over the finite values."""
    v = np.asarray(values, dtype=float)
    good = np.isfinite(v)
    if not good.any():
        return None, None, None
    k = int(np.flatnonzero(good)[pick(v[good])])
    return float(v[k]), float(t[k]), k


def _episodes(t: np.ndarray, level: np.ndarray, side: np.ndarray) -> list[dict]:
    """Runs of samples at one alert level and one side: start and last sample time [s]."""
    out = []
    key = level.astype(int) * 4 + side.astype(int)  # one number for (level, side)
    alert = level >= 1
    k = 0
    n = len(t)
    while k < n:
        if not alert[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and key[j + 1] == key[k]:
            j += 1
        code = int(side[k])
        out.append(
            {
                "start_s": float(t[k]),
                "end_s": float(t[j]),
                "level": LEVELS[int(level[k])],
                "side": {1: "left", -1: "right"}.get(code, "none"),
            }
        )
        k = j + 1
    return out


def summarise(
    series: dict,
    vehicle: Vehicle,
    has_roll: bool,
    has_ltr: bool,
    monitor: RolloverMonitor,
    has_susp: bool = False,
) -> dict:
    """A run's answer: when it alerted, on which side, and how close it came.

    The keys (times in s, ``_s``; angles in deg, ``_deg``; LTR and probabilities bare;
    null where the event did not happen or the log cannot tell):

    - the alerts: ``first_caution_s`` (any alert: a warning is a caution too),
      ``first_warning_s``, ``first_alert_s``, ``first_alert_side`` (the lift side the first
      alert named), ``alert_episodes`` (runs of one latched level and side: ``start_s``,
      ``end_s`` the last sample's time, ``level``, ``side``), ``predicted_two_wheel_lift_s``
      (the held-input prediction's, from the first alert on);
    - how close, from the monitor's estimate and predictions: ``peak_abs_ltr`` with
      ``peak_abs_ltr_at_s`` and ``peak_ltr_side``; ``peak_abs_roll_deg`` with
      ``peak_roll_at_s`` and ``peak_roll_side`` (a ``_side`` is the side that LTR or roll
      lifts: positive LTR and roll lift the left wheels); ``least_time_to_rollover_s`` and
      ``least_time_to_lift_s`` with the sample times they came at (``_at_s``);
      ``peak_probability`` (rollover) and ``peak_lift_probability`` with theirs;
    - the lift, where the log can tell: ``lift_evidence`` (``"truth"``: the log's ``ltr``
      column, |LTR| = 1; ``"suspension"``: no truth, the four deflections,
      :func:`suspension_lift`; ``"none"``), ``lifted`` (``"yes"``, ``"no"``, ``"unknown"``),
      ``two_wheel_lift_s`` and ``two_wheel_lift_side``; with a truth ``ltr`` also
      ``truth_peak_abs_ltr``; with a truth ``roll``, ``rollover_s`` and
      ``rms_roll_error_deg``;
    - the lead (the design notes' lead time, lift minus the first alert, per tier):
      ``lead_time_caution_s`` (lift minus the first alert of either tier) and
      ``lead_time_warning_s`` (lift minus the first warning: the tier a detection is judged
      by). Every lead-time key names its tier (the old ``lead_time_s``, the warning's, is gone:
      ``evaluate``'s ``lead_time`` is the caution tier's).

    Parameters
    ----------
    series : dict
        ``t``, ``level``, ``raw_level``, ``lift_side`` (+1 left, -1 right, 0 none),
        ``roll``, ``estimated_ltr``, ``ttr``, ``time_to_lift``, ``probability``,
        ``probability_lift``, and the log's ``truth_roll``, ``ltr`` and ``susp`` (n, 4) columns.
    vehicle : Vehicle
        The vehicle (its static tip angle is the rollover criterion; its suspension reads
        the deflections).
    has_roll, has_ltr : bool
        Whether the log carried truth roll and LTR columns.
    monitor : RolloverMonitor
        The monitor that ran (for its settings).
    has_susp : bool
        Whether the log carried the four suspension deflections.

    Returns
    -------
    dict
        The summary.
    """
    t, level = series["t"], series["level"]
    n = len(t)
    side = np.asarray(series.get("lift_side", np.zeros(n)), dtype=np.int8)
    first_caution = _first(t, level >= 1)
    first_warning = _first(t, level >= 2)
    predicted_lift = None
    alert = first_warning if first_warning is not None else first_caution
    if alert is not None:
        # the held-input prediction's lift from the alert on: with the driver continuations the
        # alert can come before the held input itself foresees the lift
        k0 = int(np.flatnonzero(t == alert)[0])
        ttl = np.asarray(series["time_to_lift"][k0:], dtype=float)
        seen = np.flatnonzero(np.isfinite(ttl))
        if seen.size:
            k = k0 + int(seen[0])
            predicted_lift = float(t[k] + ttl[seen[0]])
    first_side = None
    if first_caution is not None:
        first_side = {1: "left", -1: "right"}.get(int(side[np.argmax(level >= 1)]), "none")
    summary = {
        "vehicle": vehicle.name,
        "first_caution_s": first_caution,
        "first_warning_s": first_warning,
        # issue 11: the first alert (caution or warning), what tip-up detection is judged by
        "first_alert_s": _first(t, level >= 1),
        "first_alert_side": first_side,
        "predicted_two_wheel_lift_s": predicted_lift,
        "horizon_s": monitor.settings.horizon,
        "alert_episodes": _episodes(t, level, side),
    }
    # how close it came, as the monitor saw it
    est_ltr = np.asarray(series.get("estimated_ltr", np.full(n, np.nan)), dtype=float)
    peak, at, k = _at(t, np.abs(est_ltr), np.nanargmax)
    summary["peak_abs_ltr"] = peak
    summary["peak_abs_ltr_at_s"] = at
    summary["peak_ltr_side"] = None if k is None else side_of(float(est_ltr[k]))
    roll = np.asarray(series["roll"], dtype=float)
    peak, at, k = _at(t, np.abs(roll), np.nanargmax)
    summary["peak_abs_roll_deg"] = None if peak is None else math.degrees(peak)
    summary["peak_roll_at_s"] = at
    summary["peak_roll_side"] = None if k is None else side_of(float(roll[k]))
    for key, name in (("ttr", "least_time_to_rollover"), ("time_to_lift", "least_time_to_lift")):
        least, at, _ = _at(t, series[key], np.nanargmin)
        summary[f"{name}_s"], summary[f"{name}_at_s"] = least, at
    for key, name in (("probability", "peak_probability"), ("probability_lift", "peak_lift_probability")):
        values = series.get(key, np.full(n, np.nan))
        summary[name], summary[f"{name}_at_s"], _ = _at(t, values, np.nanargmax)
    # whether and when the wheels lifted, where the log can tell
    lift = lift_side = None
    if has_ltr:
        evidence = "truth"
        truth_ltr = np.asarray(series["ltr"], dtype=float)
        lifted = np.abs(np.nan_to_num(truth_ltr)) >= LIFT_LTR
        lift = _first(t, lifted)
        if lift is not None:
            lift_side = side_of(float(truth_ltr[np.argmax(lifted)]))
        summary["truth_peak_abs_ltr"] = _at(t, np.abs(truth_ltr), np.nanargmax)[0]
    elif has_susp and n:
        evidence = "suspension"
        lift, lift_side, _ = suspension_lift(t, series["susp"], vehicle)
    else:
        evidence = "none"
    summary["lift_evidence"] = evidence
    summary["lifted"] = "unknown" if evidence == "none" else ("yes" if lift is not None else "no")
    summary["two_wheel_lift_s"] = lift
    summary["two_wheel_lift_side"] = lift_side
    if has_roll:
        summary["rollover_s"] = _first(
            t, np.abs(np.nan_to_num(series["truth_roll"])) >= vehicle.critical_roll
        )
        est = series["roll"]
        good = np.isfinite(series["truth_roll"])
        if good.any():
            summary["rms_roll_error_deg"] = math.degrees(
                float(np.sqrt(np.mean((est[good] - series["truth_roll"][good]) ** 2)))
            )
    # the lead, defined once: the lift minus the first alert of the tier named
    for tier, first in (("caution", first_caution), ("warning", first_warning)):
        summary[f"lead_time_{tier}_s"] = None if lift is None or first is None else lift - first
    return summary


def monitor_settings(
    settings_file: str | Path | None = None, bank: str | float = "estimate", horizon=None, model=None
) -> MonitorSettings:
    """Monitor settings from an optional TOML file and the command line's choices.

    The file's values (top level or a ``[monitor]`` table) win over ``horizon`` and ``model``,
    which fill in what the file leaves out; ``bank`` always applies.

    Parameters
    ----------
    settings_file : str or Path, optional
        TOML file of ``MonitorSettings`` fields.
    bank : str or float
        ``"estimate"`` (online), ``"none"`` (flat) or a known bank [rad].
    horizon : float, optional
        Prediction horizon [s].
    model : str, optional
        Predictor model.

    Returns
    -------
    MonitorSettings

    Raises
    ------
    MonitorError
        A file that is not TOML or holds bad settings; the message names the file.
    """
    import tomllib

    data: dict = {}
    if settings_file:
        try:
            with open(settings_file, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise MonitorError(f"{settings_file}: not valid TOML: {exc}") from exc
        data = data.get("monitor", data)
    if horizon is not None:
        data.setdefault("horizon", horizon)
    if model is not None:
        data.setdefault("model", model)
    data["bank"] = bank
    try:
        return MonitorSettings.from_dict(data)
    except ValueError as exc:
        if not settings_file:
            raise
        raise MonitorError(f"{settings_file}: {exc}") from exc


def read_sample() -> pd.DataFrame:
    """The bundled sample log as a table.

    Returns
    -------
    pandas.DataFrame
    """
    return pd.read_csv(sample_log_path())
