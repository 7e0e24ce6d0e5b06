"""``rollover estimate`` and ``rollover estimate-cg``."""

from __future__ import annotations

import math

import click

from .. import names as builtin
from ._common import Forgetting, RegistryChoice, console, echo_json, err_console, fail, user_errors
from ._inputs import (
    ACCEPT_IMPLAUSIBLE_OPTION,
    DBC_OPTION,
    MAP_OPTION,
    SIGNALS_OPTION,
    UNIT_OPTION,
    in_range,
    log_vehicle,
    open_any,
    table_path,
    vehicle_option,
)

_LOG_OPTIONS = [
    click.argument("log", type=click.Path(exists=True)),
    # issue 26: a log's vehicle is never guessed (log_vehicle refuses a missing --vehicle)
    vehicle_option(default=None, help="Preset name or vehicle TOML file (required: never guessed)."),
    MAP_OPTION,
    UNIT_OPTION,
    SIGNALS_OPTION,
    DBC_OPTION,
    ACCEPT_IMPLAUSIBLE_OPTION,
    click.option(
        "--bank",
        type=float,
        default=None,
        callback=in_range(-60.0, 60.0, "deg"),
        help="Known road bank [deg] (default: 0, unknown).",
    ),
]


def log_options(func):
    """Add the log, vehicle, mapping, unit, signal-map and DBC options of the estimation commands.

    A CSV or Parquet log is read with ``--map``/``--unit``; MDF, CAN traces (with ``--dbc``) and
    ROS 2 bags through a ``--signals`` map, by the reader ``rollover run`` uses (``open_any``).

    Parameters
    ----------
    func : callable
        The command function.

    Returns
    -------
    callable
    """
    for option in reversed(_LOG_OPTIONS):
        func = option(func)
    return func


@click.command("estimate")
@log_options
@click.option(
    "--observer",
    type=RegistryChoice("rollover.estimation.runner:OBSERVER_BUILDERS", builtin.OBSERVERS),
    default="ekf",
    show_default=True,
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    required=True,
    callback=table_path,
    help="Estimates (.csv or .parquet).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def estimate_cmd(
    log, vehicle_name, mapping, units, signals, dbc, accept_implausible, bank, observer, out, as_json
) -> None:
    """Estimate roll angle and roll rate from a sensor LOG (read and written in chunks).

    LOG is our CSV/Parquet, or with --signals an MDF4/MDF3 file, a CAN trace (with --dbc) or a
    ROS 2 bag (docs/logs.md).
    """
    from ..estimation.runner import estimate_to_file
    from ..vehicle.record import load_vehicle

    try:
        chunks = open_any(log, signals, dbc, mapping, units, accept_implausible=accept_implausible)
        if hasattr(chunks, "peek"):
            chunks.peek()  # a bad or implausible log is refused (exit 1) before the vehicle is asked for
        vehicle = load_vehicle(log_vehicle(vehicle_name, signals))
        known_bank = None if bank is None else math.radians(bank)
        with err_console.status("estimating") as status:
            summary = estimate_to_file(
                chunks,
                observer,
                vehicle,
                out,
                bank=known_bank,
                progress=lambda n: status.update(
                    f"estimating with {observer}: {n} samples (the first run compiles it)"
                ),
            )
    except user_errors() as exc:
        fail(exc)
    for message in chunks.report["plausibility_warnings"]:
        err_console.print(f"warning: plausibility: {message}", highlight=False, markup=False)
    summary.update(chunks.report)
    if as_json:
        echo_json(summary)
        return
    con = console()
    con.print(f"{observer}: {summary['samples']} samples -> {out}", highlight=False)
    if "rms_roll_error_deg" in summary:
        con.print(
            f"roll error against the log's truth column: RMS {summary['rms_roll_error_deg']:.3f} deg, "
            f"peak {summary['peak_roll_error_deg']:.3f} deg",
            highlight=False,
        )


@click.command("estimate-cg")
@log_options
@click.option(
    "--formulation",
    type=click.Choice(["1", "2"]),
    default="2",
    show_default=True,
    help="Rajamani formulation 1 (steady state) or 2 (with transients).",
)
@click.option(
    "--forgetting",
    type=Forgetting(),
    default="0.995",
    show_default=True,
    help="A forgetting factor in (0, 1] (0.995, 0.9 ...) or 'variable'.",
)
@click.option(
    "--min-ay",
    type=float,
    default=1.5,
    show_default=True,
    callback=in_range(0.0, 100.0, "m/s^2"),
    help="Update only while |a_y| exceeds this [m/s^2].",
)
@click.option(
    "--prior",
    type=float,
    default=None,
    callback=in_range(0.0, 5.0, "m", low_open=True),
    help="Initial CG height above the ground [m] (default: the vehicle file's).",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    required=True,
    callback=table_path,
    help="Estimates (.csv or .parquet).",
)
@click.option(
    "--method",
    type=click.Choice(["rls", "joint-ekf"]),
    default="rls",
    show_default=True,
    help="rls: the gated recursive least squares (fast, the default); joint-ekf: the full-car EKF "
    "with the CG height and the mass as augmented states (about 100x slower; docs/estimation.md "
    "compares them). --formulation, --forgetting and --min-ay apply to rls only.",
)
@click.option(
    "--roll-source",
    type=click.Choice(["auto", "suspension", "observer"]),
    default="auto",
    show_default=True,
    help="Roll of the CG regression: suspension (the four meas_susp_* deflections), observer (the "
    "IMU and the wheel speed: the accelerometer less speed x yaw rate, blended with the roll-rate "
    "gyro; a car without suspension sensors) or auto (suspension where the log has the four "
    "columns, else observer).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def estimate_cg_cmd(
    log,
    vehicle_name,
    mapping,
    units,
    signals,
    dbc,
    accept_implausible,
    bank,
    formulation,
    forgetting,
    min_ay,
    prior,
    method,
    roll_source,
    out,
    as_json,
) -> None:
    """Estimate the CG height above the ground online from a sensor LOG (Rajamani section V).

    LOG is our CSV/Parquet, or with --signals an MDF4/MDF3 file, a CAN trace (with --dbc) or a
    ROS 2 bag (docs/logs.md).
    Only informative samples update it: |a_y| above --min-ay and below 6 m/s^2 (no tire
    saturation, no lift-off), |roll| above 0.5 deg, |roll rate| below 20 deg/s, the roll
    acceleration below 2 rad/s^2 and every suspension within 70 % of its travel; the log
    needs several seconds of cornering at 0.15-0.6 g (a steady turn, a slow slalom, a sine
    with dwell below lift-off). A violent maneuver (the ISO lane change, the README's sine
    with dwell that lifts wheels) carries well under a second of such samples: the estimate
    stays near the prior and its sigma says so.
    The roll axis is the vehicle geometry's (on the ground for the full car); the roll comes
    from the four suspension-deflection sensors (the tires' share added), or on a car without
    them from the IMU and the wheel speed (--roll-source).

    The mass comes first, from the drive and brake torques against the wheel-speed
    acceleration driving straight (columns drive_torque, brake_torque; |dv/dt| > 0.5 m/s^2):
    a few seconds of accelerating and braking pin it within a few per cent.

    The same braking and accelerating gives a second CG height, from the pitch: the springs'
    front-rear load transfer against the wheel-speed acceleration (|dv/dt| in 1-6 m/s^2,
    |a_y| below 2 m/s^2; it needs the suspension sensors). It does not depend on the roll
    stiffness, which the anti-roll bars set and the roll estimate is told.

    The roll regression reads h m / k, the CG height times the mass over the roll stiffness:
    cg_height and cg_height_sigma are it combined with the pitch's, the mass's and the priors
    of all three (rollover.monitor.cg_height.combine_log), so what the log does not show (the
    mass without a speed change, the stiffness without the pitch) stays in the sigma;
    cg_height_regression is the roll regression's own reading at the estimated mass.
    """
    from ..io.tables import write_table
    from ..vehicle.record import load_vehicle

    try:
        data = _read_whole_log(log, signals, dbc, mapping, units, accept_implausible)
        vehicle = load_vehicle(log_vehicle(vehicle_name, signals))  # never guessed (issue 26)
        settings = _rls_settings(vehicle, formulation, forgetting, min_ay, prior)
        est, pitch, pitch_missing = _estimate_cg(data, vehicle, settings, method, roll_source, prior, bank)
        write_table(est[_CG_COLUMNS], out)
    except user_errors() as exc:
        fail(exc)
    summary = _cg_summary(est, vehicle, pitch, data, out)
    _warn_uninformative(summary, est.attrs.get("roll_source"), min_ay)
    _note_unobserved(summary)
    if as_json:
        echo_json(summary)
        return
    _print_cg(summary, pitch, pitch_missing, out)


# the columns estimate-cg writes, in order
_CG_COLUMNS = [
    "t",
    "cg_height",
    "cg_height_sigma",
    "cg_height_above_roll_axis",
    "ssf",
    "excited",
    "valid",
    "mass",
    "mass_sigma",
    "cg_height_regression",
    "cg_height_regression_sigma",
]


def _read_whole_log(log, signals, dbc, mapping, units, accept_implausible):
    """The whole log as one table, the reader's report in its attrs and its plausibility
    warnings printed (the CG estimators read the log at once, not in chunks)."""
    import pandas as pd

    chunks = open_any(log, signals, dbc, mapping, units, accept_implausible=accept_implausible)
    data = pd.concat(list(chunks), ignore_index=True)
    data.attrs.update(getattr(chunks, "report", {}))
    for message in data.attrs.get("plausibility_warnings", []):
        err_console.print(f"warning: plausibility: {message}", highlight=False, markup=False)
    return data


def _rls_settings(vehicle, formulation, forgetting, min_ay, prior):
    """The regression's settings from the command line, the prior the vehicle file's by default."""
    from ..estimation.cg_height import RlsSettings

    return RlsSettings(
        formulation=int(formulation),
        forgetting=forgetting,
        min_lateral_acceleration=min_ay,
        prior=vehicle.body.cg_height if prior is None else prior,
        prior_covariance=0.1**2,  # the file's CG is known to about +-10 cm
    )


def _estimate_cg(data, vehicle, settings, method, roll_source, prior, bank):
    """The CG height, mass and pitch estimates by ``method``: (estimates, pitch, why no pitch)."""
    import numpy as np

    with err_console.status("estimating the CG height (the first run compiles the observers)"):
        bank_rad = None if bank is None else math.radians(bank)
        if method == "joint-ekf":
            est, mass, pitch, pitch_missing = _joint_cg(data, vehicle, roll_source, prior, bank_rad)
        else:
            from ..monitor.log_cg_height import estimate_log_cg

            # the regression reads h m / k: combined with the pitch, the mass and the priors
            est = estimate_log_cg(data, vehicle, settings, roll_source=roll_source, bank=bank_rad)
            mass = est[["mass", "mass_sigma", "mass_excited"]]
            pitch, pitch_missing = est.attrs["pitch"], est.attrs["pitch_missing"]
        est["mass"] = mass["mass"].to_numpy()
        est["mass_sigma"] = mass["mass_sigma"].to_numpy()
        est.attrs["mass_informative_s"] = float(
            np.diff(data["t"].to_numpy(), prepend=data["t"].iloc[0])[mass["mass_excited"].to_numpy()].sum()
        )
        est.attrs["mass_updates"] = int(mass["mass_excited"].sum())
    return est, pitch, pitch_missing


def _joint_cg(data, vehicle, roll_source, prior, bank_rad):
    """The joint EKF's CG height and mass: (estimates, mass, pitch, why no pitch)."""
    from ..estimation.joint import estimate_cg_height_joint
    from ..estimation.mass import estimate_mass
    from ..estimation.pitch import PitchEstimateError, estimate_pitch_cg_height
    from ..estimation.roll_sources import resolve_roll_source

    resolve_roll_source(data.columns, roll_source)  # a bad --roll-source is refused alike
    mass = estimate_mass(data, vehicle)
    pitch, pitch_missing = None, ""
    try:
        pitch = estimate_pitch_cg_height(data, vehicle, mass=float(mass["mass"].iloc[-1]))
    except PitchEstimateError as exc:  # no suspension channels: no pitch estimate
        pitch_missing = str(exc)
    # the joint filter takes the mass estimate's final value as its mass prior
    prior_vehicle = vehicle
    if prior is not None:
        prior_vehicle = vehicle.with_changes(body={"cg_height": prior})
    est = estimate_cg_height_joint(
        data,
        prior_vehicle,
        bank=bank_rad,
        mass=float(mass["mass"].iloc[-1]),
        mass_sigma=float(mass["mass_sigma"].iloc[-1]),
    )
    mass = mass.assign(mass=est["mass"].to_numpy(), mass_sigma=est["mass_sigma"].to_numpy())
    est["cg_height_regression"] = est["cg_height"].to_numpy()
    est["cg_height_regression_sigma"] = est["cg_height_sigma"].to_numpy()
    return est, mass, pitch, pitch_missing


def _cg_summary(est, vehicle, pitch, data, out) -> dict:
    """The --json summary: the estimate, what the log observed and the log's plausibility."""
    from ..estimation.roll_regression import cg_height_summary
    from ..io.logs import PLAUSIBILITY_KEYS
    from ..monitor.log_cg_height import LOG_CG_PRIORS

    pitch_found = pitch is not None and pitch.updates >= 2 and math.isfinite(pitch.sigma)
    mass_observed = est.attrs["mass_updates"] >= LOG_CG_PRIORS.mass_min_updates
    return {
        **cg_height_summary(est, vehicle),
        "regression_cg_height_m": float(est["cg_height_regression"].iloc[-1]),
        "regression_cg_height_sigma_m": float(est["cg_height_regression_sigma"].iloc[-1]),
        "roll_source": est.attrs.get("roll_source", "joint-ekf"),
        "roll_source_detail": est.attrs.get("roll_source_detail", ""),
        "mass_observed": bool(mass_observed),
        "roll_stiffness_observed": bool(pitch_found),
        "mass_factor": est.attrs.get("mass_factor"),
        "roll_stiffness_factor": est.attrs.get("roll_stiffness_factor"),
        "final_mass_kg": float(est["mass"].iloc[-1]),
        "final_mass_sigma_kg": float(est["mass_sigma"].iloc[-1]),
        "mass_informative_s": est.attrs["mass_informative_s"],
        "vehicle_mass_kg": vehicle.body.mass,
        "pitch_cg_height_m": float(pitch.cg_height) if pitch_found else None,
        "pitch_cg_height_sigma_m": float(pitch.sigma) if pitch_found else None,
        "pitch_informative_s": pitch.informative_s if pitch is not None else 0.0,
        "out": out,
        **{k: data.attrs[k] for k in PLAUSIBILITY_KEYS if k in data.attrs},
    }


def _warn_uninformative(summary: dict, roll_source, min_ay: float) -> None:
    """Warn (stderr) when the log was never, or too briefly, informative for the regression."""
    if not summary["informative"]:
        err_console.print(
            "warning: the log was never informative enough (no sample with |a_y| in "
            f"{min_ay:g}-6 m/s^2, |roll| > 0.5 deg and a bounded roll rate"
            + (
                "; with the roll from the observer, the yaw rate steady for 1 s"
                if roll_source == "observer"
                else ""
            )
            + "); the CG height is the prior",
            highlight=False,
        )
    elif summary["informative_s"] < 2.0:
        err_console.print(
            f"warning: only {summary['informative_s']:.1f} s of the log were informative; the estimate stays "
            "close to the prior (a steady turn at 0.15-0.6 g for 5 s or more pins it down)",
            highlight=False,
        )


def _note_unobserved(summary: dict) -> None:
    """Note (stderr) the mass and the roll stiffness the log did not show: their priors stay in the sigma."""
    from ..monitor.log_cg_height import LOG_CG_PRIORS

    if not summary["mass_observed"]:
        err_console.print(
            "note: no mass from the log (it needs drive_torque, brake_torque and a speed change driving "
            "straight): the CG height's sigma carries the mass prior's "
            f"+-{100 * LOG_CG_PRIORS.mass_std:.0f} % (a payload reads as a raised CG)",
            highlight=False,
        )
    if not summary["roll_stiffness_observed"]:
        err_console.print(
            "note: no CG height from pitch (it needs the four suspension deflections and braking or "
            "accelerating): the CG height's sigma carries the roll stiffness prior's "
            f"+-{100 * LOG_CG_PRIORS.roll_stiffness_std:.1f} %",
            highlight=False,
        )


def _print_cg(summary: dict, pitch, pitch_missing: str, out) -> None:
    """The human-readable answer: the combined CG height and mass, the regression's, the pitch's."""
    console().print(
        f"CG height {summary['final_cg_height_m']:.3f} +- {summary['final_cg_height_sigma_m']:.3f} m above "
        f"the ground (SSF {summary['static_stability_factor']:.2f}; "
        f"roll axis from the {summary['roll_axis_source']}; roll from the {summary['roll_source']}: "
        f"{summary['roll_source_detail'] or 'the joint filter'}) "
        f"after {summary['updates']} updates, informative {summary['informative_s']:.1f} s (vehicle file: "
        f"{summary['vehicle_cg_height_m']:.3f} m); mass {summary['final_mass_kg']:.0f} +- "
        f"{summary['final_mass_sigma_kg']:.0f} kg, informative {summary['mass_informative_s']:.1f} s "
        f"(vehicle file: {summary['vehicle_mass_kg']:.0f} kg) -> {out}",
        highlight=False,
    )
    console().print(
        f"roll regression (h m / k at the estimated mass) {summary['regression_cg_height_m']:.3f}"
        f" +- {summary['regression_cg_height_sigma_m']:.3f} m",
        highlight=False,
    )
    if pitch is None:
        console().print(f"CG height from pitch: none ({pitch_missing})", highlight=False)
    elif not summary["roll_stiffness_observed"]:
        console().print(
            "CG height from pitch: no braking or accelerating in the log"
            " (|dv/dt| > 1 m/s^2 driving straight)",
            highlight=False,
        )
    else:
        console().print(
            f"CG height from pitch {summary['pitch_cg_height_m']:.3f}"
            f" +- {summary['pitch_cg_height_sigma_m']:.3f} m"
            f" (at the estimated mass; independent of the roll stiffness), informative"
            f" {summary['pitch_informative_s']:.1f} s",
            highlight=False,
        )
