"""Plausibility of a sensor log: what physics ties together, checked before any result.

A log in the wrong units passes every format check and gives a wrong answer without a
word: a clock in ms read as s is a sample every 10 s, a speed in km/h read as m/s is 3.6
times too fast, a lateral acceleration in g read as m/s^2 is 9.81 times too small. Each
channel alone can look fine; what gives the slip away is how the channels relate:

- the sample interval: a vehicle log is sampled at 1 Hz to 10 kHz; a median interval of
  10 s or 10 us is a clock unit slip;
- lateral acceleration against speed times yaw rate: in quasi-steady cornering
  ``a_y ~ v_x r`` (their ratio is 0.6-1.1 on every simulated maneuver, sliding included:
  the body's sideslip rate and the gravity the tilted accelerometer reads move it); a ratio
  near 1/9.81 says g read as m/s^2, near 1/3.6 km/h read as m/s, near 1/57.3 deg/s read as
  rad/s, a negative one a sign;
- the roll seen by the suspensions (the right side compressed minus the left) against the
  lateral acceleration (a body rolls outward: same sign) and its rate against the roll-rate
  gyro (ratio near 1, same sign), where the four suspension channels are in the log;
- the yaw rate against speed times the handwheel angle: their ratio is the steering's gain,
  1 / (steering ratio x wheelbase x understeer), 0.005-0.02 1/m on every simulated maneuver;
  deg against rad on either channel moves it 57 times, a sign makes it negative;
- each channel's magnitude against its kind (a median speed of 72 m/s, a yaw rate of
  40 rad/s, a suspension deflection of 50 m).

A clear violation is an error finding, a borderline one a warning; the caller
(:mod:`rollover.io.logs`) raises the errors and carries the warnings into the outputs. This
module only reads numbers: it imports nothing of the log readers, which call it.

Not detectable here (docs/log-format.md): a clock stretched by a small factor (x2: the
rates and the relations between channels do not depend on the clock's scale) unless a
rate is declared; the roll-rate sign without the suspension channels; a speed in mph read
as m/s in a gentle steady turn (the ratio 0.45-0.5 overlaps hard sliding's 0.6); any slip
on a channel the log never exercises (a yaw-rate unit in straight driving).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..units import DEG, GRAVITY, KMH, MPH
from .chunk_smoothing import SmoothedChunk

ABSOLUTE_CLOCK_S = 1e8  # s (1973 in Unix time): a first time beyond this is a wall clock
WINDOW_ROWS = 2000  # samples the clock and magnitude checks look at (the log's start)
SLOW_DT_S = (0.2, 2.0)  # median interval: a warning above the first, an error above the second
FAST_DT_S = (5e-4, 1e-4)  # median interval: a warning below the first, an error below the second
RATIO_OK = (0.45, 1.8)  # a_y / (v_x r) in quasi-steady cornering, clean
RATIO_WARN = (0.35, 2.6)  # beyond these, an error
# m/s^2: what an unknown road bank adds to a_y (g sin 6 deg, a road's superelevation up to 10 %);
# a sample is explained when a ratio in the band and this offset account for it
BANK_TOLERANCE = GRAVITY * math.sin(math.radians(6.0))
RATIO_FLOOR = 0.25  # the lowest ratio an unknown bank may explain
EXPLAINED_OK = 0.75  # share of samples the clean band explains: clean above
EXPLAINED_WARN = 0.5  # share the warning band explains: a warning above, an error below
STEADY_SAMPLES = 100  # quasi-steady cornering samples that decide the ratio (1 s at 100 Hz)
STEADY_MIN = 15  # fewest samples that decide it at the end of the log
# yaw rate / (speed x handwheel) [1/m]: 1 / (steering ratio x wheelbase x understeer), 0.005-0.019
# on the simulated maneuvers; clean inside the first pair, an error outside the second
STEER_GAIN_OK = (0.0015, 0.08)
STEER_GAIN_WARN = (0.0006, 0.2)
SPEED_MEDIAN = (45.0, 70.0)  # m/s: median |v_x| warning, error
SUSP_LIMIT = (0.25, 0.5)  # m: suspension deflection (99th percentile) warning, error
# 99th-percentile magnitudes above which a channel is flagged (errors: rollover.io.logs' limits)
HIGH_WARN = {
    "meas_ay": 25.0,  # m/s^2, 2.5 g
    "meas_yaw_rate": 3.0,  # rad/s, 170 deg/s
    "meas_roll_rate": 6.0,  # rad/s
    "meas_handwheel": 12.6,  # rad, two turns
}
SUSPENSIONS = ("meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl")

# (channel, what, factor the ratio a_y / (v_x r) takes, fix)
_RATIO_CAUSES = (
    ("meas_ay", "a lateral acceleration in g read as m/s^2", 1 / GRAVITY, "--unit meas_ay=g"),
    ("meas_ay", "a lateral acceleration in m/s^2 declared as g", GRAVITY, "drop its unit g (it is m/s^2)"),
    ("meas_vx", "a speed in km/h read as m/s", KMH, "--unit meas_vx=km/h"),
    ("meas_vx", "a speed in mph read as m/s", MPH, "--unit meas_vx=mph"),
    ("meas_vx", "a speed in m/s declared as km/h", 1 / KMH, "drop its unit km/h (it is m/s)"),
    ("meas_vx", "a speed in m/s declared as mph", 1 / MPH, "drop its unit mph (it is m/s)"),
    ("meas_yaw_rate", "a yaw rate in deg/s read as rad/s", DEG, "--unit meas_yaw_rate=deg/s"),
    ("meas_yaw_rate", "a yaw rate in rad/s declared as deg/s", 1 / DEG, "drop its unit deg/s (it is rad/s)"),
)
_TYPICAL_RATIO = 0.8  # the middle of the clean ratios (0.6-1.1) a slip's factor multiplies


@dataclass(frozen=True)
class Finding:
    """One implausibility found in a log.

    Attributes
    ----------
    severity : str
        ``error`` (refused unless overridden) or ``warning`` (carried into the outputs).
    channel : str
        The column at fault (``t``, ``meas_vx`` ...), or the columns that disagree.
    check : str
        ``clock``, ``magnitude``, ``ay_vs_vx_yaw``, ``yaw_vs_steer``, ``roll_vs_ay``,
        ``roll_rate``.
    evidence : str
        What was measured, in numbers.
    fix : str
        The likely fix (``--unit t=ms``).
    """

    severity: str
    channel: str
    check: str
    evidence: str
    fix: str

    @property
    def message(self) -> str:
        """The finding in one line: channel, evidence, likely fix."""
        return f"{self.channel}: {self.evidence}; likely fix: {self.fix}"


def _g(value: float) -> str:
    return f"{value:.3g}"


class PlausibilityCheck:
    """A streaming plausibility check: feed it a log's normalised chunks in time order.

    The clock and magnitudes are judged on the log's first :data:`WINDOW_ROWS` samples
    (:meth:`window_done` says when that is decided); the relations between channels
    accumulate quasi-steady samples over the whole log until they are decided, holding
    only a short tail of the previous chunk (memory stays bounded).

    Parameters
    ----------
    units : dict, optional
        The units the user declared (our column -> unit), to word the fixes.
    """

    def __init__(self, units: dict[str, str] | None = None):
        self.units = {k: v.strip().lower() for k, v in (units or {}).items()}
        self.findings: list[Finding] = []
        self._window: list[pd.DataFrame] = []
        self._window_rows = 0
        self._window_done = False
        self._tail: pd.DataFrame | None = None
        self._angles: list[np.ndarray] = []
        self._n_angles = 0
        self._explained = [0, 0]  # samples the clean band, the warning band explains
        self._ratio_done = False
        self._roll = {"sd_ay": 0.0, "n": 0, "done": False, "ss": 0.0, "aa": 0.0}
        self._rate = {"pq": 0.0, "qq": 0.0, "pp": 0.0, "n": 0, "done": False}
        self._vx_negative = False
        self._gains: list[np.ndarray] = []
        self._n_gains = 0
        self._gain_done = False

    @property
    def errors(self) -> list[Finding]:
        """The error findings so far."""
        return [f for f in self.findings if f.severity == "error"]

    @property
    def warnings(self) -> list[Finding]:
        """The warning findings so far."""
        return [f for f in self.findings if f.severity == "warning"]

    @property
    def window_done(self) -> bool:
        """Whether the clock and magnitude checks have decided (the log's start seen)."""
        return self._window_done

    def feed(self, chunk: pd.DataFrame) -> list[Finding]:
        """Check the next chunk.

        Parameters
        ----------
        chunk : pandas.DataFrame
            Normalised (SI, ``t`` increasing), following the previous chunk.

        Returns
        -------
        list of Finding
            The findings this chunk added.
        """
        before = len(self.findings)
        if not self._window_done:
            self._window.append(chunk)
            self._window_rows += len(chunk)
            if self._window_rows >= WINDOW_ROWS:
                self._judge_window()
        self._relations(chunk)
        return self.findings[before:]

    def finish(self) -> list[Finding]:
        """Decide what is left at the end of the log.

        Returns
        -------
        list of Finding
            The findings this added.
        """
        before = len(self.findings)
        if not self._window_done:
            self._judge_window()
        if not self._roll["done"] and self._roll["n"] >= STEADY_MIN * 2:
            self._judge_roll()
        if not self._ratio_done and self._n_angles >= STEADY_MIN:
            self._judge_ratio()
        if not self._gain_done and self._n_gains >= 30:
            self._judge_gain()
        if not self._rate["done"] and self._rate["n"] >= STEADY_MIN:
            self._judge_rate()
        return self.findings[before:]

    # --- the log's start: clock and magnitudes -------------------------------------------

    def _judge_window(self) -> None:
        self._window_done = True
        if not self._window:
            return
        w = pd.concat(self._window, ignore_index=True).iloc[:WINDOW_ROWS]
        self._window = []
        self._clock(w["t"].to_numpy(dtype=float))
        for col in w.columns:
            if col.startswith("meas_"):
                self._magnitude(col, np.abs(w[col].to_numpy(dtype=float)))
        if "meas_vx" in w.columns:
            vx = w["meas_vx"].to_numpy(dtype=float)
            moving = vx[np.isfinite(vx) & (np.abs(vx) > 2.0)]
            # driving backwards for most of the log's start, fast: a sign slip (reversing is slow)
            if moving.size >= 50 and np.mean(moving < 0) > 0.9 and np.median(moving) < -4.0:
                self.findings.append(
                    Finding(
                        "error",
                        "meas_vx",
                        "magnitude",
                        f"negative in {np.mean(moving < 0):.0%} of {moving.size} moving samples "
                        f"(median {_g(float(np.median(moving)))} m/s): backwards at speed",
                        "sign = -1 for meas_vx",
                    )
                )
                self._vx_negative = True

    def _clock(self, t: np.ndarray) -> None:
        if t.size < 2:
            return
        dt = float(np.median(np.diff(t)))
        declared = self.units.get("t")
        shown = f"the median sample interval is {_g(dt)} s ({_g(1 / dt)} Hz)"
        if dt > SLOW_DT_S[0]:
            fix = "declare the clock's unit"
            for unit, factor in (("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
                if 1e-4 <= dt * factor <= SLOW_DT_S[0]:
                    rate = 1 / (dt * factor)
                    if declared in (None, "s", "si"):
                        fix = f"--unit t={unit} (a clock in {unit} read as s: {_g(rate)} Hz in {unit})"
                    break
            severity = "error" if dt > SLOW_DT_S[1] else "warning"
            self.findings.append(Finding(severity, "t", "clock", f"{shown}, too slow for a vehicle log", fix))
        elif dt < FAST_DT_S[0]:
            fix = "check the clock's unit"
            if declared in ("ms", "us", "ns"):
                scale = {"ms": 1e-3, "us": 1e-6, "ns": 1e-9}[declared]
                fix = f"drop --unit t={declared} (the clock is in s: {_g(dt / scale)} s a sample)"
            severity = "error" if dt < FAST_DT_S[1] else "warning"
            self.findings.append(Finding(severity, "t", "clock", f"{shown}, too fast for a vehicle log", fix))

    def _magnitude(self, col: str, a: np.ndarray) -> None:
        a = a[np.isfinite(a)]
        if a.size < 10:
            return
        high = float(np.percentile(a, 99))
        if col == "meas_vx":
            med = float(np.median(a))
            if med > SPEED_MEDIAN[0]:
                severity = "error" if med > SPEED_MEDIAN[1] else "warning"
                declared = self.units.get(col)
                fix = "--unit meas_vx=km/h (or mph)" if declared in (None, "m/s", "si") else "check its unit"
                self.findings.append(
                    Finding(
                        severity,
                        col,
                        "magnitude",
                        f"median speed {_g(med)} m/s ({_g(med * 3.6)} km/h) over the log's first "
                        f"{a.size} samples",
                        fix,
                    )
                )
            return
        if col in SUSPENSIONS:
            if high > SUSP_LIMIT[0]:
                severity = "error" if high > SUSP_LIMIT[1] else "warning"
                self.findings.append(
                    Finding(
                        severity,
                        col,
                        "magnitude",
                        f"deflection reaches {_g(high)} m (99th percentile)",
                        f"--unit {col}=mm",
                    )
                )
            return
        limit = HIGH_WARN.get(col)
        if limit is not None and high > limit:
            fix = {
                "meas_ay": "check its unit (m/s^2 declared as g?)",
                "meas_handwheel": "--unit meas_handwheel=deg",
            }.get(col, f"--unit {col}=deg/s")
            self.findings.append(
                Finding("warning", col, "magnitude", f"reaches {_g(high)} in SI (99th percentile)", fix)
            )

    # --- the relations between channels, over the whole log ------------------------------

    def _relations(self, chunk: pd.DataFrame) -> None:
        need = ("t", "meas_vx", "meas_ay", "meas_yaw_rate")
        has_ratio = all(c in chunk.columns for c in need) and not self._ratio_done
        has_susp = all(c in chunk.columns for c in SUSPENSIONS) and "meas_ay" in chunk.columns
        has_gain = (
            all(c in chunk.columns for c in ("meas_vx", "meas_yaw_rate", "meas_handwheel"))
            and not self._gain_done
        )
        if not (has_ratio or has_gain or (has_susp and not (self._roll["done"] and self._rate["done"]))):
            return
        w = self._smoothed(chunk)
        if w is None:
            return
        if has_ratio:
            self._ratio_samples(w)
        if has_gain:
            self._gain_samples(w)
        if has_susp:
            self._suspension_samples(w)

    def _smoothed(self, chunk: pd.DataFrame) -> SmoothedChunk | None:
        """The chunk after the previous chunk's tail, smoothed over 0.1 s (None: too few rows);
        keeps this chunk's tail for the next."""
        tail = self._tail
        keep = [c for c in chunk.columns if c in ("t", "road_bank") or c.startswith("meas_")]
        data = chunk[keep] if tail is None else pd.concat([tail, chunk[keep]], ignore_index=True)
        skip = 0 if tail is None else len(tail)
        self._tail = data.iloc[-20:].reset_index(drop=True)
        t = data["t"].to_numpy(dtype=float)
        if t.size < 5:
            return None
        dt = float(np.median(np.diff(t)))
        n = max(1, min(int(round(0.1 / dt)) if dt > 0 else 1, 9))  # 0.1 s of smoothing, at most 9 samples
        if t.size < 2 * n + 2:  # too few rows to smooth (a tiny chunk): the tail carries them on
            return None
        # away from both edges of the smoothing: the rows the previous chunk left at its end
        # (within n of it) are judged here, where the tail gives them their neighbours
        inner = slice(n if tail is None else skip - n, len(t) - n)
        return SmoothedChunk(data, t, n, inner)

    def _ratio_samples(self, w: SmoothedChunk) -> None:
        """Accumulate the quasi-steady cornering samples of a_y against v_x r."""
        a = w.col("meas_ay")
        if "road_bank" in w.data.columns:  # a known bank: the accelerometer reads g sin(bank) too
            a = a - GRAVITY * np.sin(w.col("road_bank"))
        b = w.col("meas_vx") * w.col("meas_yaw_rate")
        ad, bd = w.deriv(a), w.deriv(b)
        strong = np.maximum(np.abs(a), np.abs(b)) > 2.0
        # quasi-steady: both change by less than their own size in a second
        steady = (np.abs(ad) < np.abs(a)) & (np.abs(bd) < np.abs(b))
        moving = w.col("meas_vx") > 3.0
        sel = (strong & steady & moving & w.valid("meas_vx", "meas_ay", "meas_yaw_rate"))[w.inner]
        x, y = a[w.inner][sel], b[w.inner][sel]
        with np.errstate(all="ignore"):
            angle = np.arctan(x / y)
        good = np.isfinite(angle)
        x, y, angle = x[good], y[good], angle[good]
        if angle.size:
            self._angles.append(angle)
            self._n_angles += angle.size
            for i, band in enumerate((RATIO_OK, RATIO_WARN)):
                lo = np.minimum(band[0] * y, band[1] * y)
                hi = np.maximum(band[0] * y, band[1] * y)
                off = np.maximum(np.maximum(lo - x, x - hi), 0.0)
                # the bank's offset explains a shortfall only down to a quarter of v_x r:
                # below that, a slip (g, km/h) is the likelier story
                floor = (x * y > 0) & (np.abs(x) >= RATIO_FLOOR * np.abs(y))
                self._explained[i] += int(((off == 0) | ((off <= BANK_TOLERANCE) & floor)).sum())
        if self._n_angles >= STEADY_SAMPLES:
            self._judge_ratio()

    def _gain_samples(self, w: SmoothedChunk) -> None:
        """Accumulate the steering samples of the yaw rate against v_x times the handwheel."""
        vx, hw = w.col("meas_vx"), w.col("meas_handwheel")
        ok = w.valid("meas_vx", "meas_yaw_rate", "meas_handwheel")
        sel = ((np.abs(hw) > 0.1) & (vx > 3.0) & ok)[w.inner]
        with np.errstate(all="ignore"):
            gain = w.col("meas_yaw_rate")[w.inner][sel] / (vx[w.inner][sel] * hw[w.inner][sel])
        gain = gain[np.isfinite(gain)]
        if gain.size:
            self._gains.append(gain)
            self._n_gains += gain.size
        if self._n_gains >= 2 * STEADY_SAMPLES:
            self._judge_gain()

    def _suspension_samples(self, w: SmoothedChunk) -> None:
        """Accumulate the suspensions' roll against a_y and its rate against the roll-rate gyro."""
        s = [w.col(c) for c in SUSPENSIONS]
        sd = (s[1] + s[2] - s[0] - s[3]) / 2  # right side compressed minus left: the roll's sign
        ay = w.col("meas_ay")
        r = self._roll
        if not r["done"]:
            sel = ((np.abs(ay) > 1.0) & w.valid("meas_ay", *SUSPENSIONS))[w.inner]
            x, y = sd[w.inner][sel], ay[w.inner][sel]
            r["sd_ay"] += float(np.sum(x * y))
            r["ss"] += float(np.sum(x * x))
            r["aa"] += float(np.sum(y * y))
            r["n"] += int(sel.sum())
            if r["n"] >= STEADY_SAMPLES:
                self._judge_roll()
        if "meas_roll_rate" in w.data.columns and not self._rate["done"]:
            q = w.deriv(sd)
            p = w.col("meas_roll_rate")
            smax = np.max(np.abs(np.vstack(s)), axis=0)
            # before any lift-off (the suspensions near static) and rolling
            ok = w.valid("meas_roll_rate", *SUSPENSIONS)
            sel = ((np.abs(q) > 0.02) & (smax < 0.03) & ok)[w.inner]
            x, y = q[w.inner][sel], p[w.inner][sel]
            g = self._rate
            g["pq"] += float(np.sum(x * y))
            g["qq"] += float(np.sum(x * x))
            g["pp"] += float(np.sum(y * y))
            g["n"] += int(sel.sum())
            if g["n"] >= 50:
                self._judge_rate()

    def _judge_ratio(self) -> None:
        self._ratio_done = True
        angle = np.concatenate(self._angles)
        self._angles = []
        k = math.tan(float(np.median(angle)))
        ok, warn = (n / angle.size for n in self._explained)
        evidence = (
            f"in {angle.size} samples of quasi-steady cornering meas_ay / (meas_vx x meas_yaw_rate) "
            f"is {_g(k)} (about 0.6-1.1 when the units are right; {ok:.0%} of the samples fit "
            f"{RATIO_OK[0]:g}-{RATIO_OK[1]:g} with a road bank up to 6 deg)"
        )
        if ok >= EXPLAINED_OK:
            return
        if RATIO_OK[0] <= k <= RATIO_OK[1]:
            self.findings.append(
                Finding(
                    "warning",
                    "meas_ay/meas_vx/meas_yaw_rate",
                    "ay_vs_vx_yaw",
                    evidence + ": scattered",
                    "check their units and signs, or give the road's bank (road_bank)",
                )
            )
            return
        if k < 0:
            roll = self._roll_sign()
            if self._vx_negative:
                return  # said already: the speed's sign
            if roll == "ay":
                what, fix = "meas_ay", "sign = -1 for meas_ay (its sign disagrees with the yaw and the roll)"
            elif roll == "yaw":
                what, fix = "meas_yaw_rate", "sign = -1 for meas_yaw_rate (the roll agrees with meas_ay)"
            else:
                what, fix = "meas_ay/meas_yaw_rate", "sign = -1 for meas_ay or meas_yaw_rate (one is flipped)"
            severity = "error" if warn < EXPLAINED_WARN else "warning"
            self.findings.append(Finding(severity, what, "ay_vs_vx_yaw", evidence + ": a sign", fix))
            return
        severity = "error" if warn < EXPLAINED_WARN else "warning"
        k_pos = max(k, 1e-9)  # a ratio of 0 (a channel stuck at zero) ranks as the smallest slip

        def distance(cause):
            return abs(math.log(k_pos / (cause[2] * _TYPICAL_RATIO)))

        ranked = sorted(_RATIO_CAUSES, key=distance)
        best = ranked[0]
        causes = [best]
        if distance(ranked[1]) < distance(best) + 0.4:
            causes.append(ranked[1])
        what = " or ".join(c[1] for c in causes)
        fix = " or ".join(c[3] for c in causes)
        channel = "/".join(dict.fromkeys(c[0] for c in causes))
        self.findings.append(Finding(severity, channel, "ay_vs_vx_yaw", f"{evidence}: {what}?", fix))

    def _judge_gain(self) -> None:
        """The yaw rate against speed x handwheel: the steering's gain, 1/(ratio x wheelbase)."""
        self._gain_done = True
        gain = np.concatenate(self._gains)
        self._gains = []
        g = float(np.median(gain))
        if STEER_GAIN_OK[0] <= g <= STEER_GAIN_OK[1]:
            return
        evidence = (
            f"over {gain.size} samples of steering meas_yaw_rate / (meas_vx x meas_handwheel) is "
            f"{_g(g)} 1/m (1 / (steering ratio x wheelbase), about 0.005-0.02 when the units are right)"
        )
        if g < 0:
            severity = "error" if g < -STEER_GAIN_WARN[0] else "warning"
            fix = "sign = -1 for meas_handwheel (positive left) or meas_yaw_rate"
            self.findings.append(
                Finding(severity, "meas_handwheel/meas_yaw_rate", "yaw_vs_steer", evidence, fix)
            )
            return
        severity = "error" if not (STEER_GAIN_WARN[0] <= g <= STEER_GAIN_WARN[1]) else "warning"
        if g < STEER_GAIN_OK[0]:
            what = "a yaw rate in rad/s declared as deg/s, or a handwheel in deg read as rad?"
            fix = "drop the yaw rate's unit deg/s, or --unit meas_handwheel=deg"
        else:
            what = "a yaw rate in deg/s read as rad/s, or a handwheel in rad declared as deg?"
            fix = "--unit meas_yaw_rate=deg/s, or drop the handwheel's unit deg"
        self.findings.append(
            Finding(severity, "meas_yaw_rate/meas_handwheel", "yaw_vs_steer", f"{evidence}: {what}", fix)
        )

    def _roll_sign(self) -> str | None:
        """``ay`` when the suspensions' roll disagrees with meas_ay's sign, ``yaw`` when it
        agrees, None without the evidence."""
        r = self._roll
        if r["n"] < 30 or r["ss"] <= 0 or r["aa"] <= 0:
            return None
        corr = r["sd_ay"] / math.sqrt(r["ss"] * r["aa"])
        return "ay" if corr < -0.7 else "yaw" if corr > 0.7 else None

    def _judge_roll(self) -> None:
        r = self._roll
        r["done"] = True
        if r["ss"] <= 0 or r["aa"] <= 0:
            return
        corr = r["sd_ay"] / math.sqrt(r["ss"] * r["aa"])
        if corr < -0.7:
            self.findings.append(
                Finding(
                    "error",
                    "meas_susp_*/meas_ay",
                    "roll_vs_ay",
                    f"the body rolls inward: the suspensions' roll and meas_ay correlate at {corr:.2f} over "
                    f"{r['n']} samples of cornering (outward, positive, when the signs are right)",
                    "check the suspensions' sign and sides, or meas_ay's sign (both meas_ay and "
                    'meas_yaw_rate flipped: an FRD IMU, frame.imu = "frd")',
                )
            )

    def _judge_rate(self) -> None:
        g = self._rate
        g["done"] = True
        if g["qq"] <= 0 or g["pp"] <= 0:
            return
        corr = g["pq"] / math.sqrt(g["qq"] * g["pp"])
        k = g["pq"] / g["qq"]
        base = (
            f"against the suspensions' roll rate over {g['n']} samples meas_roll_rate has the "
            f"ratio {_g(k)} and correlation {corr:.2f} (about 1 and 1 when the units and sign are right)"
        )
        if corr < -0.8:
            self.findings.append(
                Finding("error", "meas_roll_rate", "roll_rate", base, "sign = -1 for meas_roll_rate")
            )
        elif corr > 0.8 and k > 8.0:
            self.findings.append(
                Finding(
                    "error",
                    "meas_roll_rate",
                    "roll_rate",
                    base + ": deg/s read as rad/s?",
                    "--unit meas_roll_rate=deg/s",
                )
            )
        elif corr > 0.8 and k < 0.06:
            self.findings.append(
                Finding(
                    "error",
                    "meas_roll_rate",
                    "roll_rate",
                    base + ": rad/s declared as deg/s?",
                    "drop its unit deg/s (it is rad/s)",
                )
            )


def check_table(df: pd.DataFrame, units: dict[str, str] | None = None) -> list[Finding]:
    """Check a whole normalised log at once.

    Parameters
    ----------
    df : pandas.DataFrame
        The log (SI, our column names).
    units : dict, optional
        The units the user declared, to word the fixes.

    Returns
    -------
    list of Finding
    """
    check = PlausibilityCheck(units)
    check.feed(df)
    check.finish()
    return check.findings
