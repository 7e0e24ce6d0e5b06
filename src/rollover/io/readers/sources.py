"""The readers of other loggers' files, each a source of timestamped channel samples.

Every reader turns its library's errors into a one-line :class:`rollover.io.logs.LogError`
naming the file; none evaluates anything from the file (MDF, CAN traces, DBC and bags are
parsed as data only).
"""

from __future__ import annotations

import contextlib
import gc
import io
import logging
import math
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ...runtime.optional import require
from ..logs import LogError
from .signal_map import SignalMap

MDF_RECORDS = 20000  # samples of a channel read at a time from an MDF file
# one piece of data: {column: (t, values)} and the watermark (no later sample is earlier)
Block = tuple[dict[str, tuple[np.ndarray, np.ndarray]], float]


@contextlib.contextmanager
def _quiet():
    """Mute what the libraries print on their own: asammdf's stray stdout lines, the
    "Exception ignored" reports of half-built objects, the libraries' log lines (the error
    that follows says what matters, once)."""
    hook = sys.unraisablehook
    sys.unraisablehook = lambda unraisable: None
    loggers = [logging.getLogger(name) for name in ("can", "asammdf")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            yield
    finally:
        sys.unraisablehook = hook
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def mdf_blocks(path: Path, signals: SignalMap, records: int = MDF_RECORDS) -> Iterator[Block]:
    """An MDF3/MDF4 file's mapped channels, ``records`` samples at a time (``asammdf``).

    Each channel is read in windows of records (``MDF.get`` with ``record_offset`` and
    ``record_count``), always the channel furthest behind next, so memory holds about one
    window a channel whatever the file's length.

    Parameters
    ----------
    path : Path
        The file.
    signals : SignalMap
        The map (``channel``: the MDF channel name).
    records : int
        Samples read at a time per channel.

    Yields
    ------
    Block
    """
    MDF = require("asammdf", extra="logs", purpose="reading MDF files").MDF
    failure = None
    with _quiet():
        try:
            mdf = MDF(path)
        except Exception as exc:  # asammdf raises many types for a broken file
            failure = _one_line(exc)
        # a half-built MDF object dies here, its __del__ complaint muted
        gc.collect()
    if failure is not None:
        raise LogError(f"{path}: cannot read the MDF file: {failure}")
    try:
        where = {}
        missing = []
        for column, sig in signals.signals.items():
            try:
                found = mdf.whereis(sig.channel)
            except Exception:
                found = ()
            if not found:
                missing.append(f"{sig.channel} (for {column})")
                continue
            group, index = found[0]
            where[column] = (group, index, int(mdf.groups[group].channel_group.cycles_nr))
        if missing:
            raise LogError(f"{path}: channel(s) not in the MDF file: {', '.join(missing)}")
        offset = dict.fromkeys(where, 0)
        last = {c: -math.inf for c in where}
        while True:
            active = [c for c in where if offset[c] < where[c][2]]
            for c in where:
                if c not in active:
                    last[c] = math.inf
            if not active:
                break
            column = min(active, key=lambda c: last[c])
            group, index, cycles = where[column]
            count = min(records, cycles - offset[column])
            try:
                with _quiet():
                    piece = mdf.get(
                        group=group, index=index, record_offset=offset[column], record_count=count
                    )
                t = np.asarray(piece.timestamps, dtype=float)
                v = np.asarray(piece.samples, dtype=float)
            except (TypeError, ValueError) as exc:
                raise LogError(f"{path}: channel {signals.signals[column].channel!r} is not numeric") from exc
            except Exception as exc:  # a truncated or corrupted data block
                raise LogError(
                    f"{path}: cannot read channel {signals.signals[column].channel!r}: {_one_line(exc)}"
                ) from exc
            offset[column] += count
            if t.size == 0 or t.shape != v.shape:
                offset[column] = cycles  # nothing more to read from this channel
            elif np.isfinite(t).any():
                last[column] = max(last[column], float(np.nanmax(t)))
            if offset[column] >= cycles:
                last[column] = math.inf
            yield {column: (t, v) if t.shape == v.shape else (np.zeros(0), np.zeros(0))}, min(last.values())
    finally:
        with _quiet():
            mdf.close()


def load_dbc(path: str | Path):
    """A DBC database (``cantools``), with a one-line error for a broken file.

    Parameters
    ----------
    path : str or Path
        The DBC file.

    Returns
    -------
    cantools.database.can.Database
    """
    cantools = require("cantools", extra="logs", purpose="decoding CAN traces with a DBC")
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such DBC file")
    try:
        db = cantools.database.load_file(str(path), database_format="dbc", strict=True)
    except Exception as exc:  # cantools raises its own parse errors and ValueErrors
        raise LogError(f"{path}: not a valid DBC: {_one_line(exc)}") from exc
    return db


def _dbc_signals(db, signals: SignalMap, dbc_path) -> dict[int, list[tuple[str, str, str]]]:
    """Frame id -> [(column, message name, signal name)] for the mapped signals."""
    by_name: dict[str, list] = {}
    for msg in db.messages:
        for sig in msg.signals:
            by_name.setdefault(sig.name, []).append(msg)
            by_name.setdefault(f"{msg.name}.{sig.name}", []).append(msg)
    wanted: dict[int, list] = {}
    for column, spec in signals.signals.items():
        msgs = by_name.get(spec.channel, [])
        if not msgs:
            raise LogError(f"{dbc_path}: no signal {spec.channel!r} (for {column}) in the DBC")
        if len(msgs) > 1:
            names = ", ".join(f"{m.name}.{spec.channel}" for m in msgs)
            raise LogError(f"{dbc_path}: signal {spec.channel!r} is in several messages; name one: {names}")
        msg = msgs[0]
        wanted.setdefault(msg.frame_id, []).append((column, msg, spec.channel.split(".")[-1]))
    return wanted


def can_blocks(
    path: Path, signals: SignalMap, dbc: str | Path | None, report: dict, block_messages: int = 5000
) -> Iterator[Block]:
    """A CAN trace (ASC, BLF, candump log, TRC via ``python-can``) decoded with a DBC.

    Frames whose length does not match the DBC (a wrong DLC) or that fail to decode are
    skipped and counted in ``report["skipped_frames"]`` (the aligner then sees a gap); error
    frames and remote frames are ignored.

    Parameters
    ----------
    path : Path
        The trace.
    signals : SignalMap
        The map (``channel``: the DBC signal, or ``Message.Signal``).
    dbc : str or Path
        The DBC file.
    report : dict
        Receives ``skipped_frames`` and ``frames``.
    block_messages : int
        Frames read between two blocks.

    Yields
    ------
    Block
    """
    if dbc is None:
        raise LogError(f"{path}: a CAN trace needs a DBC to decode it (--dbc CAR.dbc)")
    db = load_dbc(dbc)
    wanted = _dbc_signals(db, signals, dbc)
    can = require("can", extra="logs", purpose="reading CAN traces")
    try:
        with _quiet():
            reader = can.LogReader(str(path))
    except Exception as exc:
        raise LogError(f"{path}: cannot read the CAN trace: {_one_line(exc)}") from exc
    buf: dict[str, tuple[list, list]] = {c: ([], []) for c in signals.signals}
    seen = 0
    last = -math.inf
    report.setdefault("skipped_frames", 0)
    can_logger = logging.getLogger("can")  # its readers warn of every unparsable line
    level = can_logger.level
    can_logger.setLevel(logging.CRITICAL)
    try:
        iterator = iter(reader)
        while True:
            try:
                frame = next(iterator)
            except StopIteration:
                break
            except Exception as exc:  # a truncated or corrupted trace
                raise LogError(
                    f"{path}: the CAN trace is broken after {seen} frames: {_one_line(exc)}"
                ) from exc
            seen += 1
            if frame.is_error_frame or frame.is_remote_frame:
                continue
            targets = wanted.get(frame.arbitration_id)
            t = float(frame.timestamp)
            if targets:
                msg = targets[0][1]
                data = bytes(frame.data)
                if len(data) != msg.length:
                    report["skipped_frames"] += 1
                else:
                    try:
                        decoded = msg.decode(data, decode_choices=False, scaling=True)
                    except Exception:
                        report["skipped_frames"] += 1
                        decoded = None
                    if decoded is not None:
                        for column, _, name in targets:
                            value = decoded.get(name)
                            if isinstance(value, (int, float)):
                                buf[column][0].append(t)
                                buf[column][1].append(float(value))
            if math.isfinite(t):
                last = max(last, t)
            if seen % block_messages == 0:
                yield _flush(buf), last
        report["frames"] = seen
        yield _flush(buf), math.inf
    finally:
        can_logger.setLevel(level)
        stop = getattr(reader, "stop", None)
        if stop is not None:
            with _quiet():
                stop()


def _flush(buf) -> dict:
    out = {c: (np.asarray(t, dtype=float), np.asarray(v, dtype=float)) for c, (t, v) in buf.items()}
    for t, v in buf.values():
        t.clear()
        v.clear()
    return out


def _field(msg, path: str):
    value = msg
    for part in path.split("."):
        if part.startswith("_") or not hasattr(value, part):
            return None
        value = getattr(value, part)
    return value


def _stamp(msg, bag_ns: int) -> float:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is not None:
        t = float(stamp.sec) + 1e-9 * float(stamp.nanosec)
        if t > 0:
            return t
    return 1e-9 * bag_ns


def rosbag_blocks(path: Path, signals: SignalMap, block_messages: int = 5000) -> Iterator[Block]:
    """A ROS 2 bag (a directory, or its ``.db3``/``.mcap``) through ``rosbags``.

    Each mapped signal names a ``topic`` and a field path in its message (``channel``:
    ``linear_acceleration.y`` of a ``sensor_msgs/msg/Imu``, ``twist.linear.x`` of a
    ``geometry_msgs/msg/TwistStamped``, ``data`` of a ``std_msgs/msg/Float64``...). A
    message's time is its ``header.stamp`` when it has one, else the bag's receive time.

    Parameters
    ----------
    path : Path
        The bag directory or a storage file inside it.
    signals : SignalMap
        The map.
    block_messages : int
        Messages read between two blocks.

    Yields
    ------
    Block
    """
    AnyReader = require("rosbags.highlevel", extra="logs", purpose="reading ROS 2 bags").AnyReader
    bag = path if path.is_dir() else path.parent
    missing_topic = [c for c, s in signals.signals.items() if not s.topic]
    if missing_topic:
        raise LogError(f"{signals.source}: a bag needs topic = ... for {', '.join(missing_topic)}")
    try:
        reader = AnyReader([bag])
        reader.open()
    except Exception as exc:
        raise LogError(f"{bag}: cannot read the ROS bag: {_one_line(exc)}") from exc
    try:
        topics = {c.topic for c in reader.connections}
        absent = sorted({s.topic for s in signals.signals.values()} - topics)
        if absent:
            raise LogError(
                f"{bag}: topic(s) not in the bag: {', '.join(absent)}; it has {', '.join(sorted(topics))}"
            )
        by_topic: dict[str, list] = {}
        for column, s in signals.signals.items():
            by_topic.setdefault(s.topic, []).append((column, s.channel))
        conns = [c for c in reader.connections if c.topic in by_topic]
        buf: dict[str, tuple[list, list]] = {c: ([], []) for c in signals.signals}
        seen = 0
        last = -math.inf
        try:
            for conn, bag_ns, raw in reader.messages(connections=conns):
                seen += 1
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception as exc:
                    raise LogError(
                        f"{bag}: message {seen} on {conn.topic} does not decode: {_one_line(exc)}"
                    ) from exc
                t = _stamp(msg, bag_ns)
                for column, field_path in by_topic[conn.topic]:
                    value = _field(msg, field_path)
                    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                        raise LogError(
                            f"{bag}: {conn.topic} ({conn.msgtype}): no number at {field_path!r} ({column})"
                        )
                    buf[column][0].append(t)
                    buf[column][1].append(float(value))
                last = max(last, 1e-9 * bag_ns)
                if seen % block_messages == 0:
                    # header stamps may trail the receive time: keep a second in hand
                    yield _flush(buf), last - 1.0
        except LogError:
            raise
        except Exception as exc:
            raise LogError(f"{bag}: the bag is broken after {seen} messages: {_one_line(exc)}") from exc
        yield _flush(buf), math.inf
    finally:
        reader.close()
