"""``rollover vehicles`` and ``rollover vehicle show``."""

from __future__ import annotations

import math

import click

from ..vehicle import DEFAULT_VEHICLE
from ._common import console, echo_json, fail, print_table, user_errors

# the vehicle file's fields and their units (rollover.vehicle: SI throughout)
FIELD_UNITS = {
    "mass": "kg",
    "sprung_mass": "kg",
    "unsprung_mass_front": "kg (one wheel)",
    "unsprung_mass_rear": "kg (one wheel)",
    "roll_inertia": "kg m^2",
    "pitch_inertia": "kg m^2",
    "yaw_inertia": "kg m^2",
    "cg_to_front_axle": "m",
    "cg_to_rear_axle": "m",
    "track_front": "m",
    "track_rear": "m",
    "cg_height": "m",
    "mount_below_cg": "m",
    "spring_front": "C1 [N/m], C2 [1/m], C3 [m]",
    "spring_rear": "C1 [N/m], C2 [1/m], C3 [m]",
    "damping_front": "N s/m",
    "damping_rear": "N s/m",
    "anti_roll_front": "N/m",
    "anti_roll_rear": "N/m",
    "bump_travel": "m",
    "bump_stiffness": "N/m",
    "rebound_travel": "m",
    "rebound_stiffness": "N/m",
    "roll_steer_front": "rad/rad",
    "roll_steer_rear": "rad/rad",
    "radius": "m",
    "wheel_inertia": "kg m^2",
    "vertical_stiffness": "N/m",
    "camber_thrust": "N/rad",
    "nominal_load": "N",
    "rolling_radius_load_share": "-",
    "ratio": "-",
    "max_road_wheel_angle": "rad",
    "brake_front_share": "-",
    "max_drive_torque": "N m",
    "speed_hold_gain": "1/s",
}
_POLY = "c0 + c1 Fz + c2 Fz^2, Fz [N]"


def field_unit(name: str) -> str:
    """The unit of a vehicle-file field (magic-formula coefficients: polynomials in Fz).

    Parameters
    ----------
    name : str
        Field name.

    Returns
    -------
    str
        The unit, ``-`` for dimensionless numbers, ``""`` for flags and names.
    """
    if name in FIELD_UNITS:
        return FIELD_UNITS[name]
    if name.rsplit("_", 1)[-1] in ("b", "c", "d", "e") and name.split("_")[0] in (
        "lateral",
        "tracking",
        "braking",
    ):
        return _POLY
    return ""


def _preset_row(name: str) -> dict:
    from ..vehicle import load_vehicle

    v = load_vehicle(name)
    return {
        "name": name,
        "default": name == DEFAULT_VEHICLE,
        "description": v.description,
        "mass_kg": v.body.mass,
        "track_m": v.track,
        "cg_height_m": v.body.cg_height,
        "static_stability_factor": v.static_stability_factor,
        "critical_roll_deg": math.degrees(v.critical_roll),
    }


@click.command("vehicles")
@click.option("--json", "as_json", is_flag=True, help="Emit the list as JSON.")
def vehicles_cmd(as_json: bool) -> None:
    """List the bundled vehicle presets."""
    from ..vehicle import preset_names

    rows = [_preset_row(name) for name in preset_names()]
    if as_json:
        echo_json(rows)
        return
    con = console()
    print_table(
        ("name", "mass [kg]", "track [m]", "CG height [m]", "SSF", "tip angle [deg]"),
        [
            (
                r["name"] + (" (default)" if r["default"] else ""),
                f"{r['mass_kg']:.0f}",
                f"{r['track_m']:.3f}",
                f"{r['cg_height_m']:.3f}",
                f"{r['static_stability_factor']:.3f}",
                f"{r['critical_roll_deg']:.1f}",
            )
            for r in rows
        ],
        title="vehicle presets (SSF = track / (2 x CG height))",
        right=(False, True, True, True, True, True),
        out=con,
    )
    for r in rows:
        con.print(f"  {r['name']}: {r['description']}", markup=False, highlight=False)


@click.group("vehicle")
def vehicle_group() -> None:
    """Inspect one vehicle."""


@vehicle_group.command("show")
@click.argument("name", required=False, default=DEFAULT_VEHICLE)
@click.option("--toml", "as_toml", is_flag=True, help="Print exactly the TOML that --vehicle FILE loads.")
def vehicle_show(name: str, as_toml: bool) -> None:
    """Print a vehicle (a preset NAME or a TOML file; default: the default vehicle), with units."""
    from ..vehicle import load_vehicle

    try:
        v = load_vehicle(name)
    except user_errors() as exc:
        fail(exc)
    if as_toml:
        click.echo(v.to_toml(), nl=False)
        return
    con = console()
    con.print(f"{v.name}: {v.description}", markup=False, highlight=False)
    print_table(
        ("figure", "value", "unit"),
        [
            ("wheelbase", f"{v.wheelbase:.3f}", "m"),
            ("track", f"{v.track:.3f}", "m"),
            ("CG height", f"{v.body.cg_height:.3f}", "m"),
            ("static stability factor", f"{v.static_stability_factor:.3f}", "-"),
            ("static tip angle", f"{math.degrees(v.critical_roll):.1f}", "deg"),
            ("static tire loads FL/FR/RR/RL", ", ".join(f"{f:.0f}" for f in v.static_loads), "N"),
            (
                "spring compressions FL/FR/RR/RL",
                ", ".join(f"{h * 1000:.1f}" for h in v.static_compressions),
                "mm",
            ),
        ],
        right=(False, True, False),
        out=con,
    )
    for sec, values in v.to_dict().items():
        if not isinstance(values, dict):
            continue
        print_table(
            ("field", "value", "unit"),
            [(k, _value(val), field_unit(k)) for k, val in values.items()],
            title=f"[{sec}]",
            right=(False, True, False),
            out=con,
        )


def _value(val) -> str:
    if isinstance(val, bool):
        return "true" if val else "false"
    if isinstance(val, (list, tuple)):
        return ", ".join(f"{x:.6g}" if isinstance(x, float) else str(x) for x in val)
    if isinstance(val, float):
        return f"{val:.6g}"
    return str(val)
