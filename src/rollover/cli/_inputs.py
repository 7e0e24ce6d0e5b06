"""Options shared by several commands, checked in the user's units, and their SI translation.

An option's value is checked when click parses it (a callback): a refused value exits 2
with click's ``Invalid value for '--speed': ...``, naming the option and echoing the value
in the unit the user typed (km/h, deg, s).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import click

from .. import names as builtin
from ..names import DEFAULT_VEHICLE
from ._common import RegistryChoice, number

if TYPE_CHECKING:
    from ..maneuvers.record import Maneuver

# maneuvers whose --amplitude is a handwheel amplitude (ramp and swept: their maximum)
AMPLITUDE_MANEUVERS = ("step", "constant", "j-turn", "sine-with-dwell", "fishhook", "ramp", "swept")

TABLE_HELP = (
    "CSV steering table for --maneuver table: a time column 't' (or 'time') [s] and one of "
    "'handwheel' [rad], 'handwheel_deg', 'steer' [rad, road wheel] or 'steer_deg'; optional "
    "'brake_torque' and 'drive_torque' [N m]. Linear between rows, held after the last; the run "
    "lasts to the last time (docs/log-format.md)."
)


def in_range(lo: float, hi: float, unit: str, *, low_open: bool = False, high_open: bool = False):
    """A click callback refusing values outside ``[lo, hi]`` (ends open on request).

    Parameters
    ----------
    lo, hi : float
        The accepted range, in the option's own unit.
    unit : str
        The unit the user typed, echoed in the message.
    low_open, high_open : bool
        Exclude that end.

    Returns
    -------
    callable
        ``callback(ctx, param, value)`` for ``click.option``.
    """

    def check(ctx: click.Context, param: click.Parameter, value):
        if value is None:
            return value
        shown = f"{number(value)} {unit}".rstrip()
        if not math.isfinite(value):
            raise click.BadParameter(f"must be finite, got {shown}", ctx, param)
        if (value <= lo if low_open else value < lo) or (value >= hi if high_open else value > hi):
            left, right = "(" if low_open else "[", ")" if high_open else "]"
            raise click.BadParameter(
                f"must be in {left}{number(lo)}, {number(hi)}{right} {unit}, got {shown}".replace("  ", " "),
                ctx,
                param,
            )
        return value

    return check


def friction_factor(ctx: click.Context, param: click.Parameter, value):
    """A click callback: a road friction factor must be finite and in [0.05, 2].

    Parameters
    ----------
    ctx : click.Context
        The click context.
    param : click.Parameter
        The option.
    value : float or None
        The friction factor given (dimensionless).

    Returns
    -------
    float or None
    """
    if value is None:
        return value
    from ..physics.road import FRICTION_MAX, FRICTION_MIN

    if not (math.isfinite(value) and FRICTION_MIN <= value <= FRICTION_MAX):
        raise click.BadParameter(
            f"must be a finite friction factor in [{number(FRICTION_MIN)}, {number(FRICTION_MAX)}] "
            f"(1: the tire's own friction), got {number(value)}",
            ctx,
            param,
        )
    return value


def table_path(ctx: click.Context, param: click.Parameter, value):
    """A click callback: an output table path must end in .csv or .parquet (Parquet: pyarrow installed).

    Parameters
    ----------
    ctx : click.Context
        The click context.
    param : click.Parameter
        The option.
    value : str or None
        The path given.

    Returns
    -------
    str or None
    """
    if value is not None and Path(value).suffix.lower() not in (".csv", ".parquet"):
        raise click.BadParameter(f"must end in .csv or .parquet, got {value}", ctx, param)
    if value is not None and Path(value).suffix.lower() == ".parquet":
        from ..errors import MissingExtraError
        from ..runtime.optional import require

        try:  # before any work: a run's table is written after the run
            require("pyarrow.parquet", extra="parquet", purpose="writing Parquet files")
        except MissingExtraError as exc:
            raise click.ClickException(str(exc)) from None
    return value


def vehicle_option(default: str | None = DEFAULT_VEHICLE, help: str = "Preset name or vehicle TOML file."):
    """The ``--vehicle`` option.

    Parameters
    ----------
    default : str or None
        Default preset.
    help : str
        Help text.

    Returns
    -------
    callable
        A click decorator.
    """
    return click.option(
        "--vehicle", "vehicle_name", default=default, show_default=default is not None, help=help
    )


_RUN_OPTIONS = [
    vehicle_option(),
    click.option(
        "--maneuver",
        default="fishhook",
        show_default=True,
        type=RegistryChoice(
            "rollover.standards.procedures:MANEUVERS", builtin.MANEUVERS, extra=("tilt-table",)
        ),
        help="Driver input program.",
    ),
    click.option(
        "--amplitude",
        type=float,
        default=None,
        callback=in_range(0.0, 1080.0, "deg"),
        help="Handwheel amplitude [deg] in [0, 1080] (0: straight ahead); default a multiple of the "
        "0.3 g reference angle.",
    ),
    click.option("--direction", type=click.Choice(["left", "right"]), default="left", show_default=True),
    click.option(
        "--start",
        type=float,
        default=1.0,
        show_default=True,
        callback=in_range(0.0, 3600.0, "s"),
        help="Start of steer [s].",
    ),
    click.option(
        "--rate",
        type=float,
        default=None,
        callback=in_range(0.0, 7200.0, "deg/s", low_open=True),
        help="Handwheel rate [deg/s] (ramp, step, J-turn, fishhook; tilt-table: tilt rate).",
    ),
    click.option("--table", "table_file", type=click.Path(dir_okay=False), default=None, help=TABLE_HELP),
    click.option(
        "--speed",
        type=float,
        default=80.0,
        show_default=True,
        callback=in_range(0.0, 360.0, "km/h"),
        help="Entry speed [km/h] (0: at rest).",
    ),
    click.option(
        "--bank",
        type=float,
        default=0.0,
        show_default=True,
        callback=in_range(-60.0, 60.0, "deg"),
        help="Road bank [deg], positive lowers the right edge.",
    ),
    click.option(
        "--grade",
        type=float,
        default=0.0,
        show_default=True,
        callback=in_range(-45.0, 45.0, "deg"),
        help="Road grade [deg], positive uphill.",
    ),
    click.option(
        "--curvature",
        type=float,
        default=0.0,
        show_default=True,
        callback=in_range(-1.0, 1.0, "1/m"),
        help="Road curvature [1/m].",
    ),
    click.option(
        "--friction",
        type=float,
        default=None,
        callback=friction_factor,
        help="Road friction factor mu in [0.05, 2] (dimensionless; 1, the default, is the tire's own "
        "friction; 0.5 halves the grip at the same cornering stiffness). With --road, sets the friction "
        "of a file without a 'friction' column.",
    ),
    click.option(
        "--road",
        "road_file",
        type=click.Path(exists=True, dir_okay=False),
        default=None,
        help="Road CSV: 'distance' [m] or 'time' [s], and any of 'bank' [rad] or 'bank_deg', "
        "'grade' [rad] or 'grade_deg', 'curvature' [1/m], 'friction' (the friction factor, in "
        "[0.05, 2]; 1 when absent). Linear between rows, held beyond the ends (docs/model.md).",
    ),
    click.option(
        "--duration",
        type=float,
        default=None,
        callback=in_range(0.0, 36000.0, "s", low_open=True),
        help="Simulated time [s]; default the maneuver's.",
    ),
    click.option(
        "--dt",
        type=float,
        default=None,
        callback=in_range(1e-6, 0.02, "s"),
        help="Integration step [s]; default 5 ms with etdrk4 (the full car), else 1 ms.",
    ),
]


def run_options(func):
    """Add the vehicle, maneuver and road options shared by the run commands.

    Parameters
    ----------
    func : callable
        The command function.

    Returns
    -------
    callable
    """
    for option in reversed(_RUN_OPTIONS):
        func = option(func)
    return func


def _maneuver(name, vehicle, speed, amplitude, direction, start, rate, table_file) -> Maneuver:
    """The named maneuver; amplitude 0 is the same program with the handwheel at zero."""
    from ..standards.procedures import build

    kwargs = {"direction": direction, "start": start, "table": table_file}
    kwargs["rate"] = None if rate is None else math.radians(rate)
    amp = None if amplitude is None else math.radians(amplitude)
    return build(name, vehicle, speed, amplitude=amp, **kwargs)


def run_inputs(
    vehicle_name,
    maneuver,
    amplitude,
    direction,
    start,
    rate,
    table_file,
    speed,
    bank,
    grade,
    curvature,
    road_file,
    duration,
    dt=None,
    friction=None,
):
    """Vehicle, maneuver, speed [m/s] and road from the run options (deg, km/h).

    Parameters
    ----------
    vehicle_name, maneuver, amplitude, direction, start, rate, table_file, speed, bank, grade,
    curvature, road_file, duration, dt
        The options of :func:`run_options`, in their command-line units.
    friction : float, optional
        ``--friction``: the road's friction factor (1 when omitted); with ``--road`` only for
        a file without a ``friction`` column.

    Returns
    -------
    (Vehicle, Maneuver, float, Road)
    """
    if maneuver == "table" and not table_file:
        raise click.UsageError("--maneuver table needs a CSV file (--table FILE)")
    from ..maneuvers.record import Maneuver
    from ..physics.road import Road
    from ..vehicle.record import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    v = speed / 3.6
    if maneuver == "tilt-table":
        sign = 1 if direction == "right" else -1
        road = Road.tilt_table(
            rate=math.radians(rate or 1.0) * sign,
            max_bank=math.radians(60),
            start=start,
            friction=1.0 if friction is None else friction,
        )
        man = Maneuver("tilt-table", duration=duration or 62.0, description="tilt table")
        return vehicle, man, 0.0, road
    if road_file:
        road = Road.from_csv(road_file)
        if friction is not None:
            if "friction" in road_columns(road_file):
                raise click.UsageError(
                    f"{road_file} has a 'friction' column: give the friction there or with "
                    "--friction, not both"
                )
            road = Road.piecewise(
                road.key, road.bank, road.grade, road.curvature, road.by_time, [friction] * len(road.key)
            )
    else:
        mu = 1.0 if friction is None else friction
        road = Road.constant(math.radians(bank), math.radians(grade), curvature, friction=mu)
    man = _maneuver(maneuver, vehicle, v, amplitude, direction, start, rate, table_file)
    return vehicle, man, v, road


def road_columns(path) -> list[str]:
    """The column names of a road CSV (its header line).

    Parameters
    ----------
    path : str or Path
        The road file.

    Returns
    -------
    list of str
    """
    import pandas as pd

    return [str(c).strip() for c in pd.read_csv(path, nrows=0).columns]


MAP_OPTION = click.option(
    "--map",
    "mapping",
    multiple=True,
    metavar="COLUMN=NAME",
    help="Read our column COLUMN from the log's column NAME (repeatable). COLUMN is one of our "
    "log column names (t, meas_vx, meas_ay, meas_yaw_rate, meas_roll_rate, meas_susp_fl ... "
    "meas_tilt, meas_handwheel, road_bank, road_grade, roll, ltr; docs/log-format.md).",
)


def unit_pairs(ctx: click.Context, param: click.Parameter, value):
    """A click callback: refuse a ``--unit`` of the wrong kind for its column (exit 2).

    ``--unit meas_ay=km/h`` names a speed for an acceleration: the message names the column,
    its kind and the units it takes. Unknown columns and units are left to the log's reader,
    whose message lists the known ones.

    Parameters
    ----------
    ctx : click.Context
        The click context.
    param : click.Parameter
        The option.
    value : tuple of str
        The ``COLUMN=UNIT`` pairs.

    Returns
    -------
    tuple of str
    """
    from ..io.unit_kinds import unit_kind_problem

    for item in value or ():
        if "=" not in item:
            continue  # parse_pairs names it
        column, unit = (part.strip() for part in item.split("=", 1))
        wrong = unit_kind_problem(column, unit)
        if wrong:
            raise click.BadParameter(f"{item}: {wrong}", ctx, param)
    return value


UNIT_OPTION = click.option(
    "--unit",
    "units",
    multiple=True,
    metavar="COLUMN=UNIT",
    callback=unit_pairs,
    help="Our column COLUMN (the same names as --map, after mapping) is in UNIT in the log: "
    "deg, deg/s, g, km/h, mph, mm, ms, us, ns, kN ... (repeatable); a unit of another kind "
    "(km/h for an acceleration) is refused.",
)
ACCEPT_IMPLAUSIBLE_OPTION = click.option(
    "--accept-implausible",
    is_flag=True,
    help="Read a log that fails the plausibility checks (a clock or unit slip: docs/log-format.md) "
    "anyway: the refusals become warnings and the outputs say plausibility_overridden.",
)


def log_vehicle(vehicle_name: str | None, signals=None) -> str:
    """The vehicle of a log: ``--vehicle``, else the signal map's ``vehicle``; never a guess.

    Parameters
    ----------
    vehicle_name : str or None
        ``--vehicle``.
    signals : str or SignalMap, optional
        The signal map (its file), whose top-level ``vehicle`` names the log's vehicle.

    Returns
    -------
    str

    Raises
    ------
    click.UsageError
        Neither names one (exit 2): a one-line message listing the presets.
    """
    if vehicle_name:
        return vehicle_name
    if signals is not None:
        from ..io.readers import SignalMap, load_signal_map

        smap = signals if isinstance(signals, SignalMap) else load_signal_map(signals)
        if smap.vehicle:
            return smap.vehicle
    from ..vehicle.record import preset_names

    raise click.UsageError(
        "a log needs its vehicle: give --vehicle NAME (or a vehicle TOML file, or vehicle = ... in "
        f"the signal map); the vehicle is never guessed; presets: {', '.join(preset_names())}"
    )


SIGNALS_OPTION = click.option(
    "--signals",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="Signal map TOML: which channel, DBC signal or ROS field feeds each log column, its unit, "
    "sign and rate, the IMU frame (docs/logs.md). Needed for MDF, CAN traces and ROS 2 bags.",
)
DBC_OPTION = click.option(
    "--dbc",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="DBC file decoding a CAN trace (.asc, .blf, .log, .trc).",
)


def open_any(
    path, signals=None, dbc=None, mapping=(), units=(), chunk_rows: int = 20000, accept_implausible=False
):
    """A log's chunks: our CSV/Parquet with --map/--unit, or any reader with a signal map.

    Parameters
    ----------
    path : str
        The log.
    signals : str, optional
        Signal map TOML.
    dbc : str, optional
        DBC file.
    mapping, units : tuple of str
        ``--map`` and ``--unit`` pairs (our CSV/Parquet only).
    chunk_rows : int
        Rows a chunk.
    accept_implausible : bool
        ``--accept-implausible``: read a log failing the plausibility checks, flagged.

    Returns
    -------
    iterable of pandas.DataFrame
        With a ``report`` dict (plausibility warnings, the clock's start ...).
    """
    from ..io.logs import LogError, iter_log, parse_pairs
    from ..io.readers import kind_of, open_log

    kind = kind_of(path)
    if (mapping or units) and (signals or kind != "table"):
        raise LogError("--map and --unit rename our CSV/Parquet columns; with another log type use --signals")
    if signals is None and dbc is None and kind == "table":
        return iter_log(
            path,
            chunk_rows=chunk_rows,
            mapping=parse_pairs(mapping, "--map"),
            units=parse_pairs(units, "--unit"),
            accept_implausible=accept_implausible,
        )
    return open_log(path, signals, dbc, chunk_rows=chunk_rows, accept_implausible=accept_implausible)
