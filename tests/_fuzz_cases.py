"""Fault and fuzz cases for the readers, the signal map and the monitor (issue 15).

A case is a (possibly broken) log, signal map and DBC written from one short simulated
drive and then mutated: truncated, bytes flipped or inserted, timestamps made
non-monotonic or duplicated, NaN and inf values, unit slips, wrong DLCs, a bad DBC, a
bag missing a topic, a map naming what is not there. :func:`check_reader_case` reads it
the way ``rollover convert`` does and says whether the outcome is acceptable: chunks that
pass the canonical log's rules, or a one-line :class:`rollover.io.logs.LogError`. Anything
else (another exception, a traceback-worthy error, a non-finite time, an infinite value)
is a crash. Used by tests/test_fuzz.py (a few hundred cases every run) and
tools/validation/fuzz_logs.py (10,000 or more).
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import _log_writers as W
from rollover.io.logs import LogError
from rollover.io.readers import open_log

KINDS = ("csv", "parquet", "mdf", "asc", "blf", "log", "trc", "bag", "map", "dbc")


@dataclass
class Case:
    """One generated case: what was done, and the files."""

    name: str
    log: Path
    signals: Path | None
    dbc: Path | None


class Bases:
    """The unmutated files, written once into ``root`` from a short drive."""

    def __init__(self, root: Path, drive: pd.DataFrame):
        self.root = root
        self.drive = drive
        root.mkdir(parents=True, exist_ok=True)
        drive.to_csv(root / "drive.csv", index=False)
        drive.to_parquet(root / "drive.parquet", index=False)
        W.write_mdf(drive, root / "drive.mf4")
        W.mdf_signal_map(root / "mdf.toml")
        (root / "car.dbc").write_text(W.dbc_text())
        W.can_signal_map(root / "can.toml")
        for suffix in ("asc", "blf", "log", "trc"):
            W.write_can(drive, root / f"drive.{suffix}")
        W.write_bag(drive, root / "bag")
        W.bag_signal_map(root / "bag.toml")

    def files(self, kind: str) -> tuple[Path, Path | None, Path | None]:
        r = self.root
        if kind in ("csv", "parquet"):
            return r / f"drive.{kind}", None, None
        if kind == "mdf":
            return r / "drive.mf4", r / "mdf.toml", None
        if kind in ("asc", "blf", "log", "trc"):
            return r / f"drive.{kind}", r / "can.toml", r / "car.dbc"
        return r / "bag", r / "bag.toml", None


def _mutate_bytes(data: bytes, rng: np.random.Generator) -> tuple[bytes, str]:
    if not data:
        return data, "empty"
    op = rng.integers(5)
    n = len(data)
    if op == 0:
        cut = int(rng.integers(0, n))
        return data[:cut], f"truncated at {cut} of {n}"
    buf = bytearray(data)
    if op == 1:
        for _ in range(int(rng.integers(1, 16))):
            buf[int(rng.integers(0, n))] = int(rng.integers(0, 256))
        return bytes(buf), "bytes flipped"
    if op == 2:
        at = int(rng.integers(0, n))
        junk = rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
        return bytes(buf[:at]) + junk + bytes(buf[at:]), "bytes inserted"
    if op == 3:
        a = int(rng.integers(0, n))
        b = min(n, a + int(rng.integers(1, 256)))
        buf[a:b] = bytes(b - a)
        return bytes(buf), "range zeroed"
    a = int(rng.integers(0, n))
    b = min(n, a + int(rng.integers(1, 512)))
    return bytes(buf[:a]) + bytes(buf[b:]), "range deleted"


def _bad_drive(drive: pd.DataFrame, rng: np.random.Generator) -> tuple[pd.DataFrame, str]:
    """The drive with its timestamps or values broken."""
    d = drive.copy()
    n = len(d)
    op = int(rng.integers(7))
    k = int(rng.integers(1, n - 1))
    col = str(rng.choice([c for c in d.columns if c.startswith("meas_")]))
    if op == 0:
        d.loc[k, "t"] = d["t"].iloc[k - 1]
        return d, f"duplicated time at row {k}"
    if op == 1:
        d.loc[k, "t"] = d["t"].iloc[k - 1] - float(rng.uniform(0.001, 1.0))
        return d, f"time steps back at row {k}"
    if op == 2:
        idx = rng.choice(n, size=int(rng.integers(1, 20)), replace=False)
        d.loc[idx, col] = np.nan
        return d, f"NaN in {col}"
    if op == 3:
        d.loc[k, col] = float(rng.choice([np.inf, -np.inf]))
        return d, f"inf in {col}"
    if op == 4:
        d[col] = d[col] * float(rng.choice([1 / 0.0174533, 1000.0, 1 / 9.81, 3.6]))
        return d, f"unit slip in {col}"
    if op == 5:
        d = d.sample(frac=1.0, random_state=int(rng.integers(1 << 30))).reset_index(drop=True)
        return d, "rows shuffled"
    d.loc[k:, col] = d[col].iloc[k]
    return d, f"{col} stuck from row {k}"


def _bad_map(text: str, rng: np.random.Generator) -> tuple[str, str]:
    op = int(rng.integers(6))
    lines = text.splitlines()
    if op == 0:
        return text.replace('unit = "', 'unit = "x', 1), "unknown unit"
    if op == 1:
        return text.replace('channel = "', 'channel = "Nope', 1), "channel not in the log"
    if op == 2 and lines:
        del lines[int(rng.integers(len(lines)))]
        return "\n".join(lines), "a line deleted"
    if op == 3:
        return text + '\n[signals.meas_roll_rate]\nchannel = "x"\n', "a table twice"
    if op == 4:
        return text.replace("[signals.meas_ay]", "[signals.meas_ay]\nsign = 3", 1), "bad sign"
    data, what = _mutate_bytes(text.encode(), rng)
    return data.decode("latin-1"), f"map {what}"


def make_case(bases: Bases, rng: np.random.Generator, work: Path) -> Case:
    """One random case in ``work`` (emptied first).

    Parameters
    ----------
    bases : Bases
        The unmutated files.
    rng : numpy.random.Generator
        Randomness.
    work : Path
        Scratch directory of the case.

    Returns
    -------
    Case
    """
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    kind = str(rng.choice(KINDS))
    target = kind if kind not in ("map", "dbc") else str(rng.choice(["mdf", "asc", "bag", "csv"]))
    if kind == "dbc":
        target = str(rng.choice(["asc", "blf", "log", "trc"]))
    log, signals, dbc = bases.files(target)
    semantic = rng.random() < 0.35
    name = kind
    if kind == "map" and signals is not None:
        text, what = _bad_map(signals.read_text(), rng)
        signals = work / "map.toml"
        signals.write_text(text, encoding="latin-1")
        return Case(f"map: {what}", log, signals, dbc)
    if kind == "map":  # our CSV with a map naming its columns
        signals = work / "map.toml"
        text, what = _bad_map('[signals.meas_ay]\nchannel = "meas_ay"\nunit = "m/s^2"\n', rng)
        signals.write_text(text, encoding="latin-1")
        return Case(f"csv map: {what}", log, signals, None)
    if kind == "dbc":
        text = dbc.read_text()
        if rng.random() < 0.5:
            data, what = _mutate_bytes(text.encode(), rng)
        else:
            data, what = (
                text.replace("@1-", "@1+", 1).replace("|32", "|" + str(int(rng.integers(0, 99))), 1).encode(),
                "bad layout",
            )
        dbc = work / "car.dbc"
        dbc.write_bytes(data)
        return Case(f"dbc: {what}", log, signals, dbc)
    if semantic:
        drive, what = _bad_drive(bases.drive, rng)
        if kind in ("csv", "parquet"):
            log = work / f"bad.{kind}"
            drive.to_csv(log, index=False) if kind == "csv" else drive.to_parquet(log, index=False)
        elif kind == "mdf":
            log = W.write_mdf(drive, work / "bad.mf4")
        elif kind in ("asc", "blf", "log", "trc"):
            frames = list(W.can_frames(drive.fillna(0.0).replace([np.inf, -np.inf], 0.0)))
            if rng.random() < 0.5:  # a wrong DLC or a stray frame
                i = int(rng.integers(len(frames)))
                t, fid, data = frames[i]
                frames[i] = (t, fid, data[: int(rng.integers(0, 8))])
                what += "; a frame with a wrong DLC"
            log = W.write_can(drive, work / f"bad.{kind}", frames=frames)
        else:
            skip = (
                (str(rng.choice(list({t for t, _ in W.BAG_TOPICS.values()}))),) if rng.random() < 0.5 else ()
            )
            log = W.write_bag(drive, work / "bag", skip_topics=skip)
            what += f"; topics left out: {', '.join(skip) or 'none'}"
        return Case(f"{kind}: {what}", log, signals, dbc)
    # byte-level damage to the file itself
    if log.is_dir():  # a bag: damage its storage file or its metadata
        dst = work / "bag"
        shutil.copytree(log, dst)
        files = sorted(p for p in dst.iterdir() if p.is_file())
        victim = files[int(rng.integers(len(files)))]
        data, what = _mutate_bytes(victim.read_bytes(), rng)
        victim.write_bytes(data)
        return Case(f"bag {victim.name}: {what}", dst, signals, dbc)
    data, what = _mutate_bytes(log.read_bytes(), rng)
    dst = work / log.name
    dst.write_bytes(data)
    return Case(f"{name}: {what}", dst, signals, dbc)


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    raise _Hang


def check_reader_case(case: Case, timeout_s: int = 120) -> str | None:
    """Read a case as ``rollover convert`` would; None when the outcome is acceptable.

    Acceptable: every chunk has finite, strictly increasing times and no infinite value (NaN,
    a missing sample, is allowed), or the reading stops with a one-line ``LogError``.

    Parameters
    ----------
    case : Case
        The case.
    timeout_s : int
        A case still reading after this long is a hang (a crash); generous, since a shared
        machine under load reads a damaged file with a long clock slowly, not forever.

    Returns
    -------
    str or None
        What went wrong.
    """
    import signal

    last = -math.inf
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(timeout_s)
    try:
        for chunk in open_log(case.log, case.signals, case.dbc, chunk_rows=97):
            t = chunk["t"].to_numpy(dtype=float)
            if not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0) or (t.size and t[0] <= last):
                return f"{case.name}: times not finite and increasing"
            last = float(t[-1]) if t.size else last
            values = chunk[[c for c in chunk.columns if c.startswith("meas_")]].to_numpy(dtype=float)
            if np.isinf(values).any():
                return f"{case.name}: an infinite value came through"
    except LogError as exc:
        if "\n" in str(exc).strip() or not str(exc).strip():
            return f"{case.name}: a LogError that is not one line: {exc!r}"
        return None
    except _Hang:
        return f"{case.name}: still reading after {timeout_s} s"
    except Exception as exc:  # anything else is a crash
        return f"{case.name}: {type(exc).__name__}: {exc}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return None


def short_drive(n: int = 150) -> pd.DataFrame:
    """The first ``n`` samples of the bundled simulated drive."""
    from rollover.jobs.log_run import read_sample

    return read_sample().iloc[:n].reset_index(drop=True)


SENSOR_FAULTS = ("bias_step", "stuck", "dropout", "spikes", "dies")


def sensor_fault(drive: pd.DataFrame, rng: np.random.Generator) -> tuple[pd.DataFrame, str, str, np.ndarray]:
    """The drive with one sensor fault: (log, description, channel, rows the fault must flag).

    Flagged rows: a stuck channel after the health check's 50 repeats, a dropout's and a dead
    channel's NaN, a spike beyond the sensor's range; a bias step within range cannot be
    flagged (the monitor must merely stay finite and calm).
    """
    d = drive.copy()
    n = len(d)
    col = str(rng.choice([c for c in d.columns if c.startswith("meas_")]))
    kind = str(rng.choice(SENSOR_FAULTS))
    k = int(rng.integers(1, n - 60))
    flagged = np.zeros(n, dtype=bool)
    if kind == "bias_step":
        span = {"meas_vx": 2.0, "meas_ay": 1.0, "meas_tilt": 0.02}.get(col, 0.01)
        d.loc[k:, col] = d[col].iloc[k:] + float(rng.uniform(-span, span))
    elif kind == "stuck":
        d.loc[k:, col] = d[col].iloc[k]
        if col != "meas_handwheel":  # a held steering wheel reads the same, legitimately
            flagged[k + 49 :] = True
    elif kind == "dropout":
        m = int(rng.integers(1, 40))
        d.loc[k : k + m - 1, col] = np.nan
        flagged[k : k + m] = True
    elif kind == "spikes":
        # beyond each sensor's range (rollover.monitor.SENSOR_RANGE), within the log's unit-slip limits
        big = {"meas_vx": 100.0, "meas_ay": 55.0, "meas_yaw_rate": 9.5, "meas_roll_rate": 9.5}
        big |= {"meas_tilt": 1.58, "meas_handwheel": 19.0}
        idx = rng.choice(np.arange(k, n), size=min(5, n - k), replace=False)
        d.loc[idx, col] = big.get(col, 0.9)  # 0.9 m: a suspension beyond its travel
        flagged[idx] = True
    else:
        d.loc[k:, col] = np.nan
        flagged[k:] = True
    return d, f"{kind} on {col} from row {k}", col, flagged


def check_monitor_case(log: pd.DataFrame, channel: str, flagged: np.ndarray, vehicle, out: Path, what: str):
    """Run ``rollover run``'s job over a faulty log; None when the outcome is acceptable.

    Acceptable: a one-line refusal (a needed channel never healthy), or outputs with every
    estimate and probability finite, the level one of ours, and each row the fault must flag
    marked unhealthy for that channel (and degraded when the channel is a needed one).

    Parameters
    ----------
    log : pandas.DataFrame
        The faulty log (our columns, SI).
    channel : str
        The faulty column.
    flagged : numpy.ndarray
        Rows the fault must flag.
    vehicle : Vehicle
        The vehicle.
    out : Path
        Scratch output directory.
    what : str
        The case, for messages.

    Returns
    -------
    str or None
    """
    from rollover.io.logs import normalise
    from rollover.jobs.log_run import BlindRunError, run_log
    from rollover.monitor import NEEDED

    if out.exists():
        shutil.rmtree(out)
    try:
        run_log([normalise(log)], vehicle, out, black_box=False)
    except (BlindRunError, LogError) as exc:
        return None if "\n" not in str(exc) else f"{what}: a refusal that is not one line"
    except Exception as exc:
        return f"{what}: {type(exc).__name__}: {exc}"
    table = pd.read_csv(out / "monitor.csv")
    for c in ("roll", "roll_rate", "probability", "probability_lift", "ltr", "bank", "cg_height"):
        if not np.isfinite(table[c].to_numpy(dtype=float)).all():
            return f"{what}: {c} not finite"
    if not table["level"].isin(["none", "caution", "warning"]).all():
        return f"{what}: an unknown level"
    name = channel.removeprefix("meas_")
    ok = table[f"ok_{name}"].to_numpy(dtype=bool)
    if (ok & flagged).any():
        return f"{what}: {int((ok & flagged).sum())} faulty samples passed as healthy"
    if name in NEEDED and not table["degraded"].to_numpy(dtype=bool)[flagged].all():
        return f"{what}: faulty samples of a needed channel not marked degraded"
    return None


# --- issue 26: unit and clock slips, each refused with its cause or flagged, never silent ---

# (name, column, factor on the SI value, the words a refusal's message must hold)
SLIPS = (
    ("clock in ms", "t", 1e3, "t"),
    ("clock in us", "t", 1e6, "t"),
    ("clock in s declared ms", "t", 1e-3, "t"),
    ("speed in km/h", "meas_vx", 1 / 0.277777777778, "meas_vx"),
    ("speed in mph", "meas_vx", 1 / 0.44704, "meas_vx"),
    ("speed in m/s declared km/h", "meas_vx", 0.277777777778, "meas_vx"),
    ("speed sign", "meas_vx", -1.0, "meas_vx"),
    ("ay in g", "meas_ay", 1 / 9.81, "meas_ay"),
    ("ay declared g", "meas_ay", 9.81, "meas_ay"),
    ("ay sign", "meas_ay", -1.0, "meas_ay"),
    ("yaw rate in deg/s", "meas_yaw_rate", 57.2957795, "meas_yaw_rate"),
    ("yaw rate declared deg/s", "meas_yaw_rate", 1 / 57.2957795, "meas_yaw_rate"),
    ("yaw rate sign", "meas_yaw_rate", -1.0, "meas_yaw_rate"),
    ("roll rate in deg/s", "meas_roll_rate", 57.2957795, "meas_roll_rate"),
    ("roll rate declared deg/s", "meas_roll_rate", 1 / 57.2957795, "meas_roll_rate"),
    ("roll rate sign", "meas_roll_rate", -1.0, "meas_roll_rate"),
    ("FRD IMU as FLU", "meas_ay+meas_yaw_rate", -1.0, "meas_ay+meas_yaw_rate"),
    ("suspension in mm", "meas_susp_fl", 1e3, "meas_susp_fl"),
    ("handwheel in deg", "meas_handwheel", 57.2957795, "meas_handwheel"),
    ("tilt in deg", "meas_tilt", 57.2957795, "meas_tilt"),
    ("absolute clock", "t", None, "t"),
    ("stretched clock", "t", None, "t"),
)
SLIP_FORMATS = ("csv", "mdf", "asc", "blf", "log", "trc")
# not generated: undetectable from the log alone (docs/log-format.md): a CSV clock stretched
# by a small factor (no rate is declared, and no relation between channels depends on the
# clock's scale), an mph speed in a gentle steady turn, any slip on a channel the log never
# exercises (a yaw-rate unit when the car drives straight)
UNDETECTABLE = ("csv clock stretched x0.5-x10", "mph in a gentle turn", "slips in straight driving")


@dataclass
class SlipCase:
    """One unit or clock slip: what was done, and the files."""

    name: str
    kind: str
    words: str
    log: Path
    signals: Path | None
    dbc: Path | None


def _declared_map(path: Path, kind: str) -> Path:
    """The writers' signal maps with each channel's rate declared (a stretched clock shows)."""
    if kind == "mdf":
        text = W.mdf_signal_map(path).read_text()
        text = text.replace("rate_hz = 50\n", "").replace("\nrate_hz = 50", "")
        out = []
        for block in text.split("[signals."):
            if block.startswith("meas_vx]"):
                block = block.rstrip("\n") + "\nrate_hz = 50\n"
            elif "channel =" in block:
                block = block.rstrip("\n") + "\nrate_hz = 100\n"
            out.append(block)
        path.write_text("[signals.".join(out))
        return path
    W.can_signal_map(path)
    text = path.read_text().replace('unit = "', 'rate_hz = 100\nunit = "')
    path.write_text(text)
    return path


def make_slip_case(drive: pd.DataFrame, rng: np.random.Generator, work: Path) -> SlipCase:
    """One random unit or clock slip of ``drive`` (a drive that corners), written in a random
    format (CSV, MDF4 or a CAN trace) into ``work`` (emptied first).

    One slip in three comes with a second one on another column.

    Parameters
    ----------
    drive : pandas.DataFrame
        The clean drive (our columns, SI).
    rng : numpy.random.Generator
        Randomness.
    work : Path
        Scratch directory of the case.

    Returns
    -------
    SlipCase
    """
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    kind = str(rng.choice(SLIP_FORMATS))
    d = drive.copy()
    picks = [SLIPS[int(rng.integers(len(SLIPS)))]]
    if rng.random() < 1 / 3:
        other = SLIPS[int(rng.integers(len(SLIPS)))]
        if other[1] != picks[0][1] and "t" not in (other[1], picks[0][1]):
            picks.append(other)
    names = []
    for name, column, factor, _ in picks:
        if name == "stretched clock":
            if kind == "csv":  # a CSV declares no rate: only the slips beyond any vehicle log's rate
                factor = float(rng.choice([1e3, 1e6, 1e-3])) * float(rng.uniform(0.8, 1.25))
            else:
                factor = float(rng.choice([0.25, 0.5, 2.0, 3.0, 5.0, 10.0]))
            name = f"clock stretched x{factor:.3g}"
            d["t"] = d["t"] * factor
        elif name == "absolute clock":
            shift = float(rng.uniform(1.5e9, 1.8e9))
            name = f"absolute clock from {shift:.0f} s"
            d["t"] = d["t"] + shift
        else:
            for c in column.split("+"):
                d[c] = d[c] * factor
        names.append(name)
    signals = dbc = None
    if kind == "csv":
        log = work / "slip.csv"
        d.to_csv(log, index=False)
    elif kind == "mdf":
        log = W.write_mdf(d, work / "slip.mf4")
        signals = _declared_map(work / "mdf.toml", "mdf")
    else:
        log = W.write_can(d, work / f"slip.{kind}")
        signals = _declared_map(work / "can.toml", "can")
        dbc = work / "car.dbc"
        dbc.write_text(W.dbc_text())
    words = "+".join(p[3] for p in picks)
    return SlipCase(f"{kind}: {' + '.join(names)}", kind, words, log, signals, dbc)


def check_slip_case(case: SlipCase) -> tuple[str, str]:
    """Read a slip case as ``rollover convert`` would: ``refused``, ``flagged`` or ``silent``.

    Refused: a one-line :class:`rollover.io.logs.LogError` naming the slipped channel (or the
    clock). Flagged: the log reads, and its report carries a plausibility warning or, for an
    absolute clock, the clock's start (times then start at 0). Absorbed: an absolute clock
    the format itself reads relative (an ASC trace's times count from its start): the result
    is right. Anything else is silent, or a crash.

    Parameters
    ----------
    case : SlipCase
        The case.

    Returns
    -------
    (str, str)
        The outcome and what was said.
    """
    try:
        stream = open_log(case.log, case.signals, case.dbc, chunk_rows=500)
        it = iter(stream)
        first = None
        for chunk in it:
            first = chunk if first is None else first
    except LogError as exc:
        text = str(exc)
        if "\n" in text.strip():
            return "crash", f"a refusal that is not one line: {text!r}"
        words = case.words.split("+")
        if not any(w in text for w in words):
            return "wrong cause", text
        return "refused", text
    except Exception as exc:  # anything else is a crash
        return "crash", f"{type(exc).__name__}: {exc}"
    report = stream.report
    if report.get("plausibility_warnings"):
        return "flagged", "; ".join(report["plausibility_warnings"])
    if "absolute clock" in case.name and first is not None and abs(float(first["t"].iloc[0])) < 1.0:
        if report.get("clock_start_s"):
            return "flagged", f"clock_start_s = {report['clock_start_s']}"
        if " + " not in case.name:
            # the format keeps time relative to its start (python-can's ASC reader): nothing to fix
            return "absorbed", "times start at 0 as read"
    return "silent", ""
