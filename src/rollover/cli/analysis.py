"""``rollover observability``, ``rollover sensors rank`` and ``rollover lyapunov``."""

from __future__ import annotations

import math

import click

from ..units import KMH
from ._common import check_outputs, console, echo_json, err_console, fail, print_table, user_errors
from ._inputs import in_range, vehicle_option


@click.command("observability")
@vehicle_option()
@click.option(
    "--model",
    type=click.Choice(["yaw", "full"]),
    default="yaw",
    show_default=True,
    help="The yaw model of thesis 4.1 or the 21-state full car.",
)
@click.option(
    "--outputs",
    default="ay",
    show_default=True,
    help="Comma-separated outputs: ay, vx (yaw model); also yaw_rate, roll_rate, susp_fl ... (full car); "
    "'states' with --trajectory for thesis Table 3.1.",
)
@click.option(
    "--speed",
    type=float,
    default=90.0,
    show_default=True,
    callback=in_range(0.0, 360.0, "km/h", low_open=True),
    help="Speed [km/h].",
)
@click.option(
    "--handwheel",
    type=float,
    default=20.0,
    show_default=True,
    callback=in_range(0.0, 1080.0, "deg"),
    help="Handwheel of the steady turn [deg] (0: straight ahead).",
)
@click.option(
    "--horizon",
    type=float,
    default=2.0,
    show_default=True,
    callback=in_range(0.0, 60.0, "s", low_open=True),
    help="Gramian horizon [s].",
)
@click.option("--trajectory", default=None, help="Empirical gramian of the full car along this maneuver.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def observability_cmd(vehicle_name, model, outputs, speed, handwheel, horizon, trajectory, as_json) -> None:
    """Observability gramian and its modes, linear about a steady turn or empirical along a maneuver."""
    from ..analysis.observability import normalised
    from ..analysis.vehicle_observability import full_car_modes, trajectory_gramian, yaw_model_modes
    from ..models import full_car as FC
    from ..standards.procedures import build
    from ..vehicle.record import load_vehicle

    names = [o.strip() for o in outputs.split(",") if o.strip()]
    try:
        vehicle = load_vehicle(vehicle_name)
        if trajectory:
            man = build(trajectory, vehicle, speed * KMH)
            channels = None if names == ["states"] else names
            tg = trajectory_gramian(vehicle, man, speed * KMH, channels)
            w = normalised(tg.total)
        else:
            fn = yaw_model_modes if model == "yaw" else full_car_modes
            m = fn(vehicle, names, speed=speed * KMH, handwheel=math.radians(handwheel), horizon=horizon)
    except user_errors() as exc:
        fail(exc)
    if trajectory:
        # thesis Table 3.1's columns: yaw, pitch and roll with their rates
        cols = [FC.YAW, FC.YAW_RATE, FC.PITCH, FC.PITCH_RATE, FC.ROLL, FC.ROLL_RATE]
        if as_json:
            echo_json({"states": list(tg.names), "columns": [tg.names[c] for c in cols], "table": w[:, cols]})
            return
        print_table(
            ["state", *[tg.names[c] for c in cols]],
            [[name, *[f"{w[i, c]:.3f}" for c in cols]] for i, name in enumerate(tg.names)],
            title=f"normalised empirical observability gramian along {trajectory} (thesis Table 3.1)",
            right=[False] + [True] * len(cols),
        )
        return
    if as_json:
        echo_json(
            {
                "states": list(m.names),
                "eigenvalues": m.values,
                "eigenvectors": m.vectors,
                "observable_modes": m.observable(),
            }
        )
        return
    n = len(m.values)
    print_table(
        ["state", *[f"{m.values[j]:.2e}" for j in range(n)]],
        [[name, *[f"{m.vectors[i, j]:.3f}" for j in range(n)]] for i, name in enumerate(m.names)],
        title=f"{model} model, outputs {', '.join(names)}: "
        f"{m.observable()} of {n} modes above 1e-9 of the largest",
        right=[False] + [True] * n,
    )
    console().print(
        "columns: the gramian's eigenvalues (output energy of a unit initial state along the mode)"
    )


@click.group("sensors")
def sensors_group() -> None:
    """Sensor selection (thesis 6.2)."""


@sensors_group.command("rank")
@vehicle_option()
@click.option(
    "--check", is_flag=True, help="Also run the EKF with each set and report the roll error it reaches."
)
@click.option("--json", "as_json", is_flag=True, help="Print the ranking as JSON.")
def sensors_rank_cmd(vehicle_name, check, as_json) -> None:
    """Rank candidate sensor sets by the roll and LTR information of their outputs, with cost."""
    from ..analysis.sensor_ranking import achieved_roll_error, rank_sensor_sets, ranking_maneuvers
    from ..vehicle.record import load_vehicle

    try:
        vehicle = load_vehicle(vehicle_name)
        maneuvers = ranking_maneuvers(vehicle)
        with err_console.status("ranking sensor sets"):
            ranking = rank_sensor_sets(vehicle, maneuvers)
            if check:
                for row in ranking:
                    row["achieved_roll_rms_deg"] = achieved_roll_error(vehicle, maneuvers, row["channels"])
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(ranking)
        return
    print_ranking(ranking, vehicle.name, check)


def print_ranking(ranking: list[dict], vehicle_name: str, check: bool) -> None:
    """Print the sensor-set ranking as a table with units in the headers.

    Parameters
    ----------
    ranking : list of dict
        From :func:`rollover.analysis.sensor_ranking.rank_sensor_sets`.
    vehicle_name : str
        For the title.
    check : bool
        Whether the rows carry ``achieved_roll_rms_deg``.
    """
    headers = [
        "set",
        "cost",
        "roll bound [deg]",
        "LTR bound",
        *(["achieved roll RMS [deg]"] if check else []),
    ]
    rows = []
    for r in ranking:
        extra = [f"{r['achieved_roll_rms_deg']:.3f}"] if check else []
        rows.append(
            [r["name"], f"{r['cost']:.1f}", f"{r['roll_bound_deg']:.4f}", f"{r['ltr_bound']:.3f}", *extra]
        )
    print_table(
        headers,
        rows,
        title=f"sensor sets for {vehicle_name}, best roll bound first",
        right=[False] + [True] * (len(headers) - 1),
    )


@click.command("lyapunov")
@click.option(
    "--vehicle",
    "vehicle_name",
    default="table-i",
    show_default=True,
    help="'table-i' (Rajamani Table I as printed), a preset or a TOML file.",
)
@click.option(
    "--strip",
    type=float,
    default=None,
    callback=in_range(0.0, 90.0, "deg", low_open=True, high_open=True),
    help="Check this roll strip [deg] only, in (0, 90).",
)
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Fig. 9 as a PNG.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def lyapunov_cmd(vehicle_name, strip, plot, as_json) -> None:
    """Rajamani's Lyapunov check (19)-(24), corrected: a certificate and its roll range.

    JSON: a [1/s^2] and b [1/s] of phi'' = -a sin(phi) - b phi' cos(phi); the certificate
    V = p1 phi^2 + p2 phi'^2 + 2 p3 phi phi' (p1 [1/s^2], p3 [1/s]), its strip and region [deg].
    """
    from ..analysis.lyapunov import RollCoefficients, certified_range, search
    from ..models.roll_plane import RollPlaneParams
    from ..plotting.analysis import lyapunov_figure
    from ..vehicle.record import load_vehicle

    check_outputs(plot=plot)

    try:
        if vehicle_name == "table-i":
            rp, label = RollPlaneParams.table_i(), "Rajamani Table I as printed"
        else:
            vehicle = load_vehicle(vehicle_name)
            rp, label = RollPlaneParams.from_vehicle(vehicle), vehicle.name
        coef = RollCoefficients.from_roll_plane(rp)
        cert = search(coef, math.radians(strip)) if strip else certified_range(coef)
        if plot:
            from ..io.tables import atomic_write

            with atomic_write(plot) as tmp:
                lyapunov_figure(coef, cert, tmp, title=f"{label}: both sides of (24)")
    except user_errors() as exc:
        fail(exc)
    result = {"model": label, "a_per_s2": coef.a, "b_per_s": coef.b, "certificate": None}
    if cert is not None:
        result["certificate"] = {
            "p1_per_s2": cert.p1,
            "p2": cert.p2,
            "p3_per_s": cert.p3,
            "strip_deg": math.degrees(cert.strip),
            "region_deg": math.degrees(cert.region),
        }
    if as_json:
        echo_json(result)
        return
    con = console()
    con.print(
        f"{label}: phi'' = -a sin(phi) - b phi' cos(phi), a = {coef.a:.4g} 1/s^2, b = {coef.b:.4g} 1/s",
        markup=False,
    )
    if cert is None:
        con.print(
            "[red]no certificate[/red]: "
            + ("a <= 0, the roll dynamics are unstable" if coef.a <= 0 else "none on this strip")
        )
    else:
        con.print(
            f"V = {cert.p1:.4g} phi^2 + phi'^2 + 2 x {cert.p3:.4g} phi phi': "
            f"V' < 0 for |phi| <= {math.degrees(cert.strip):.1f} deg; "
            f"certified region of attraction reaches {math.degrees(cert.region):.1f} deg at zero roll rate"
        )
