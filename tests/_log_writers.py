"""Write one simulated drive as other loggers would: MDF4, a CAN trace + DBC, a ROS 2 bag.

Used by tests/test_readers.py and tests/_fuzz_cases.py (tools/validation/fuzz_logs.py); every file
is generated here from the drive, nothing is checked in.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from rollover.units import DEG, GRAVITY, KMH

# MDF channel names, units and the factor from SI to them
MDF_CHANNELS = {
    "meas_vx": ("VehSpd", "km/h", 1 / KMH),
    "meas_ay": ("LatAcc", "g", 1 / GRAVITY),
    "meas_yaw_rate": ("YawRate", "deg/s", 1 / DEG),
    "meas_roll_rate": ("RollRate", "deg/s", 1 / DEG),
    "meas_susp_fl": ("SuspFL", "mm", 1e3),
    "meas_susp_fr": ("SuspFR", "mm", 1e3),
    "meas_susp_rr": ("SuspRR", "mm", 1e3),
    "meas_susp_rl": ("SuspRL", "mm", 1e3),
    "meas_tilt": ("Tilt", "deg", 1 / DEG),
    "meas_handwheel": ("SteerAngle", "deg", 1 / DEG),
}
FRD = ("meas_ay", "meas_yaw_rate")  # the MDF's IMU is forward-right-down


def mdf_signal_map(path: Path, speed_rate_hz: float = 50.0) -> Path:
    lines = ['[frame]\nimu = "frd"\n', "[clock]\nrate_hz = 100\n"]
    for column, (name, unit, _) in MDF_CHANNELS.items():
        rate = f"\nrate_hz = {speed_rate_hz:g}" if column == "meas_vx" else ""
        lines.append(f'[signals.{column}]\nchannel = "{name}"\nunit = "{unit}"{rate}\n')
    path.write_text("\n".join(lines))
    return path


def write_mdf(drive: pd.DataFrame, path: Path, version: str = "4.10", speed_every: int = 2) -> Path:
    """The drive as MDF: other names and units (km/h, g, deg/s, mm, deg), an FRD IMU, the
    speed at half the rate."""
    from asammdf import MDF, Signal

    t = drive["t"].to_numpy(dtype=float)
    mdf = MDF(version=version)
    fast, slow = [], []
    for column, (name, unit, factor) in MDF_CHANNELS.items():
        v = drive[column].to_numpy(dtype=float) * factor * (-1.0 if column in FRD else 1.0)
        if column == "meas_vx":
            slow.append(Signal(samples=v[::speed_every], timestamps=t[::speed_every], name=name, unit=unit))
        else:
            fast.append(Signal(samples=v, timestamps=t, name=name, unit=unit))
    mdf.append(fast, comment="IMU and chassis, 100 Hz")
    mdf.append(slow, comment="wheel speed, 50 Hz")
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


# CAN: five 8-byte messages of two signed 32-bit signals each, factor 1e-6 (km/h for the speed)
CAN_MESSAGES = [
    (0x101, "Chassis1", [("VehSpd", "meas_vx", "km/h"), ("LatAcc", "meas_ay", "m/s^2")]),
    (0x102, "Chassis2", [("YawRate", "meas_yaw_rate", "rad/s"), ("RollRate", "meas_roll_rate", "rad/s")]),
    (0x103, "Susp1", [("SuspFL", "meas_susp_fl", "m"), ("SuspFR", "meas_susp_fr", "m")]),
    (0x104, "Susp2", [("SuspRR", "meas_susp_rr", "m"), ("SuspRL", "meas_susp_rl", "m")]),
    (0x105, "Steer", [("Tilt", "meas_tilt", "rad"), ("SteerAngle", "meas_handwheel", "rad")]),
]
CAN_FACTOR = 1e-6


def dbc_text() -> str:
    out = ['VERSION ""', "", "NS_ :", "", "BS_:", "", "BU_: ECU", ""]
    for frame_id, name, sigs in CAN_MESSAGES:
        out.append(f"BO_ {frame_id} {name}: 8 ECU")
        for i, (sig, _, unit) in enumerate(sigs):
            out.append(f' SG_ {sig} : {32 * i}|32@1- ({CAN_FACTOR:g},0) [-2000|2000] "{unit}" Vector__XXX')
        out.append("")
    return "\n".join(out) + "\n"


def can_signal_map(path: Path) -> Path:
    lines = []
    for _, _, sigs in CAN_MESSAGES:
        for sig, column, unit in sigs:
            lines.append(f'[signals.{column}]\nchannel = "{sig}"\nunit = "{unit}"\n')
    path.write_text("[clock]\nrate_hz = 100\n\n" + "\n".join(lines))
    return path


def can_frames(drive: pd.DataFrame):
    """(t, frame id, 8 data bytes) of every frame, in time order."""
    t = drive["t"].to_numpy(dtype=float)
    raw = {}
    for _, _, sigs in CAN_MESSAGES:
        for _, column, unit in sigs:
            v = drive[column].to_numpy(dtype=float) / (KMH if unit == "km/h" else 1.0)
            counts = np.nan_to_num(np.round(v / CAN_FACTOR), nan=0.0, posinf=0.0, neginf=0.0)
            raw[column] = np.clip(counts, -(2**31), 2**31 - 1).astype("<i4")
    for k in range(len(t)):
        for j, (frame_id, _, sigs) in enumerate(CAN_MESSAGES):
            data = b"".join(raw[column][k].tobytes() for _, column, _ in sigs)
            yield t[k] + 1e-4 * j, frame_id, data


def write_can(drive: pd.DataFrame, path: Path, frames=None) -> Path:
    """The drive as a CAN trace; the format by the suffix (.asc, .blf, .log, .trc)."""
    import can

    writer = can.Logger(str(path))
    for t, frame_id, data in frames if frames is not None else can_frames(drive):
        writer.on_message_received(
            can.Message(
                timestamp=float(t), arbitration_id=frame_id, data=data, is_extended_id=False, dlc=len(data)
            )
        )
    writer.stop()
    return path


BAG_T0 = 100.0  # s: bag stamps start here (a zero stamp means "unset" in ROS)
BAG_TOPICS = {
    "meas_ay": ("/imu/data", "linear_acceleration.y"),
    "meas_yaw_rate": ("/imu/data", "angular_velocity.z"),
    "meas_roll_rate": ("/imu/data", "angular_velocity.x"),
    "meas_vx": ("/vehicle/twist", "twist.linear.x"),
    "meas_handwheel": ("/vehicle/steering", "data"),
    "meas_tilt": ("/vehicle/tilt", "data"),
    "meas_susp_fl": ("/suspension/fl", "data"),
    "meas_susp_fr": ("/suspension/fr", "data"),
    "meas_susp_rr": ("/suspension/rr", "data"),
    "meas_susp_rl": ("/suspension/rl", "data"),
}


def bag_signal_map(path: Path, skip=()) -> Path:
    lines = ['[frame]\nimu = "flu"\n', "[clock]\nrate_hz = 100\n"]
    for column, (topic, field) in BAG_TOPICS.items():
        if column not in skip:
            lines.append(f'[signals.{column}]\ntopic = "{topic}"\nchannel = "{field}"\n')
    path.write_text("\n".join(lines))
    return path


def write_bag(drive: pd.DataFrame, path: Path, storage: str = "sqlite3", skip_topics=()) -> Path:
    """The drive as a ROS 2 bag: sensor_msgs/Imu, geometry_msgs/TwistStamped, std_msgs/Float64."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vec, Quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Imu, Twist, TwistStamped, Float64 = (
        T["sensor_msgs/msg/Imu"],
        T["geometry_msgs/msg/Twist"],
        T["geometry_msgs/msg/TwistStamped"],
        T["std_msgs/msg/Float64"],
    )
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    t = drive["t"].to_numpy(dtype=float) + BAG_T0
    cov = np.zeros(9)
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {}
        for topic, msgtype in [
            ("/imu/data", Imu.__msgtype__),
            ("/vehicle/twist", TwistStamped.__msgtype__),
            *((BAG_TOPICS[c][0], Float64.__msgtype__) for c in BAG_TOPICS if BAG_TOPICS[c][1] == "data"),
        ]:
            if topic not in skip_topics:
                conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
        for k in range(len(t)):
            ns = int(round(t[k] * 1e9))
            stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            header = Header(stamp=stamp, frame_id="imu")
            row = drive.iloc[k]
            msgs = {
                "/imu/data": Imu(
                    header=header,
                    orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0),
                    orientation_covariance=cov,
                    angular_velocity=Vec(x=row["meas_roll_rate"], y=0.0, z=row["meas_yaw_rate"]),
                    angular_velocity_covariance=cov,
                    linear_acceleration=Vec(x=0.0, y=row["meas_ay"], z=GRAVITY),
                    linear_acceleration_covariance=cov,
                ),
                "/vehicle/twist": TwistStamped(
                    header=header,
                    twist=Twist(linear=Vec(x=row["meas_vx"], y=0.0, z=0.0), angular=Vec(x=0.0, y=0.0, z=0.0)),
                ),
            }
            for column, (topic, field) in BAG_TOPICS.items():
                if field == "data":
                    msgs[topic] = Float64(data=float(row[column]))
            for topic, msg in msgs.items():
                if topic in conns:
                    w.write(conns[topic], ns, ts.serialize_cdr(msg, msg.__msgtype__))
    return path
