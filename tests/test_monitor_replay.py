"""The monitor's statuses, sample by sample, against a replay recorded before the monitor was
split into a package (issue 10): the refactor must not move a figure.

Regenerate (only when a change is meant to move the figures, and say so in the commit):
``python tests/test_monitor_replay.py``.

Issue 26 latched the alerts (``MonitorSettings.alert_hold``, ``alert_lift_margin``): the
``level`` column is the latched level, ``raw_level`` the one before the latch, which is the
``level`` column recorded before (the regeneration refuses to write a ``raw_level`` that
differs from an old file's ``level``), and ``lift_side`` the side each alert names. The
samples whose level the latch changed (all held alerts through the fishhook's reversal lull,
before the lift at 2.17 s; no first alert moved):

- default, file_cg: 1.57-1.64 s caution -> warning, 1.65-1.86 s none -> warning (30);
- separated: 1.51-1.69 s caution -> warning, 1.70-1.75 s none -> warning (25);
- degraded: 1.33-1.36 s none -> caution, 1.53-1.63 s caution -> warning, 1.64-1.66 s
  none -> warning, 1.67-1.91 s caution -> warning (43);
- known_bank: 1.65-1.83 s none -> warning, 1.84-1.86 s caution -> warning (22).

Issue 25 (deliverable 3) added the lift margin (``MonitorSettings.lift_margin``), off by
default: the fixtures are unchanged. A change meant to move the raw level regenerates with
``python tests/test_monitor_replay.py --raw-level-moves``, which prints the changed spans.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rollover import load_vehicle
from rollover.jobs.log_run import SAMPLE_VEHICLE, read_sample
from rollover.monitor import MonitorSettings, RolloverMonitor, replay, run_over

DATA = Path(__file__).parent / "data"
EVERY = 10  # the continuous columns are kept every 10th sample, the discrete ones every sample
EVERY_SAMPLE = ["t", "level", "raw_level", "lift_side", "probability", "dropout"]
SAMPLED = ["roll", "roll_rate", "ay", "ltr", "ttr", "time_to_lift", "peak_ltr", "bank", "cg_height"]


def _degraded(log: pd.DataFrame) -> pd.DataFrame:
    """The sample log with a NaN burst, a stuck gyro, an out-of-range reading and a dropout."""
    log = log.copy()
    log.loc[50:60, "meas_ay"] = np.nan
    log.loc[80:160, "meas_roll_rate"] = log.loc[80, "meas_roll_rate"]
    log.loc[100:103, "meas_susp_fl"] = 5.0
    log.loc[200:210, "meas_handwheel"] = np.nan
    return log.drop(index=range(30, 90)).reset_index(drop=True)  # a 0.6 s gap: the observer restarts


CONFIGS = {
    "default": (lambda log: log, {}),
    "separated": (lambda log: log, {"observer": "separated", "steer_extrapolation": 0.2, "method": "rk4"}),
    "degraded": (_degraded, {"sigma_per_update": 3}),
    "file_cg": (lambda log: log, {"cg_height_online": False}),
    "known_bank": (lambda log: log, {"bank": 0.03, "model": "yaw-roll"}),
}


LOOSE = {"separated"}  # compared to a tolerance, see test_replay_matches_the_recording


def _replay(name: str, **changes) -> pd.DataFrame:
    prepare, settings = CONFIGS[name]
    settings = {**settings, **changes}
    out = replay(prepare(read_sample()), load_vehicle(SAMPLE_VEHICLE), MonitorSettings(**settings))
    keep = out[EVERY_SAMPLE + SAMPLED].copy()
    keep.loc[np.arange(len(keep)) % EVERY != 0, SAMPLED] = np.nan
    return keep


def _path(name: str) -> Path:
    return DATA / f"monitor_replay_{name}.csv"


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_replay_matches_the_recording(name):
    """Every status, sample by sample, as recorded: levels and probabilities at every sample,
    the estimate, predictions, bank and CG height at every 10th, to rounding."""
    recorded = pd.read_csv(_path(name))
    now = _replay(name)
    assert len(now) == len(recorded)
    if name in LOOSE:
        # the separated observer's fast-math kernels round differently when compiled fresh than
        # when loaded from the cache (about 1e-10, grown by the rollover to 1e-4): same to a tolerance
        for col in ("level", "raw_level"):
            levels = (now[col].to_numpy() == recorded[col].to_numpy()).mean()
            assert levels >= 0.99, f"{col} agrees in {levels:.1%} of the samples"
        for col in SAMPLED:
            np.testing.assert_allclose(
                now[col].to_numpy(dtype=float),
                recorded[col].to_numpy(dtype=float),
                rtol=1e-3,
                atol=1e-5,
                err_msg=col,
            )
        return
    for col in ("level", "raw_level", "lift_side"):
        assert now[col].tolist() == recorded[col].tolist(), col
    # fast-math kernels compiled on another CPU round differently in the last bits (seen: 4e-9
    # relative in the online CG's fixture); a behaviour change moves these by far more
    for col in ["probability", "dropout", *SAMPLED]:
        np.testing.assert_allclose(
            now[col].to_numpy(dtype=float),
            recorded[col].to_numpy(dtype=float),
            rtol=1e-6,
            atol=1e-9,
            err_msg=col,
        )


@pytest.mark.parametrize("name", sorted(set(CONFIGS) - LOOSE))
def test_without_the_latch_the_level_is_the_one_recorded_before_it(name):
    """``alert_hold = 0`` turns the latch off: the level is then the raw level, sample for
    sample the ``level`` recorded before the latch (kept as ``raw_level``); the latch only
    holds alerts, so it never lowers a level nor moves a first alert."""
    recorded = pd.read_csv(_path(name))
    off = _replay(name, alert_hold=0.0)
    assert off["level"].tolist() == recorded["raw_level"].tolist()
    assert off["raw_level"].tolist() == recorded["raw_level"].tolist()
    rank = {"none": 0, "caution": 1, "warning": 2}
    latched = recorded["level"].map(rank).to_numpy()
    raw = recorded["raw_level"].map(rank).to_numpy()
    assert (latched >= raw).all()
    for tier in (1, 2):
        assert np.argmax(latched >= tier) == np.argmax(raw >= tier)


def _fan() -> pd.DataFrame:
    """The fan at the first warning of the sample: every 20th point of each trajectory."""
    mon = RolloverMonitor(load_vehicle(SAMPLE_VEHICLE))
    run_over(mon, read_sample())
    rows = []
    for k, (t, roll) in enumerate([mon.fan["nominal"], *mon.fan["members"]]):
        for i in range(0, len(roll), 20):
            rows.append((k, mon.fan["t0"], t[i], roll[i]))
    return pd.DataFrame(rows, columns=["member", "t0", "t", "roll"])


def test_fan_matches_the_recording():
    """The predicted roll fan at the first warning (nominal, then the 8 members), as recorded."""
    recorded = pd.read_csv(DATA / "monitor_fan_default.csv")
    now = _fan()
    assert len(now) == len(recorded)
    for col in recorded.columns:
        np.testing.assert_allclose(
            now[col].to_numpy(dtype=float), recorded[col].to_numpy(dtype=float), rtol=1e-6, atol=1e-9
        )


def _spans(t: pd.Series, old: pd.Series, new: pd.Series) -> list[str]:
    """The runs of consecutive samples whose value changed, as 't0-t1 s old -> new (n)'."""
    out, k, n = [], 0, len(t)
    changed = (old.to_numpy() != new.to_numpy()).tolist()
    while k < n:
        if not changed[k]:
            k += 1
            continue
        j = k
        while (
            j + 1 < n and changed[j + 1] and old.iloc[j + 1] == old.iloc[k] and new.iloc[j + 1] == new.iloc[k]
        ):
            j += 1
        out.append(f"{t.iloc[k]:.2f}-{t.iloc[j]:.2f} s {old.iloc[k]} -> {new.iloc[k]} ({j - k + 1})")
        k = j + 1
    return out


if __name__ == "__main__":  # pragma: no cover
    import sys

    # a change meant to move the raw level too (the predictor's lift, issue 25's lift margin):
    # ``python tests/test_monitor_replay.py --raw-level-moves``; the changes are printed
    raw_moves = "--raw-level-moves" in sys.argv[1:]
    for key in CONFIGS:
        new = _replay(key)
        if _path(key).exists():
            old = pd.read_csv(_path(key))
            before = old["raw_level"] if "raw_level" in old.columns else old["level"]
            same = (new["raw_level"].to_numpy() == before.to_numpy()).mean()
            # the raw level is the level before the latch: it must not move (the loose config
            # to its tolerance) unless the change is meant to move it
            ok = raw_moves or same == 1.0 or (key in LOOSE and same >= 0.99)
            assert ok, f"{key}: raw level moved ({same:.1%})"
            for col in ("raw_level", "level", "lift_side"):
                print(f"{key} {col}:", "; ".join(_spans(new["t"], old[col], new[col])) or "unchanged")
        new.to_csv(_path(key), index=False)
        print("wrote", _path(key))
    _fan().to_csv(DATA / "monitor_fan_default.csv", index=False)
