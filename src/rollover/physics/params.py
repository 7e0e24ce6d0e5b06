"""The packed parameter vector the compiled models read.

A :class:`~rollover.vehicle.record.Vehicle` is turned once into a read-only float64 array; the
compiled right-hand sides index it by the named slots below (never by bare numbers).
Derived values (static loads and compressions) are packed too so that the hot path does
no root finding.
"""

from __future__ import annotations

import numpy as np

from ..vehicle.record import GRAVITY, Vehicle
from ..vehicle.tir import read_tir_cached
from .mf61 import N_COEFFICIENTS, pack_coefficients

# -- body ---------------------------------------------------------------------------------
MASS = 0
SPRUNG_MASS = 1
UNSPRUNG_FRONT = 2
UNSPRUNG_REAR = 3
ROLL_INERTIA = 4
PITCH_INERTIA = 5
YAW_INERTIA = 6
CG_TO_FRONT = 7
CG_TO_REAR = 8
TRACK_FRONT = 9
TRACK_REAR = 10
CG_HEIGHT = 11
MOUNT_BELOW_CG = 12
# -- suspension ---------------------------------------------------------------------------
SPRING_FRONT = 13  # 3 slots: C1, C2, C3
SPRING_REAR = 16  # 3 slots
DAMPING_FRONT = 19
DAMPING_REAR = 20
ANTI_ROLL_FRONT = 21
ANTI_ROLL_REAR = 22
BUMP_TRAVEL = 23
BUMP_STIFFNESS = 24
REBOUND_TRAVEL = 25
REBOUND_STIFFNESS = 26
ROLL_STEER_FRONT = 27
ROLL_STEER_REAR = 28
# -- tire ---------------------------------------------------------------------------------
TIRE_RADIUS = 29
WHEEL_INERTIA = 30
TIRE_VERTICAL_STIFFNESS = 31
CAMBER_THRUST = 32
NOMINAL_LOAD = 33
FRICTION_ELLIPSE = 34
TIRE_LATERAL = 35  # 12 slots: B, C, D, E polynomials (3 each)
TIRE_TRACKING = 47  # 12 slots
TIRE_BRAKING = 59  # 12 slots
# -- steering and drivetrain ----------------------------------------------------------------
STEERING_RATIO = 71
ACKERMANN = 72
MAX_ROAD_WHEEL_ANGLE = 73
DRIVE_FRONT_SHARE = 74
BRAKE_FRONT_SHARE = 75
MAX_DRIVE_TORQUE = 76
SPEED_HOLD_GAIN = 77
# -- derived ------------------------------------------------------------------------------
STATIC_COMPRESSION = 78  # 4 slots, wheels 1-4
STATIC_LOAD = 82  # 4 slots, wheels 1-4
GRAVITY_SLOT = 86
ROLLING_RADIUS_LOAD_SHARE = 87
# -- Magic Formula 6.1 tires (rollover.physics.mf61), one coefficient block an axle ----------------
TIRE_MODEL_FRONT = 88  # 0: the thesis tire (slots 29-70), 1: the MF 6.1 block MF_FRONT
TIRE_MODEL_REAR = 89
MF_FRONT = 90  # mf61.N_COEFFICIENTS slots (zeros for a thesis tire)
MF_REAR = MF_FRONT + N_COEFFICIENTS
# -- tire lateral compliance (behind the MF blocks, so that no earlier slot moves) ---------
LATERAL_COMPLIANCE = MF_REAR + N_COEFFICIENTS  # contact-point shift per lateral force [m/N]
N_PARAMS = LATERAL_COMPLIANCE + 1
# (model options -- pitch lock, roll-plane parameters, free-rolling wheels -- are not vehicle
# data: they travel in rollover.integration.records.ModelOptions)

# offsets inside a 12-slot tire coefficient block
COEF_B, COEF_C, COEF_D, COEF_E = 0, 3, 6, 9

_DRIVE_SHARE = {"front": 1.0, "rear": 0.0, "all": 0.5}


def pack(vehicle: Vehicle) -> np.ndarray:
    """Pack a vehicle into the read-only parameter vector of the compiled models.

    Parameters
    ----------
    vehicle : Vehicle
        A validated vehicle.

    Returns
    -------
    numpy.ndarray
        Float64 array of length ``N_PARAMS``, not writeable.
    """
    b, s, t, st, d = vehicle.body, vehicle.suspension, vehicle.tire, vehicle.steering, vehicle.drivetrain
    p = np.full(N_PARAMS, np.nan)
    p[MASS] = b.mass
    p[SPRUNG_MASS] = b.sprung_mass
    p[UNSPRUNG_FRONT] = b.unsprung_mass_front
    p[UNSPRUNG_REAR] = b.unsprung_mass_rear
    p[ROLL_INERTIA] = b.roll_inertia
    p[PITCH_INERTIA] = b.pitch_inertia
    p[YAW_INERTIA] = b.yaw_inertia
    p[CG_TO_FRONT] = b.cg_to_front_axle
    p[CG_TO_REAR] = b.cg_to_rear_axle
    p[TRACK_FRONT] = b.track_front
    p[TRACK_REAR] = b.track_rear
    p[CG_HEIGHT] = b.cg_height
    p[MOUNT_BELOW_CG] = b.mount_below_cg
    p[SPRING_FRONT : SPRING_FRONT + 3] = s.spring_front
    p[SPRING_REAR : SPRING_REAR + 3] = s.spring_rear
    p[DAMPING_FRONT] = s.damping_front
    p[DAMPING_REAR] = s.damping_rear
    p[ANTI_ROLL_FRONT] = s.anti_roll_front
    p[ANTI_ROLL_REAR] = s.anti_roll_rear
    p[BUMP_TRAVEL] = s.bump_travel
    p[BUMP_STIFFNESS] = s.bump_stiffness
    p[REBOUND_TRAVEL] = s.rebound_travel
    p[REBOUND_STIFFNESS] = s.rebound_stiffness
    p[ROLL_STEER_FRONT] = s.roll_steer_front
    p[ROLL_STEER_REAR] = s.roll_steer_rear
    p[TIRE_RADIUS] = t.radius
    p[WHEEL_INERTIA] = t.wheel_inertia
    p[TIRE_VERTICAL_STIFFNESS] = t.vertical_stiffness
    p[CAMBER_THRUST] = t.camber_thrust
    p[NOMINAL_LOAD] = t.nominal_load
    p[FRICTION_ELLIPSE] = 1.0 if t.friction_ellipse else 0.0
    for base, prefix in ((TIRE_LATERAL, "lateral"), (TIRE_TRACKING, "tracking"), (TIRE_BRAKING, "braking")):
        for off, coef in ((COEF_B, "b"), (COEF_C, "c"), (COEF_D, "d"), (COEF_E, "e")):
            p[base + off : base + off + 3] = getattr(t, f"{prefix}_{coef}")
    p[STEERING_RATIO] = st.ratio
    p[ACKERMANN] = 1.0 if st.ackermann else 0.0
    p[MAX_ROAD_WHEEL_ANGLE] = st.max_road_wheel_angle
    p[DRIVE_FRONT_SHARE] = _DRIVE_SHARE[d.driven_axle]
    p[BRAKE_FRONT_SHARE] = d.brake_front_share
    p[MAX_DRIVE_TORQUE] = d.max_drive_torque
    p[SPEED_HOLD_GAIN] = d.speed_hold_gain
    p[STATIC_COMPRESSION : STATIC_COMPRESSION + 4] = vehicle.static_compressions
    p[STATIC_LOAD : STATIC_LOAD + 4] = vehicle.static_loads
    p[GRAVITY_SLOT] = GRAVITY
    p[ROLLING_RADIUS_LOAD_SHARE] = t.rolling_radius_load_share
    p[LATERAL_COMPLIANCE] = t.lateral_compliance
    front_file, rear_file = vehicle.tire_files()
    for model_slot, block, path in (
        (TIRE_MODEL_FRONT, MF_FRONT, front_file),
        (TIRE_MODEL_REAR, MF_REAR, rear_file),
    ):
        p[model_slot] = 1.0 if path else 0.0
        p[block : block + N_COEFFICIENTS] = pack_coefficients(read_tir_cached(path)) if path else 0.0
    assert np.all(np.isfinite(p)), "every parameter slot must be filled"
    p.setflags(write=False)
    return p
