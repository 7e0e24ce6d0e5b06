"""ISO 3888-2 obstacle avoidance (severe lane change) with the path-following driver.

The course for a vehicle of width b: lane 1 (12 m, 1.1 b + 0.25 wide), a 13.5 m transition,
lane 3 (11 m, b + 1 wide, its right edge 1 m left of lane 1's left edge), a 12.5 m
transition, lane 5 (12 m, 1.3 b + 0.25 wide, at least 3 m), 61 m in all (the repo's
``rollover.maneuvers.standard.iso_lane_change_path`` geometry, lane 5 centred on lane 1). Cones stand
on the lane edges at the start, middle and end of each lane. The driver enters at the test
speed and releases the throttle at the course entry (coasting through), following a line
that keeps the body off the cones with the least curvature (:func:`course_line`), with the
vehicle's steady-state steering learnt from ISO 4138 circle runs (:func:`steady_steer_map`).
A cone counts as hit when it lies inside the
vehicle's outline (width b, the axles plus 0.9 m overhangs) at any recorded instant.

The course is cleared when no cone is hit and no two wheels of a side lift.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..control.path_following import DriverSettings, Path, PathFollower
from ..errors import InputError
from ..maneuvers.record import Maneuver
from ..maneuvers.standard import straight
from ..sim.simulate import simulate
from ..units import GRAVITY, KMH
from ..vehicle.record import vehicle_from_dict
from .tasks import run_tasks

LANES = ((0.0, 12.0), (25.5, 36.5), (49.0, 61.0))  # start, end along the course [m]
RUN_UP = 30.0  # m before the course
RUN_OUT = 30.0  # m after it
OVERHANG = 0.9  # m, front and rear beyond the axles (the presets carry no body length)
PEAK_SHARE = 1.05  # the smooth line may curve this much more than the least-curvature one


def vehicle_width(vehicle) -> float:
    """Width b [m]: the wider track plus 0.2 m (the presets carry no body width).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    float
    """
    return max(vehicle.body.track_front, vehicle.body.track_rear) + 0.2


def lanes(width: float) -> list[tuple[float, float, float, float]]:
    """The three lanes: start, end [m], centre and width [m].

    Parameters
    ----------
    width : float
        Vehicle width b [m].

    Returns
    -------
    list of tuple
    """
    w1, w3, w5 = 1.1 * width + 0.25, width + 1.0, max(1.3 * width + 0.25, 3.0)
    offset = 0.5 * w1 + 1.0 + 0.5 * w3
    return [(*LANES[0], 0.0, w1), (*LANES[1], offset, w3), (*LANES[2], 0.0, w5)]


def cones(width: float) -> np.ndarray:
    """Cone positions (x along the course, y) [m]: both edges at each lane's start, middle, end.

    Parameters
    ----------
    width : float
        Vehicle width b [m].

    Returns
    -------
    numpy.ndarray
        (n, 2).
    """
    pts = []
    for start, end, centre, w in lanes(width):
        for x in (start, 0.5 * (start + end), end):
            pts += [(x, centre - 0.5 * w), (x, centre + 0.5 * w)]
    return np.array(pts)


def course_line(vehicle, speed: float = 60 * KMH, safety: float = 0.10, spacing: float = 0.5) -> Path:
    """The driver's line: a smooth, least-curvature line that keeps the body off the cones.

    Two linear programs over the CG's ``y`` at ``spacing``: the least peak curvature ``c* =
    min max |y''|`` with the CG inside each lane and, at every cone, the body's side (the
    line ``y(x_c - a) + (y' - beta) a +- b/2`` for each station ``a`` of the body, rear to
    front overhang, with the linear single-track sideslip ``beta = (l2 - m l1 v^2 / (L C_r))
    y''`` between the CG's course and the body) at least ``safety`` from the cone, and a straight, centred
    run-up and run-out; then, with ``|y''| <= 1.25 c*``, the least total change of curvature
    (the sum of the third differences' magnitudes: curvature ramps a driver can follow, not
    steps).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (width, axle positions, mass and rear cornering stiffness).
    speed : float
        Speed the line is drawn for [m/s] (the body's sideslip depends on it).
    safety : float
        Clearance kept between the body and a cone [m].
    spacing : float
        Point spacing [m].

    Returns
    -------
    Path
        From ``-RUN_UP`` to ``61 + RUN_OUT`` m.
    """
    from scipy.optimize import linprog
    from scipy.sparse import diags, hstack, identity, lil_matrix, vstack

    width = vehicle_width(vehicle)
    if not 0.0 <= safety < 0.25:
        raise InputError(f"safety must be in [0, 0.25) m, got {safety!r}")
    s = np.arange(-RUN_UP, 61.0 + RUN_OUT + 1e-9, spacing)
    n = len(s)
    lo, hi = np.full(n, -20.0), np.full(n, 20.0)
    for start, end, centre, w in lanes(width):
        sel = (s >= (start if start > 0 else -RUN_UP + 10.0)) & (s <= end)
        half = 0.5 * (w - width)
        lo[sel], hi[sel] = centre - half, centre + half
    lo[s > 61.0] = hi[s > 61.0] = 0.0
    lo[s < -RUN_UP + 10.0] = hi[s < -RUN_UP + 10.0] = 0.0
    bounds_y = list(zip(lo, hi, strict=True))
    # the body's sides clear the cones: side(x_c) = y_i + (y_i+1 - y_i-1) / 2h * a +- b/2
    stations = np.arange(
        -(vehicle.body.cg_to_rear_axle + OVERHANG), vehicle.body.cg_to_front_axle + OVERHANG, spacing
    )
    rows, limits = [], []
    sideslip_gain = _sideslip_gain(vehicle, speed)  # beta = gain * curvature
    centres = {round(x0, 3): c for x0, x1, c, _ in lanes(width) for x0 in (x0, 0.5 * (x0 + x1), x1)}
    for cx, cy in cones(width):
        left_edge = cy > centres[round(cx, 3)]
        for a in stations:
            i = int(round((cx - a - s[0]) / spacing))
            if not 1 <= i < n - 1:
                continue
            # y_i + a ((y_i+1 - y_i-1) / 2h - gain (y_i+1 - 2 y_i + y_i-1) / h^2)
            g = sideslip_gain / spacing**2
            row = np.array([-a / (2 * spacing) - a * g, 1.0 + 2 * a * g, a / (2 * spacing) - a * g])
            sign = 1.0 if left_edge else -1.0  # y + ... <= cy - b/2 - safety, or >= cy + b/2 + safety
            rows.append((i, sign * row))
            limits.append(sign * cy - 0.5 * width - safety)
    cone_rows = lil_matrix((len(rows), n))
    for r, (i, coeffs) in enumerate(rows):
        cone_rows[r, i - 1 : i + 2] = coeffs
    cone_rows = cone_rows.tocsr()
    limits = np.array(limits)
    second = diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(n - 2, n)) / spacing**2
    ones = np.ones((n - 2, 1))
    no_t = diags([0.0], [0], shape=(len(limits), 1))
    a_ub = vstack([hstack([second, -ones]), hstack([-second, -ones]), hstack([cone_rows, no_t])]).tocsr()
    cost = np.zeros(n + 1)
    cost[-1] = 1.0
    res = linprog(
        cost,
        A_ub=a_ub,
        b_ub=np.concatenate([np.zeros(2 * (n - 2)), limits]),
        bounds=[*bounds_y, (0, None)],
        method="highs",
    )
    if res.status != 0:
        raise ValueError(f"no line through the course: {res.message}")
    peak = PEAK_SHARE * res.x[-1]
    m = n - 3
    third = diags([-1.0, 3.0, -3.0, 1.0], [0, 1, 2, 3], shape=(m, n)) / spacing**3
    eye = identity(m)
    zeros = diags([0.0], [0], shape=(n - 2, m))
    a_ub = vstack(
        [
            hstack([third, -eye]),
            hstack([-third, -eye]),
            hstack([second, zeros]),
            hstack([-second, zeros]),
            hstack([cone_rows, diags([0.0], [0], shape=(len(limits), m))]),
        ]
    ).tocsr()
    b_ub = np.concatenate([np.zeros(2 * m), np.full(2 * (n - 2), peak), limits])
    cost = np.concatenate([np.zeros(n), np.ones(m)])
    res = linprog(cost, A_ub=a_ub, b_ub=b_ub, bounds=[*bounds_y, *[(0, None)] * m], method="highs")
    if res.status != 0:
        raise ValueError(f"no smooth line through the course: {res.message}")
    return Path.from_points(s, res.x[:n])


def _sideslip_gain(vehicle, speed: float) -> float:
    """Steady sideslip of the CG per unit path curvature [m], linear single track."""
    from ..vehicle.record import poly

    tire = vehicle.tire
    fz = vehicle.static_loads

    def stiffness(load: float) -> float:
        return poly(tire.lateral_b, load) * poly(tire.lateral_c, load) * poly(tire.lateral_d, load)

    c_rear = stiffness(fz[2]) + stiffness(fz[3])
    b = vehicle.body
    return b.cg_to_rear_axle - b.mass * b.cg_to_front_axle * speed**2 / (vehicle.wheelbase * c_rear)


def gates_missed(table, width: float) -> list[float]:
    """The cone stations the CG passes outside its lane (a vehicle that goes round the course).

    Parameters
    ----------
    table : pandas.DataFrame
        A trajectory in course coordinates (``x``, ``y``).
    width : float
        Vehicle width b [m].

    Returns
    -------
    list of float
        The stations x [m] where the CG's y lies outside the lane's edges.
    """
    x, y = table["x"].to_numpy(), table["y"].to_numpy()
    missed = []
    for start, end, centre, w in lanes(width):
        for station in (start, 0.5 * (start + end), end):
            if station > x[-1]:
                missed.append(float(station))
                continue
            at = float(np.interp(station, x, y))
            if abs(at - centre) > 0.5 * w:
                missed.append(float(station))
    return missed


def cones_hit(table, vehicle, width: float) -> list[tuple[float, float]]:
    """The cones the vehicle's outline covers at some recorded instant.

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory (``x``, ``y``, ``yaw``).
    vehicle : Vehicle
        The vehicle (axle positions).
    width : float
        Vehicle width b [m].

    Returns
    -------
    list of (float, float)
        Positions of the cones hit [m].
    """
    x, y, yaw = (table[c].to_numpy() for c in ("x", "y", "yaw"))
    front = vehicle.body.cg_to_front_axle + OVERHANG
    rear = vehicle.body.cg_to_rear_axle + OVERHANG
    hit = []
    for cx, cy in cones(width):
        dx, dy = cx - x, cy - y
        along = np.cos(yaw) * dx + np.sin(yaw) * dy
        across = -np.sin(yaw) * dx + np.cos(yaw) * dy
        if np.any((along <= front) & (along >= -rear) & (np.abs(across) <= 0.5 * width)):
            hit.append((float(cx), float(cy)))
    return hit


def driver_settings() -> DriverSettings:
    """The driver the course is run with: preview 4 m + 0.4 s, 0.05 s reaction, the lead its
    delay plus the vehicle's lateral time constant, 800 deg/s.

    Returns
    -------
    DriverSettings
    """
    return DriverSettings(
        preview_distance=4.0,
        preview_time=0.4,
        reaction_delay=0.05,
        lag_factor=1.0,
        max_handwheel_rate=800 * math.pi / 180,
    )


STEER_MAP_G = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85)


def steady_steer_map(vehicle, runner=run_tasks, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The vehicle's steady-state steering the driver knows, from ISO 4138 circle runs.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner.
    dt : float
        Integration step [s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Lateral acceleration [m/s^2] from 0, and the road-wheel angle beyond Ackermann [rad].
    """
    return _steer_map_cached(vehicle.to_toml(), dt, runner)


@lru_cache(maxsize=16)
def _steer_map_cached(toml_text: str, dt: float, runner) -> tuple[np.ndarray, np.ndarray]:
    from .iso4138 import RADIUS, circle_point

    vehicle = vehicle_from_dict(tomllib.loads(toml_text))
    points = runner(circle_point, [(vehicle, RADIUS, g, dt) for g in STEER_MAP_G])
    ackermann = math.atan(vehicle.wheelbase / RADIUS)
    ay = [0.0] + [p["ay_g"] * GRAVITY for p in points]
    excess = [0.0] + [math.radians(p["road_wheel_deg"]) - ackermann for p in points]
    order = np.argsort(ay)
    ay, excess = np.asarray(ay)[order], np.asarray(excess)[order]
    keep = np.concatenate([[True], np.diff(ay) > 1e-6])
    return ay[keep], excess[keep]


def course_driver(vehicle, speed_kmh: float, dt: float = 1e-3) -> tuple[PathFollower, Maneuver]:
    """The procedure's driver on the course, and the maneuver it drives (straight ahead, no
    speed hold: the driver steers and holds the speed), in simulation coordinates (the
    course's entry at x = ``RUN_UP``).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (the driver knows its steady-state steering: ``steady_steer_map``).
    speed_kmh : float
        Entry speed [km/h].
    dt : float
        Integration step of the steering map's circle runs [s].

    Returns
    -------
    (PathFollower, Maneuver)
        The driver (its ``path`` the course line; it coasts from the entry on) and the
        maneuver, lasting the run-up, the 61-m course and 15 m beyond.
    """
    course = course_line(vehicle, speed_kmh * KMH)
    # the simulation starts at the origin: the line moved by the run-up (course x = x - RUN_UP)
    line = Path.from_points(course.x + RUN_UP, course.y)
    speed = speed_kmh * KMH
    driver = PathFollower(
        vehicle,
        line,
        speed,
        driver_settings(),
        coast_after=RUN_UP,
        steer_map=steady_steer_map(vehicle, dt=dt),
    )
    duration = round((RUN_UP + 61.0 + 15.0) / speed, 2)
    maneuver = replace(
        straight(duration, speed_hold=False),
        name="iso3888-2-course",
        description="ISO 3888-2 course, path-following driver",
    )
    return driver, maneuver


def course_run(vehicle, speed_kmh: float, dt: float = 1e-3) -> dict:
    """One pass through the course at ``speed_kmh``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed_kmh : float
        Entry speed [km/h].
    dt : float
        Integration step [s].

    Returns
    -------
    dict
        ``speed_kmh``, ``cleared``, ``cones_hit``, ``gates_missed``, ``cone_positions_m``, ``peak_ay_g``,
        ``peak_roll_deg``, ``peak_abs_ltr``, ``two_wheel_lift_s``, ``max_lateral_error_m``,
        ``exit_speed_kmh`` and the trajectory under ``_table``.
    """
    width = vehicle_width(vehicle)
    speed = speed_kmh * KMH
    driver, maneuver = course_driver(vehicle, speed_kmh, dt)
    run = simulate(
        vehicle,
        maneuver,
        speed,
        duration=maneuver.duration,
        dt=dt,
        controller=driver,
        record_every=10,
    )
    tab = run.table.copy()
    tab["x"] = tab["x"] - RUN_UP  # course coordinates: the entry at x = 0
    inside = (tab["x"] >= -1.0) & (tab["x"] <= 62.0)
    hit = cones_hit(tab[inside], vehicle, width)
    missed = gates_missed(tab, width)
    on = tab[inside]
    on_course = np.array(driver.log["s"]) >= RUN_UP
    err = np.array(driver.log["lateral_error"])[on_course]
    lifted = run.events["two_wheel_lift"] is not None
    return {
        "speed_kmh": float(speed_kmh),
        "cleared": not hit and not missed and not lifted and run.stopped is None,
        "cones_hit": len(hit),
        "gates_missed": len(missed),
        "cone_positions_m": [list(c) for c in hit],
        "peak_ay_g": float(on["ay"].abs().max() / GRAVITY),
        "peak_roll_deg": float(np.degrees(on["roll"].abs().max())),
        "peak_abs_ltr": float(on["ltr"].abs().max()),
        "two_wheel_lift_s": run.events["two_wheel_lift"],
        "max_lateral_error_m": float(np.abs(err).max()),
        "exit_speed_kmh": float(on["vx"].iloc[-1] / KMH),
        "_table": tab[["t", "x", "y", "yaw", "handwheel", "ay", "roll", "ltr"]],
        "_line": (driver.path.x - RUN_UP, driver.path.y),
    }


@dataclass
class Iso3888Result:
    """ISO 3888-2 runs of one vehicle.

    Attributes
    ----------
    vehicle : str
    width : float
        Vehicle width b [m].
    run : dict
        The run at the asked speed (or the fastest clean one of the search).
    search : list of dict or None
        The bisection's runs when the highest clearing speed was searched.
    """

    vehicle: str
    width: float
    run: dict
    search: list | None = None

    def as_dict(self) -> dict:
        """JSON-ready summary.

        Returns
        -------
        dict
        """
        out = {
            "procedure": "iso3888-2",
            "vehicle": self.vehicle,
            "vehicle_width_m": self.width,
            "lanes": [
                {"start_m": a, "end_m": b, "centre_m": c, "width_m": w} for a, b, c, w in lanes(self.width)
            ],
            "verdict": self.verdict(),
            **{k: v for k, v in self.run.items() if not k.startswith("_")},
        }
        if self.search is not None:
            cleared = [r["speed_kmh"] for r in self.search if r["cleared"]]
            out["highest_clearing_speed_kmh"] = max(cleared) if cleared else None
            out["search"] = [{k: v for k, v in r.items() if not k.startswith("_")} for r in self.search]
        return out

    def verdict(self) -> str:
        """One line with the numbers.

        Returns
        -------
        str
        """
        r = self.run
        state = "cleared" if r["cleared"] else "not cleared"
        text = (
            f"{state} at {r['speed_kmh']:.1f} km/h: {r['cones_hit']} cones hit, {r['gates_missed']} gates "
            f"missed, peak lateral acceleration "
            f"{r['peak_ay_g']:.2f} g, peak roll {r['peak_roll_deg']:.1f} deg, "
            f"peak abs(LTR) {r['peak_abs_ltr']:.2f}"
        )
        if r["two_wheel_lift_s"] is not None:
            text += f", two-wheel lift at {r['two_wheel_lift_s']:.2f} s"
        if self.search is not None:
            cleared = [s["speed_kmh"] for s in self.search if s["cleared"]]
            text += f"; highest clearing speed {max(cleared):.1f} km/h" if cleared else "; no speed cleared"
        return text


def run(
    vehicle,
    *,
    runner=run_tasks,
    speed_kmh: float | None = 60.0,
    search=(40.0, 120.0),
    tolerance_kmh=1.0,
    dt=1e-3,
):
    """ISO 3888-2 at one speed, or the highest clearing speed by bisection.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner (the bisection's runs depend on each other and run one by one).
    speed_kmh : float or None
        Entry speed [km/h]; None searches.
    search : (float, float)
        Bisection bracket [km/h].
    tolerance_kmh : float
        Bisection tolerance [km/h].
    dt : float
        Integration step [s].

    Returns
    -------
    Iso3888Result
    """
    width = vehicle_width(vehicle)
    if speed_kmh is not None:
        (one,) = runner(course_run, [(vehicle, float(speed_kmh), dt)])
        return Iso3888Result(vehicle.name, width, one)
    lo, hi = (float(v) for v in search)
    runs = runner(course_run, [(vehicle, lo, dt), (vehicle, hi, dt)])
    if not runs[0]["cleared"] or runs[1]["cleared"]:
        best = runs[1] if runs[1]["cleared"] else runs[0]
        return Iso3888Result(vehicle.name, width, best, runs)
    best = runs[0]
    while hi - lo > tolerance_kmh:
        mid = 0.5 * (lo + hi)
        (r,) = runner(course_run, [(vehicle, mid, dt)])
        runs.append(r)
        if r["cleared"]:
            lo, best = mid, r
        else:
            hi = mid
    return Iso3888Result(vehicle.name, width, best, runs)
