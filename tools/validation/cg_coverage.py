"""Does ``rollover estimate-cg``'s sigma cover the truth? Variants x drives x sensor sets (issue 26).

Run: python tools/validation/cg_coverage.py [--seeds N] [--first SEED] [--no-stiffness] [--maneuver turn|lane-change]
     [--monitor]
     (default: 12 seeds from 1, the roll-stiffness mismatch on, the steady turn; --monitor adds the
     monitor's online posterior over the same logs)

Each seed draws a truth from the thesis sedan the estimator is told about (1740 kg, 0.70 m): a
roof load uniform in 0-300 kg, 0.6 m above the CG (``rollover.physics.mismatch.MismatchDraw``: the CG
and the roll inertia move with it), a further CG shift uniform in +-8 cm and a roll-stiffness
factor uniform in 0.8-1.2 (the design notes' model mismatch; ``--no-stiffness``: 1). Each truth
drives

- ``turn``: a steady turn (40 deg of handwheel at 60 km/h for 14 s, about 4 m/s^2), at a held
  speed: no mass from the torques, no pitch;
- ``speed change + turn``: first straight accelerating and braking
  (``rollover.maneuvers.standard.accelerate_brake``), 5 s of gap, then the turn: the mass from the
  torques, the pitch from the suspension;

and each log is estimated with the suspension sensors (``--roll-source auto`` takes them) and
without them and the tilt channel (a production car: the IMU's accelerometer and gyros and the
wheel speed; the roll from the observer). The estimate is
:func:`rollover.monitor.log_cg_height.estimate_log_cg`, what ``rollover estimate-cg`` writes; the table
gives its final CG height and sigma against the truth, the coverage (the truth within 3 sigma)
over all runs and per kind, the RMS error and the median sigma relative to the truth's CG height
(a sigma that covers by being huge says nothing), and the same for the roll regression's own
reading (``cg_height_regression``, the sigma before this change).
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from rollover import simulate
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import Maneuver, profile
from rollover.monitor.log_cg_height import estimate_log_cg
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, KMH
from rollover.vehicle.record import Vehicle, load_vehicle

PRODUCTION_DROPS = ("meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl", "meas_tilt")
GAP_S = 5.0  # between the straight drive and the turn (the filters restart)


def draw_truth(nominal: Vehicle, seed: int, stiffness: bool = True) -> tuple[Vehicle, MismatchDraw]:
    """A truth of the coverage battery: a 0-300 kg roof load, a +-8 cm CG shift, a +-20 % roll stiffness.

    Parameters
    ----------
    nominal : Vehicle
        The vehicle the estimator is told about.
    seed : int
        The draw's seed.
    stiffness : bool
        Draw the roll-stiffness factor (else 1).

    Returns
    -------
    tuple
        The truth vehicle and the draw.
    """
    rng = np.random.default_rng(1000 + seed)
    payload = float(rng.uniform(0.0, 300.0))
    shift = float(rng.uniform(-0.08, 0.08))
    factor = float(rng.uniform(0.8, 1.2)) if stiffness else 1.0
    draw = MismatchDraw(payload=payload, payload_height=0.6, cg_shift=shift, roll_stiffness_factor=factor)
    return draw.vehicle(nominal), draw


def drive_log(truth: Vehicle, seed: int, speed_change: bool, maneuver: str = "turn") -> pd.DataFrame:
    """The sensor log of one drive of a truth (the truth columns kept beside the ``meas_*``).

    Parameters
    ----------
    truth : Vehicle
        The simulated vehicle.
    seed : int
        The sensors' seed.
    speed_change : bool
        Drive straight accelerating and braking before the turn.
    maneuver : str
        ``turn`` (a steady turn) or ``lane-change`` (three of ordinary driving's double lane changes).

    Returns
    -------
    pandas.DataFrame
    """
    from rollover.evaluation.normal_driving import sine_steer

    if maneuver == "turn":
        man, speed = M.constant_steer(40 * DEG, duration=14), 60 * KMH
    elif maneuver == "lane-change":  # three lane changes out and back, 1 s apart, 4.5 m/s^2 peak
        one = sine_steer(29.3 * DEG, 2.0, pause=1.0)
        t, v = one.steer
        period = t[-1] + 1.0
        times, idx = np.unique(np.concatenate([t + period * i for i in range(3)]), return_index=True)
        steer = profile(times, np.tile(v, 3)[idx])
        man, speed = (
            Maneuver("lane-change-x3", steer=steer, duration=3 * period + 2.0, speed_hold=True),
            80 * KMH,
        )
    else:
        raise ValueError(f"maneuver must be turn or lane-change, got {maneuver!r}")
    turn = simulate(truth, man, speed).table
    if not speed_change:
        return with_measurements(turn, seed=seed)
    # one set of sensors over both parts (the same biases, drifting on): the truths joined with a
    # gap, measured, and the gap's interpolated samples dropped
    drive = simulate(truth, M.accelerate_brake(), speed).table
    end = float(drive["t"].iloc[-1])
    turn = turn.assign(t=turn["t"] + end + GAP_S)
    log = with_measurements(pd.concat([drive, turn], ignore_index=True), seed=seed)
    t = log["t"].to_numpy()
    return log[(t <= end) | (t >= end + GAP_S)].reset_index(drop=True)


def run_case(nominal: Vehicle, seed: int, speed_change: bool, suspension: bool, **kw) -> dict:
    """One run of the battery: the final estimate against the truth.

    Parameters
    ----------
    nominal : Vehicle
        The vehicle file.
    seed : int
        The draw's and the sensors' seed.
    speed_change : bool
        With the straight accelerating and braking.
    suspension : bool
        With the suspension sensors (else a production car: no ``meas_susp_*``, no tilt channel).
    **kw
        ``stiffness`` (bool) for :func:`draw_truth`, ``maneuver`` for :func:`drive_log`.

    Returns
    -------
    dict
    """
    truth, draw = draw_truth(nominal, seed, kw.get("stiffness", True))
    log = drive_log(truth, seed, speed_change, kw.get("maneuver", "turn"))
    if not suspension:
        log = log.drop(columns=[c for c in PRODUCTION_DROPS if c in log.columns])
    est = estimate_log_cg(log, nominal)
    h = truth.body.cg_height
    final = est.iloc[-1]
    monitor = {}
    if kw.get("monitor", False):
        # the monitor's online estimate over the same log (its own priors, the torques as its inputs)
        from rollover.monitor import MonitorSettings, RolloverMonitor, run_over

        mon = RolloverMonitor(nominal, MonitorSettings())
        run_over(mon, log)
        post = mon.cg_tracker.posterior
        monitor = {"monitor_m": post.cg_height, "monitor_sigma_m": post.sigma}
    return {
        "seed": seed,
        "drive": ("speed change + " if speed_change else "") + kw.get("maneuver", "turn"),
        "sensors": "suspension" if suspension else "IMU + wheel speed",
        "payload_kg": draw.payload,
        "stiffness": draw.roll_stiffness_factor,
        "truth_m": h,
        "cg_m": float(final["cg_height"]),
        "sigma_m": float(final["cg_height_sigma"]),
        "regression_m": float(final["cg_height_regression"]),
        "regression_sigma_m": float(final["cg_height_regression_sigma"]),
        "mass_observed": est.attrs["mass_observed"],
        "roll_source": est.attrs["roll_source"],
        **monitor,
    }


def summarise(rows: pd.DataFrame) -> dict:
    """Coverage, RMS error and median sigma of a set of runs, for the combination and the regression.

    Parameters
    ----------
    rows : pandas.DataFrame
        :func:`run_case` rows.

    Returns
    -------
    dict
        ``runs``, ``coverage`` (share within 3 sigma), ``rms_error`` and ``median_sigma`` (relative
        to the truth), and the same prefixed ``regression_``.
    """
    out: dict = {"runs": len(rows)}
    kinds = [("", "cg_m", "sigma_m"), ("regression_", "regression_m", "regression_sigma_m")]
    if "monitor_m" in rows.columns:
        kinds.append(("monitor_", "monitor_m", "monitor_sigma_m"))
    for prefix, cg, sigma in kinds:
        err = (rows[cg] - rows["truth_m"]).to_numpy()
        out[f"{prefix}coverage"] = float(np.mean(np.abs(err) <= 3.0 * rows[sigma].to_numpy()))
        out[f"{prefix}rms_error"] = float(np.sqrt(np.mean((err / rows["truth_m"].to_numpy()) ** 2)))
        out[f"{prefix}median_sigma"] = float(np.median(rows[sigma] / rows["truth_m"]))
    return out


def battery(seeds, stiffness: bool = True, maneuver: str = "turn", monitor: bool = False) -> pd.DataFrame:
    """Every run of the battery: each seed's truth, with and without a speed change and suspension sensors.

    Parameters
    ----------
    seeds : iterable of int
        The draws.
    stiffness : bool
        Draw the roll-stiffness factor.
    maneuver : str
        The cornering maneuver (:func:`drive_log`).
    monitor : bool
        Also run the monitor's online estimate over each log (``monitor_m``, ``monitor_sigma_m``).

    Returns
    -------
    pandas.DataFrame
        One :func:`run_case` row a run.
    """
    nominal = load_vehicle("thesis")
    rows = [
        run_case(
            nominal, seed, speed_change, suspension, stiffness=stiffness, maneuver=maneuver, monitor=monitor
        )
        for seed in seeds
        for speed_change in (False, True)
        for suspension in (True, False)
    ]
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=12)
    parser.add_argument("--first", type=int, default=1)
    parser.add_argument("--no-stiffness", action="store_true")
    parser.add_argument("--maneuver", choices=("turn", "lane-change"), default="turn")
    parser.add_argument("--monitor", action="store_true", help="also the monitor's online estimate (slower)")
    args = parser.parse_args()
    seeds = range(args.first, args.first + args.seeds)
    rows = battery(seeds, stiffness=not args.no_stiffness, maneuver=args.maneuver, monitor=args.monitor)
    print(
        f"thesis sedan told 1740 kg / 0.700 m; roof load 0-300 kg, CG shift +-8 cm, roll stiffness "
        f"{'0.8-1.2' if not args.no_stiffness else '1'}; seeds {seeds.start}-{seeds.stop - 1}; {args.maneuver}\n"
    )
    print(
        "| seed | drive | sensors | payload [kg] | stiffness | truth [m] | estimate [m] | sigma [m] "
        "| error [%] | within 3 sigma | regression [m] | its sigma [m] | within 3 sigma |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows.itertuples():
        err = r.cg_m - r.truth_m
        err_r = r.regression_m - r.truth_m
        print(
            f"| {r.seed} | {r.drive} | {r.sensors} | {r.payload_kg:.0f} | {r.stiffness:.3f} | {r.truth_m:.3f} "
            f"| {r.cg_m:.3f} | {r.sigma_m:.3f} | {100 * err / r.truth_m:+.1f} "
            f"| {'yes' if abs(err) <= 3 * r.sigma_m else 'NO'} | {r.regression_m:.3f} | {r.regression_sigma_m:.3f} "
            f"| {'yes' if abs(err_r) <= 3 * r.regression_sigma_m else 'no'} |"
        )
    print(
        "\n| runs | kind | within 3 sigma | RMS error [%] | median sigma [% of CG] "
        "| regression within 3 sigma | its RMS error [%] | its median sigma [%] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    groups = [("all", rows)] + [
        (f"{d}, {s}", g) for (d, s), g in rows.groupby(["drive", "sensors"], sort=False)
    ]
    for name, g in groups:
        m = summarise(g)
        print(
            f"| {m['runs']} | {name} | {100 * m['coverage']:.0f} % | {100 * m['rms_error']:.1f} "
            f"| {100 * m['median_sigma']:.1f} | {100 * m['regression_coverage']:.0f} % "
            f"| {100 * m['regression_rms_error']:.1f} | {100 * m['regression_median_sigma']:.1f} |"
        )
    if args.monitor:
        print("\nThe monitor's online posterior (its own priors, MonitorSettings) over the same logs:\n")
        print(
            "| runs | kind | within 3 sigma | RMS error [%] | median sigma [% of CG] |\n|---|---|---|---|---|"
        )
        for name, g in groups:
            m = summarise(g)
            print(
                f"| {m['runs']} | {name} | {100 * m['monitor_coverage']:.0f} % | {100 * m['monitor_rms_error']:.1f} "
                f"| {100 * m['monitor_median_sigma']:.1f} |"
            )
    total = summarise(rows)
    print(f"\ncoverage (truth within 3 sigma): {100 * total['coverage']:.1f} % of {total['runs']} runs")


if __name__ == "__main__":
    main()
