"""Tune the monitor's alerts on a tuning set of its own (not the default battery's seeds).

Run: python tools/analysis/tune_monitor.py [--quick] [--cache PATH] [--json]

The set: tall_suv and thesis, fishhook and J-turn on a flat road (a combination that never
rolls over below 144 km/h is left out), sensor seeds 101-103, entry speeds at 0.85, 0.93,
0.98, 1.02, 1.08 of each combination's critical speed, each with and without model
mismatch (``rollover.physics.mismatch.draw`` with the run's seed), plus the normal-driving scenarios
(``rollover.evaluation.normal_driving``) for both vehicles, with mismatch. Every run is simulated once
and the monitor variants are run on the same log:

- ``held``: the held handwheel only (the thesis's predictor, today's monitor);
- ``continuations``: the driver model's continuations weighted into the probabilities;
- ``reachable``: the held handwheel, plus the reachable-set bound for caution;
- ``both``: continuations and the reachable-set bound (the defaults);
- ``both, stiffness prior``: the same with a roll-stiffness prior of 10 % in the ensemble.

Every sample's probabilities and reachable-set bound are kept, so the thresholds are swept
afterwards without running the monitor again (the levels have no memory). Printed per
variant and threshold: tip-up detection, rollover warned before lift, lead time median and
5th percentile, nuisance rate (no-lift runs), over-warning rate, normal-driving alerts, and
the Brier scores of the rollover (lift) probability against "rollover (lift) within the
horizon from the sample", over the samples before the rollover.
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from rollover import load_vehicle, simulate
from rollover.estimation import signals as S
from rollover.evaluation import Battery, critical_speed
from rollover.evaluation import normal_driving as ND
from rollover.evaluation.scoring import brier_score, judge_run
from rollover.monitor import MonitorSettings, RolloverMonitor
from rollover.physics.mismatch import MismatchSpec, draw
from rollover.physics.road import Road
from rollover.physics.sensors import with_measurements
from rollover.standards.procedures import build

VEHICLES = ("tall_suv", "thesis")
MANEUVERS = ("fishhook", "j-turn")
SEEDS = (101, 102, 103)
FACTORS = (0.85, 0.93, 0.98, 1.02, 1.08)
VARIANTS = {
    "held": {"continuations": False, "reachable_caution": False},
    "both, stiffness prior": {"continuations": True, "reachable_caution": True, "roll_stiffness_std": 0.1},
    "continuations": {"continuations": True, "reachable_caution": False},
    "reachable": {"continuations": False, "reachable_caution": True},
    "both": {"continuations": True, "reachable_caution": True},
}
CAUTION_Q = (0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 1.0)
WARNING_Q = (0.25, 0.5, 0.75, 0.9)
REACH_T = (0.25, 0.5, 0.75, 1.0)


def monitor_series(vehicle, log, settings: dict) -> dict:
    """Run one monitor variant over a log and keep every sample's figures."""
    mon = RolloverMonitor(vehicle, MonitorSettings.from_dict({**settings, "record": 0}))
    t = log["t"].to_numpy(dtype=float)
    z_all = S.measurement_matrix(log)
    out = {k: np.empty(len(t)) for k in ("p_roll", "p_lift", "reach")}
    for k in range(len(t)):
        s = mon.update(float(t[k]), z_all[k])
        out["p_roll"][k], out["p_lift"][k], out["reach"][k] = (
            s.probability,
            s.probability_lift,
            s.reachable_time_to_lift,
        )
    out["t"] = t
    return out


def simulate_run(nominal, truth, man, speed, road, seed, mounting, duration) -> tuple:
    res = simulate(truth, man, speed, road, duration=duration, dt=1e-3, record_every=10)
    log = with_measurements(res.table, seed=seed, mounting=mounting)
    meas = log[["t", *[c for c in log.columns if c.startswith("meas_")]]]
    return meas, res.events["two_wheel_lift"], res.events["rollover"]


def build_set(quick: bool) -> list[dict]:
    """Every run's truth and monitor series."""
    battery = Battery()
    seeds = SEEDS[:1] if quick else SEEDS
    runs = []
    spec = MismatchSpec()
    for vname in VEHICLES:
        nominal = load_vehicle(vname)
        for mname in MANEUVERS:
            vc = critical_speed(nominal, mname, 0.0, battery)
            if vc is None:
                print(f"  {vname} / {mname}: no rollover below {battery.max_speed * 3.6:.0f} km/h, left out")
                continue
            for f in FACTORS:
                speed = f * vc
                man = build(mname, nominal, speed)
                for seed in seeds:
                    for mismatched in (False, True):
                        d = draw(nominal, spec, seed) if mismatched else None
                        truth = d.vehicle(nominal) if d else nominal
                        mounting = d.mounting() if d else None
                        runs.append(
                            {
                                "kind": "maneuver",
                                "vehicle": vname,
                                "maneuver": mname,
                                "factor": f,
                                "seed": seed,
                                "mismatch": mismatched,
                                "args": (nominal, truth, man, speed, Road.flat(), seed, mounting, 6.0),
                            }
                        )
        scen = ND.scenarios()
        for sc in scen[::2] if quick else scen:
            d = draw(nominal, spec, 101)
            runs.append(
                {
                    "kind": "normal",
                    "vehicle": vname,
                    "maneuver": sc.name,
                    "factor": math.nan,
                    "seed": 101,
                    "mismatch": True,
                    "args": (
                        nominal,
                        d.vehicle(nominal),
                        ND.build(nominal, sc),
                        sc.speed,
                        sc.road,
                        101,
                        d.mounting(),
                        sc.duration,
                    ),
                }
            )
    out = []
    t0 = time.perf_counter()
    for i, run in enumerate(runs):
        args = run.pop("args")
        log, lift, roll = simulate_run(*args)
        run["lift"], run["rollover"] = lift, roll
        run["series"] = {name: monitor_series(args[0], log, kw) for name, kw in VARIANTS.items()}
        out.append(run)
        print(f"  run {i + 1}/{len(runs)} {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    return out


def first_time(t: np.ndarray, flag: np.ndarray) -> float | None:
    idx = np.flatnonzero(flag)
    return float(t[idx[0]]) if idx.size else None


def score(runs: list[dict], variant: str, qc: float, qw: float, reach_t: float | None, horizon=2.0) -> dict:
    """The figures of one variant at one set of thresholds."""
    judged = {"maneuver": [], "normal": []}
    p_all, o_all, pl_all, ol_all = [], [], [], []
    for run in runs:
        s = run["series"][variant]
        t = s["t"]
        caution = s["p_lift"] >= qc
        if reach_t is not None:
            caution |= s["reach"] <= reach_t
        warning = s["p_roll"] >= qw
        fw = first_time(t, warning)
        fc = first_time(t, caution | warning)
        j = judge_run(run["lift"], run["rollover"], fc, fw)
        judged[run["kind"]].append((run, j))
        end = run["rollover"] if run["rollover"] is not None else math.inf
        keep = t < end
        roll_t = run["rollover"] if run["rollover"] is not None else math.inf
        lift_t = run["lift"] if run["lift"] is not None else math.inf
        p_all.append(s["p_roll"][keep])
        o_all.append((roll_t > t[keep]) & (roll_t <= t[keep] + horizon))
        before_lift = t < lift_t  # after the lift, "lift within the horizon" is moot
        pl_all.append(s["p_lift"][before_lift])
        ol_all.append(lift_t <= t[before_lift] + horizon)
    man = judged["maneuver"]

    def rate(rows, key, cond):
        sel = [getattr(j, key) for r, j in rows if cond(r, j)]
        return (float(np.mean(sel)) if sel else math.nan), len(sel)

    out = {}
    for label, cond in (
        ("all", lambda r, j: True),
        ("nominal", lambda r, j: not r["mismatch"]),
        ("mismatch", lambda r, j: r["mismatch"]),
    ):
        rows = [(r, j) for r, j in man if cond(r, j)]
        tip, n_lift = rate(rows, "tip_up_detected", lambda r, j: j.lifted)
        warned, n_roll = rate(rows, "rollover_warned_before_lift", lambda r, j: j.rolled_over)
        nuis, n_nolift = rate(rows, "nuisance", lambda r, j: not j.lifted)
        over, n_over = rate(rows, "over_warning", lambda r, j: j.lifted and not j.rolled_over)
        leads = np.array([j.lead_time for r, j in rows if j.lead_time is not None])
        out[label] = {
            "tip_up_detection_rate": tip,
            "rollover_warned_before_lift_rate": warned,
            "lead_time_median": float(np.median(leads)) if leads.size else math.nan,
            "lead_time_p5": float(np.percentile(leads, 5)) if leads.size else math.nan,
            "nuisance_rate": nuis,
            "over_warning_rate": over,
            "runs": len(rows),
            "lift_runs": n_lift,
            "rollover_runs": n_roll,
            "no_lift_runs": n_nolift,
            "nuisance_peak_factors": sorted(
                f"{r['vehicle']}/{r['maneuver']}/{r['factor']:g}" for r, j in rows if j.nuisance
            ),
        }
    out["normal_driving_alerts"] = int(sum(j.first_alert is not None for r, j in judged["normal"]))
    out["normal_driving_runs"] = len(judged["normal"])
    out["brier_score"] = brier_score(np.concatenate(p_all), np.concatenate(o_all))
    out["brier_score_lift"] = brier_score(np.concatenate(pl_all), np.concatenate(ol_all))
    return out


def line(variant, qc, qw, rt, f) -> str:
    a = f["all"]
    return (
        f"{variant:14s} qc={qc:<4g} qw={qw:<4g} reach={'-' if rt is None else f'{rt:g}':4s} "
        f"tip={a['tip_up_detection_rate']:.3f} warned={a['rollover_warned_before_lift_rate']:.3f} "
        f"(nom {f['nominal']['tip_up_detection_rate']:.2f}/{f['nominal']['rollover_warned_before_lift_rate']:.2f}"
        f" mis {f['mismatch']['tip_up_detection_rate']:.2f}/{f['mismatch']['rollover_warned_before_lift_rate']:.2f}) "
        f"lead={a['lead_time_median']:.2f}/{a['lead_time_p5']:.2f} nuis={a['nuisance_rate']:.3f} "
        f"over={a['over_warning_rate']:.2f} normal={f['normal_driving_alerts']}/{f['normal_driving_runs']} "
        f"brier={f['brier_score']:.3f}/{f['brier_score_lift']:.3f}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one seed, half the normal-driving scenarios")
    ap.add_argument(
        "--cache", type=Path, default=Path("tune_monitor.pkl"), help="the runs, reused if present"
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.cache.exists():
        runs = pickle.loads(args.cache.read_bytes())
    else:
        runs = build_set(args.quick)
        args.cache.write_bytes(pickle.dumps(runs))
    n_man = sum(r["kind"] == "maneuver" for r in runs)
    print(f"{n_man} maneuver runs, {len(runs) - n_man} normal-driving runs")
    results = []
    for variant in VARIANTS:
        reach_opts = (None, *REACH_T) if VARIANTS[variant]["reachable_caution"] else (None,)
        if "," in variant:
            reach_opts = reach_opts[:1] + reach_opts[1:2]
        for rt in reach_opts:
            for qc in CAUTION_Q:
                for qw in WARNING_Q:
                    if qw < qc and qc < 1.0:
                        continue
                    f = score(runs, variant, qc, qw, rt)
                    results.append({"variant": variant, "qc": qc, "qw": qw, "reach_t": rt, **f})
                    if not args.json:
                        print(line(variant, qc, qw, rt, f))
    d = MonitorSettings()
    chosen = score(runs, "both", d.caution_probability, d.warning_probability, d.reachable.horizon)
    if args.json:
        print(json.dumps({"sweep": results, "defaults": chosen}, default=str))
        return
    print("defaults (MonitorSettings()):")
    print(line("both", d.caution_probability, d.warning_probability, d.reachable.horizon, chosen))


if __name__ == "__main__":
    main()
