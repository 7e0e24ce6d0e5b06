"""The battery lead-in's CG-height estimates against the mismatched truths, seed by seed (docs/estimation.md).

Run: python tools/analysis/cg_lead_in_estimates.py [--lead-in normal|speed-change] [--no-mass] [SEEDS...]
     (default seeds 1-8)

For each default-battery vehicle and seed: the drawn truth's CG height, roll-stiffness factor and
payload; the regression's estimate and sigma a 30 s lead-in (``rollover.evaluation.lead_in_prior``)
hands to the run's monitor; and what the run's monitor makes of it with the default
``cg_height_estimate.combine`` (:attr:`rollover.monitor.cg_height.CgHeightTracker.posterior`: the
regression's output read as h (m / m_file) (k_file / k) and combined with the priors of the three).
With ``--lead-in speed-change`` (the default) the lead-in ends with a straight slow-down and
speed-up (``rollover.evaluation.normal_driving.stop_and_go``) and the table adds the pitch regression's CG
height at the file's mass (``rollover.estimation.pitch``), which the combination takes too;
``--lead-in normal`` is the curves-only drive (no pitch information). The stop-and-go's drive and
brake torques also give the mass (``cg_height_estimate.mass``, :class:`rollover.estimation.mass.MassTracker`),
which the combination takes; ``--no-mass`` leaves it out (the monitor without torque inputs).
Runs no battery: the lead-in depends on the vehicle and the seed only.
"""

from __future__ import annotations

import sys

import numpy as np

from rollover.estimation.pitch import PitchGeometry
from rollover.evaluation import Battery, RunSpec, lead_in_prior
from rollover.evaluation.plan import _vehicle
from rollover.monitor import MonitorSettings, RolloverMonitor
from rollover.physics.mismatch import draw as mismatch_draw


def main() -> None:
    args = sys.argv[1:]
    kind = "speed-change"
    if args[:1] == ["--lead-in"]:
        kind, args = args[1], args[2:]
    use_mass = "--no-mass" not in args
    args = [a for a in args if a != "--no-mass"]
    seeds = [int(s) for s in args] or list(range(1, 9))
    monitor = {"cg_height_online": True, "cg_height_estimate": {"mass": use_mass}}
    battery = Battery(lead_in=kind, lead_in_s=30.0, monitor=monitor)
    settings = MonitorSettings.from_dict(monitor)
    print(f"lead-in: {kind}, 30 s, mass from the torques: {'yes' if use_mass else 'no'}\n")
    print(
        "| vehicle | seed | truth CG [m] | roll stiffness factor | payload [kg] | h m/m_file k_file/k [m] "
        "| regression [m] | sigma [m] | error [%] | within 3 sigma | pitch sees h mu^(1-beta) [m] | pitch [m] "
        "| combined [m] | sigma [m] | error [%] | within 3 sigma | mass factor (truth) | torques' mass [kg] "
        "(truth) | stiffness factor |"
        "\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    raw_in = post_in = total = 0
    err_file, err_raw, err_post = [], [], []
    for name in battery.vehicles:
        nominal = _vehicle(name)
        for seed in seeds:
            draw = mismatch_draw(nominal, battery.mismatch_spec, seed)
            truth = draw.vehicle(nominal).body.cg_height
            spec = RunSpec(0, "threshold", name, "fishhook", 0.0, 20.0, seed, 1.0, True)
            prior = lead_in_prior(spec, battery)
            post = RolloverMonitor(nominal, settings, cg_height_prior=prior).cg_tracker.posterior
            err, err_c = prior.cg_height - truth, post.cg_height - truth
            ok, ok_c = abs(err) <= 3 * prior.sigma, abs(err_c) <= 3 * post.sigma
            raw_in, post_in, total = raw_in + ok, post_in + ok_c, total + 1
            err_file.append((nominal.body.cg_height - truth) / truth)
            err_raw.append(err / truth)
            err_post.append(err_c / truth)
            # what steady cornering sees with the file's mass and roll stiffness: m a_y h = k roll
            seen = truth * (nominal.body.mass + draw.payload) / nominal.body.mass / draw.roll_stiffness_factor
            # what the pitch sees: h mu^(1 - beta) (the springs' load exponent, rollover.estimation.pitch)
            beta = PitchGeometry.from_vehicle(nominal).load_exponent
            pitch_seen = truth * ((nominal.body.mass + draw.payload) / nominal.body.mass) ** (1 - beta)
            pitch = "-" if prior.pitch_cg_height is None else f"{prior.pitch_cg_height:.3f}"
            true_mass = nominal.body.mass + draw.payload
            torque_mass = "-" if prior.mass is None else f"{prior.mass:.0f}"
            print(
                f"| {name} | {seed} | {truth:.3f} | {draw.roll_stiffness_factor:.3f} | {draw.payload:.0f} "
                f"| {seen:.3f} | {prior.cg_height:.3f} | {prior.sigma:.3f} | {100 * err / truth:+.1f} "
                f"| {'yes' if ok else 'no'} | {pitch_seen:.3f} | {pitch} | {post.cg_height:.3f} | {post.sigma:.3f} "
                f"| {100 * err_c / truth:+.1f} | {'yes' if ok_c else 'no'} | {post.mass_factor:.3f} "
                f"({true_mass / nominal.body.mass:.3f}) | {torque_mass} ({true_mass:.0f}) "
                f"| {post.roll_stiffness_factor:.3f} |"
            )
    rms = {
        k: 100 * float(np.sqrt(np.mean(np.square(v))))
        for k, v in (("file", err_file), ("raw", err_raw), ("post", err_post))
    }
    print(f"\ntruth within 3 sigma: regression {raw_in} of {total}, combined {post_in} of {total}")
    print(
        f"RMS error of the CG height: the file's (fixed nominal) {rms['file']:.1f} %, "
        f"the regression's {rms['raw']:.1f} %, combined {rms['post']:.1f} %"
    )


if __name__ == "__main__":
    main()
