"""ESC's development check on hard but safe driving of our own (not the battery's runs).

Lane changes, slaloms and braked curves at levels and speeds the default battery does not have
(``rollover.evaluation.normal_driving`` builds their steering for the nominal car), on the presets, with
the nominal truth and truths drawn on mismatch seeds 51-54 (the battery uses 1-4): each run in
closed loop with ``esc``. Prints, a run a line, the peak lateral acceleration, the largest
yaw-rate error over the ESC's engaging band, the largest side slip over its limit, and when
the ESC acted (``-``: never); then the count of runs with an intervention. An error beyond the
band engages only where the slip gate lets it (an error in the sense of the rotation needs the
slip to grow, or two bands): a braked curve's tuck-in shows errors above 1 that engage
nothing. The ESC's defaults
(``rollover.control.EscSettings``) were checked on this set, never on the battery
(docs/batteries/preregistration.md).

    python tools/analysis/esc_normal_check.py                 # 3 presets x 6 scenarios x 5 truths
    python tools/analysis/esc_normal_check.py --vehicles thesis --seeds 0 51
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from rollover.control import Esc, run_closed_loop
from rollover.evaluation.normal_driving import Scenario, build
from rollover.physics.mismatch import MismatchSpec
from rollover.physics.mismatch import draw as mismatch_draw
from rollover.physics.road import Road
from rollover.units import GRAVITY, KMH
from rollover.vehicle.record import load_vehicle

SCENARIOS = (
    Scenario("lane change 0.6 g 70 km/h", "double lane change", 70 * KMH, 0.6 * GRAVITY, Road.flat(), 9.0),
    Scenario("lane change 0.55 g 90 km/h", "double lane change", 90 * KMH, 0.55 * GRAVITY, Road.flat(), 9.0),
    Scenario("slalom 0.55 g 65 km/h", "slalom", 65 * KMH, 0.55 * GRAVITY, Road.flat(), 14.0),
    Scenario("braked curve 0.45 g 70 km/h", "brake in curve", 70 * KMH, 0.45 * GRAVITY, Road.flat(), 8.0),
    Scenario("braked curve 0.52 g 75 km/h", "brake in curve", 75 * KMH, 0.52 * GRAVITY, Road.flat(), 8.0),
    Scenario("braked curve 0.35 g 90 km/h", "brake in curve", 90 * KMH, 0.35 * GRAVITY, Road.flat(), 8.0),
)


class _Watched(Esc):
    """The ESC, keeping the largest error over its band and slip over its limit."""

    def __init__(self, vehicle):
        super().__init__(vehicle)
        self.worst_error = 0.0
        self.worst_slip = 0.0

    def step(self, t, sample, status):
        request = super().step(t, sample, status)
        if self.band == self.band and self.speed == self.speed:  # not NaN: past the first sample
            self.worst_error = max(self.worst_error, abs(self._error) / self.band)
            v, r, ay = self.speed, sample["meas_yaw_rate"], sample["meas_ay"]
            deviation = abs(self.side_slip - float(self.model.side_slip(v, r, ay)))
            self.worst_slip = max(self.worst_slip, deviation / self.settings.side_slip_limit)
        return request


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", nargs="*", default=["thesis", "tall_suv", "rajamani_suv"])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 51, 52, 53, 54], help="0: the nominal truth")
    args = ap.parse_args(argv)
    acted = total = 0
    for name in args.vehicles:
        nominal = load_vehicle(name)
        for sc in SCENARIOS:
            man = build(nominal, sc)
            for seed in args.seeds:
                truth, road, mounting, friction = nominal, sc.road, None, 1.0
                if seed:
                    d = mismatch_draw(nominal, MismatchSpec(), seed)
                    truth, mounting, friction = d.vehicle(nominal), d.mounting(), d.friction
                    road = replace(
                        sc.road, friction=None if friction == 1.0 else (friction,) * len(sc.road.key)
                    )
                esc = _Watched(nominal)
                run = run_closed_loop(
                    truth,
                    man,
                    sc.speed,
                    road,
                    controller=esc,
                    duration=sc.duration,
                    seed=seed,
                    mounting=mounting,
                )
                start = run.intervention_start
                total += 1
                acted += start is not None
                peak = run.result.table["ay"].abs().max() / GRAVITY
                print(
                    f"{name:13s} {sc.name:28s} seed {seed:3d} friction {friction:.2f} peak a_y {peak:.2f} g"
                    f"  error/band {esc.worst_error:.2f}  slip/limit {esc.worst_slip:.2f}"
                    f"  intervention {'-' if start is None else f'{start:.2f} s'}",
                    flush=True,
                )
    print(f"{acted} of {total} runs with an ESC intervention")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
