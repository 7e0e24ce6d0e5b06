"""``rollover vehicles``, ``rollover vehicle show`` and ``rollover vehicle import``."""

from __future__ import annotations

import math

import click

from ..names import DEFAULT_VEHICLE
from ._common import check_outputs, console, echo_json, fail, print_table, user_errors

# the vehicle file's fields and their units (rollover.vehicle.record: SI throughout)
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
    "lateral_compliance": "m/N",
    "ratio": "-",
    "max_road_wheel_angle": "rad",
    "brake_front_share": "-",
    "max_drive_torque": "N m",
    "speed_hold_gain": "1/s",
    "model": "",
    "file": "",
    "file_rear": "",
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
    from ..vehicle.record import load_vehicle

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
    from ..vehicle.record import preset_names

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
    """Inspect one vehicle, or import one from another tool's parameter files."""


@vehicle_group.command("show")
@click.argument("name", required=False, default=DEFAULT_VEHICLE)
@click.option("--toml", "as_toml", is_flag=True, help="Print exactly the TOML that --vehicle FILE loads.")
def vehicle_show(name: str, as_toml: bool) -> None:
    """Print a vehicle (a preset NAME or a TOML file; default: the default vehicle), with units."""
    from ..vehicle.record import load_vehicle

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
    sources = field_sources(name, v)
    for sec, values in v.to_dict().items():
        if not isinstance(values, dict) or sec == "sources":
            continue
        print_table(
            ("field", "value", "unit", "source"),
            [(k, _value(val), field_unit(k), sources.get(f"{sec}.{k}", "")) for k, val in values.items()],
            title=f"[{sec}]",
            right=(False, True, False, False),
            out=con,
        )


def field_sources(name: str, vehicle) -> dict[str, str]:
    """Where each value of a vehicle came from: its ``[sources]``, else its file or a default.

    Parameters
    ----------
    name : str
        The preset name or TOML path the vehicle was loaded from.
    vehicle : Vehicle
        The loaded vehicle.

    Returns
    -------
    dict
        ``"section.field" -> source``.
    """
    import tomllib
    from importlib import resources
    from pathlib import Path

    from ..vehicle.record import preset_names

    if name in preset_names():
        text = resources.files("rollover.data.vehicles").joinpath(f"{name}.toml").read_text("utf-8")
        origin = f"preset {name}"
    else:
        text = Path(name).read_text(encoding="utf-8")
        origin = Path(name).name
    raw = tomllib.loads(text)
    given = dict(vehicle.sources)
    out: dict[str, str] = {}
    for sec, values in vehicle.to_dict().items():
        if not isinstance(values, dict) or sec == "sources":
            continue
        for key in values:
            path = f"{sec}.{key}"
            if path in given:
                out[path] = given[path]
            elif key in raw.get(sec, {}):
                out[path] = origin
            else:
                out[path] = "rollover default"
    return out


@vehicle_group.command("import")
@click.argument("source", type=click.Path(dir_okay=False))
@click.option(
    "--from", "kind", type=click.Choice(["commonroad"]), required=True, help="The format of SOURCE."
)
@click.option(
    "--out", "out", type=click.Path(dir_okay=False), required=True, help="The vehicle TOML to write."
)
@click.option(
    "--tire", "tire", type=click.Path(dir_okay=False), help="An MF 5.2/6.1 .tir file for the tires."
)
@click.option("--tire-rear", "tire_rear", type=click.Path(dir_okay=False), help="A .tir for the rear tires.")
@click.option("--tire-params", type=click.Path(dir_okay=False), help="CommonRoad's parameters_tire.yaml.")
@click.option("--name", default=None, help="The vehicle's name (default: the file's stem).")
@click.option("--json", "as_json", is_flag=True, help="Print what was mapped and not carried as JSON.")
def vehicle_import(
    source: str,
    kind: str,
    out: str,
    tire: str | None,
    tire_rear: str | None,
    tire_params: str | None,
    name: str | None,
    as_json: bool,
) -> None:
    """Write a vehicle TOML from another tool's parameter file (CommonRoad's vehicles 1-4).

    Every parameter our model has is mapped, with its source in the TOML's [sources]; the
    parameters it cannot carry are listed with the reason. With --tire the tires are the
    MF 6.1 tire of that .tir (tire.model = "mf61"), referenced relative to --out's folder.
    """
    import os
    from pathlib import Path

    import tomli_w

    check_outputs(out=out)

    from ..vehicle.importer import from_commonroad, with_tir
    from ..vehicle.record import VehicleError

    try:
        imported = from_commonroad(source, tire_params=tire_params, name=name)
        not_carried = dict(imported.not_carried)
        vehicle = imported.vehicle
        if tire_rear and not tire:
            raise click.UsageError("--tire-rear needs --tire")
        if tire:
            tired = with_tir(vehicle, tire, rear=tire_rear)
            vehicle = tired.vehicle
            not_carried.update({f".tir {k}": why for k, why in tired.not_carried.items()})
    except user_errors() as exc:
        fail(exc)
    data = vehicle.to_dict()
    folder = Path(out).resolve().parent
    for key in ("file", "file_rear"):
        if data["tire"].get(key):
            data["tire"][key] = os.path.relpath(data["tire"][key], folder)
    header = f"# rollover vehicle file: {vehicle.name}, imported from {Path(source).name} ({kind})\n"
    try:
        Path(out).write_text(header + tomli_w.dumps(data), encoding="utf-8")
    except OSError as exc:
        fail(VehicleError(f"cannot write {out}: {exc.strerror}"))
    if as_json:
        echo_json(
            {
                "out": str(out),
                "mapped": [{"field": k, "source": v} for k, v in vehicle.sources],
                "not_carried": [{"parameter": k, "reason": v} for k, v in sorted(not_carried.items())],
            }
        )
        return
    con = console()
    con.print(f"wrote {out}: {len(vehicle.sources)} values mapped", markup=False, highlight=False)
    print_table(
        ("parameter", "not carried because"),
        sorted(not_carried.items()),
        title=f"{Path(source).name}: parameters the model cannot carry",
        right=(False, False),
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
