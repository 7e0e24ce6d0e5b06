"""Multi-rate channels onto one clock, streaming: interpolate or hold, gaps and jitter flagged.

Each channel arrives as timestamped samples, in pieces, at its own rate. The
:class:`Aligner` buffers only what the next clock ticks need and emits rows on a common clock
``t0 + k / rate_hz``:

- ``interpolate``: linear between the samples either side of the tick (a sample exactly on
  the tick is taken as is);
- ``hold``: the last sample at or before the tick (state-like signals, a steering angle
  sent on change).

A tick inside a gap longer than the channel's ``max_gap_s`` (three nominal periods unless
the map says otherwise) gets NaN, which the monitor's health check reports as a missing
sample, never a bridged guess. A sample at or before the channel's previous one
(duplicated or non-monotonic timestamps) is dropped and counted; so are non-finite
timestamps. :attr:`Aligner.report` gives per channel the samples, the median spacing, the
jitter (standard deviation of the spacing), the gaps and the dropped samples.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..logs import LogError
from .signal_map import Signal

TICK_TOLERANCE = 1e-6  # s: a sample this close to a clock tick is taken as on it
MAX_ABS_TIME = 1e10  # s (over 300 years): a larger timestamp is corrupted or not in seconds


class _Channel:
    def __init__(self, signal: Signal):
        self.signal = signal
        self.t = np.zeros(0)
        self.v = np.zeros(0)
        self.done = False
        self.samples = 0
        self.dropped = 0
        self.gap_ticks = 0
        self.dt_n = 0
        self.dt_sum = 0.0
        self.dt_sq = 0.0
        self.dts: list[np.ndarray] = []  # the first spacings, for the median
        self.last_t = -math.inf
        self.max_gap = signal.max_gap_s

    def push(self, t: np.ndarray, v: np.ndarray) -> None:
        t = np.asarray(t, dtype=float).reshape(-1)
        v = np.asarray(v, dtype=float).reshape(-1) * self.signal.factor
        if t.shape != v.shape:
            raise LogError(f"{self.signal.column}: {t.size} timestamps for {v.size} values")
        finite = np.isfinite(t)
        wild = finite & (np.abs(t) > MAX_ABS_TIME)
        if wild.any():
            raise LogError(
                f"{self.signal.column} ({self.signal.channel}): timestamp {t[wild][0]:.6g} s is implausible "
                "(corrupted, or not in seconds)"
            )
        # keep a sample only when it comes after every sample kept before it
        prev = np.maximum.accumulate(np.concatenate([[self.last_t], np.where(finite, t, -math.inf)]))
        keep = finite & (t > prev[:-1])
        self.dropped += int((~keep).sum())
        t, v = t[keep], v[keep]
        if not t.size:
            return
        dt = np.diff(np.concatenate([[self.last_t], t]) if math.isfinite(self.last_t) else t)
        if dt.size:
            self.dt_n += dt.size
            self.dt_sum += float(dt.sum())
            self.dt_sq += float((dt**2).sum())
            if sum(d.size for d in self.dts) < 2000:
                self.dts.append(dt)
        self.last_t = float(t[-1])
        self.samples += t.size
        self.t = np.concatenate([self.t, t])
        self.v = np.concatenate([self.v, v])

    @property
    def median_dt(self) -> float | None:
        if not self.dts:
            return None
        return float(np.median(np.concatenate(self.dts)))

    def gap_limit(self, clock_dt: float) -> float:
        if self.max_gap is None:
            period = 1.0 / self.signal.rate_hz if self.signal.rate_hz else self.median_dt
            self.max_gap = 3.0 * max(period or clock_dt, clock_dt) * (1 + 1e-6)
        return self.max_gap

    def values(self, ticks: np.ndarray, clock_dt: float) -> np.ndarray:
        gap = self.gap_limit(clock_dt)
        t, v = self.t, self.v
        out = np.full(ticks.size, np.nan)
        if not t.size:
            return out
        # a sample within TICK_TOLERANCE of a tick is on it (float timestamps on a nominal grid)
        prev = np.searchsorted(t, ticks + TICK_TOLERANCE, side="right") - 1
        has_prev = prev >= 0
        p = np.clip(prev, 0, t.size - 1)
        if self.signal.align == "hold":
            ok = has_prev & (ticks - t[p] <= gap)
            out[ok] = v[p[ok]]
            self.gap_ticks += int((has_prev & ~ok).sum())
            return out
        nxt = np.clip(prev + 1, 0, t.size - 1)
        has_next = has_prev & (prev + 1 < t.size)
        exact = has_prev & (np.abs(t[p] - ticks) <= TICK_TOLERANCE)
        span = t[nxt] - t[p]
        inner = has_next & ~exact & (span <= gap)
        with np.errstate(all="ignore"):  # absurd values overflow here; the log's checks name them
            w = np.clip(np.where(inner, (ticks - t[p]) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
            out[inner] = (v[p] + w * (v[nxt] - v[p]))[inner]
        out[exact] = v[p[exact]]
        self.gap_ticks += int((has_prev & ~inner & ~exact).sum())
        return out

    def trim(self, before: float) -> None:
        # keep the last sample at or before `before` (the next tick interpolates from it)
        k = int(np.searchsorted(self.t, before + TICK_TOLERANCE, side="right")) - 1
        if k > 0:
            self.t = self.t[k:]
            self.v = self.v[k:]


class Aligner:
    """Put channels sampled at their own rates on one clock, chunk by chunk.

    Parameters
    ----------
    signals : iterable of Signal
        The channels (each one's ``align``, ``rate_hz``, ``max_gap_s`` and unit factor apply).
    rate_hz : float, optional
        The clock's rate [Hz]; by default the fastest declared or measured channel rate.
    chunk_rows : int
        Rows an emitted chunk holds at most.
    """

    def __init__(self, signals, rate_hz: float | None = None, chunk_rows: int = 20000):
        self.channels = {s.column: _Channel(s) for s in signals}
        self.rate_hz = rate_hz
        self.chunk_rows = chunk_rows
        self.t0: float | None = None
        self.k = 0  # the next tick's index
        self.skipped = 0  # ticks jumped over, every channel in a gap

    def push(self, column: str, t, v) -> None:
        """Add samples of one channel (in time order; late ones are dropped and counted).

        Parameters
        ----------
        column : str
            Our column name.
        t, v : array_like
            Timestamps [s] and values in the logger's unit.
        """
        self.channels[column].push(t, v)

    def finish(self, column: str | None = None) -> None:
        """Mark a channel (or all) as complete: no more samples will come.

        Parameters
        ----------
        column : str, optional
            The channel; every channel when None.
        """
        for name, ch in self.channels.items():
            if column is None or name == column:
                ch.done = True

    def _start(self, final: bool) -> bool:
        if self.t0 is not None:
            return True
        chans = list(self.channels.values())
        if not final and any(ch.samples < 2 and not ch.done for ch in chans):
            return False  # wait until every channel shows its rate
        firsts = [ch.t[0] for ch in chans if ch.t.size]
        if not firsts:
            return False
        if self.rate_hz is None:
            rates = [ch.signal.rate_hz or (1.0 / ch.median_dt if ch.median_dt else 0.0) for ch in chans]
            rate = max(rates)
            if not rate > 0 or not math.isfinite(rate):
                raise LogError("cannot tell the clock rate (give [clock] rate_hz in the signal map)")
            self.rate_hz = float(rate)
        self.t0 = float(min(firsts))
        return True

    def emit(self, watermark: float, final: bool = False):
        """The rows ready: every tick up to what all channels have delivered.

        Parameters
        ----------
        watermark : float
            No sample of any channel still to come is earlier than this [s].
        final : bool
            Everything has been pushed: emit up to the last sample.

        Yields
        ------
        pandas.DataFrame
            ``t`` and one column a channel, SI units, NaN in gaps.
        """
        if not self._start(final):
            return
        dt = 1.0 / self.rate_hz
        chans = self.channels.values()
        if final:
            until = max((ch.t[-1] for ch in chans if ch.t.size), default=-math.inf)
        else:
            limits = []
            for ch in chans:
                if ch.done:
                    continue
                last = ch.t[-1] if ch.t.size else -math.inf
                # a channel silent for longer than its gap limit is in a gap up to the watermark
                limits.append(watermark if watermark - last > ch.gap_limit(dt) else last)
            until = min([watermark, *limits])
        if not math.isfinite(until):
            return
        k_end = int(math.floor((until - self.t0) / dt + 1e-9))
        while self.k <= k_end:
            self._skip_empty(k_end, dt)
            if self.k > k_end:
                break
            k_stop = min(k_end + 1, self.k + self.chunk_rows)
            ticks = self.t0 + np.arange(self.k, k_stop) * dt
            rows = {"t": ticks}
            for name, ch in self.channels.items():
                rows[name] = ch.values(ticks, dt)
            self.k = k_stop
            for ch in chans:
                ch.trim(ticks[-1])
            df = pd.DataFrame(rows)
            empty = df.drop(columns="t").isna().all(axis=1).to_numpy()
            if empty.any():  # every channel in a gap: no row (the monitor sees the time jump)
                self.skipped += int(empty.sum())
                df = df[~empty].reset_index(drop=True)
            if len(df):
                yield df

    def _skip_empty(self, k_end: int, dt: float) -> None:
        """Jump the clock over a stretch where every channel is in a gap (no rows of NaN only:
        the monitor sees the jump in time as the dropout it is)."""
        tick = self.t0 + self.k * dt
        nearest = math.inf  # the earliest tick any buffered sample can still fill
        for ch in self.channels.values():
            if ch.t.size:
                gap = ch.gap_limit(dt)
                j = int(np.searchsorted(ch.t, tick - gap, side="left"))
                if j < ch.t.size:
                    nearest = min(nearest, float(ch.t[j]) - gap)
        if nearest > tick:
            target = k_end + 1 if nearest == math.inf else int(math.ceil((nearest - self.t0) / dt - 1e-9))
            target = min(max(target, self.k), k_end + 1)
            self.skipped += target - self.k
            self.k = target

    @property
    def report(self) -> dict:
        """Per channel: ``samples``, ``dropped_samples`` (duplicated, non-monotonic or non-finite
        timestamps), ``gap_ticks`` (clock ticks left NaN inside or after a gap), ``median_dt_s``,
        ``jitter_s`` (standard deviation of the spacing) and ``max_gap_s``. The ticks left out
        because every channel was in a gap are counted in :attr:`skipped`.

        Returns
        -------
        dict
        """
        out = {}
        for name, ch in self.channels.items():
            mean = ch.dt_sum / ch.dt_n if ch.dt_n else math.nan
            var = ch.dt_sq / ch.dt_n - mean**2 if ch.dt_n else math.nan
            out[name] = {
                "samples": ch.samples,
                "dropped_samples": ch.dropped,
                "gap_ticks": ch.gap_ticks,
                "median_dt_s": ch.median_dt,
                "jitter_s": math.sqrt(max(var, 0.0)) if ch.dt_n else None,
                "max_gap_s": ch.max_gap,
            }
        return out
