"""Where the compiled kernel keeps a ``setpoint_t`` and a trajectory evaluation: flat float64
rows, so that numba code reads and writes them by offset.

Why one module: the commander stage (:mod:`.kernel_commander`), the trajectory evaluation
(:mod:`.kernel_traj`) and the flight loop (:mod:`.kernel`) hand these rows to each other, and
the recorder reads the same order as :func:`~crazyflie_sil.firmware.stabilizer.setpoint_fields`
gives it (``timestamp``, position, velocity, acceleration, jerk, attitude, attitude rate,
quaternion x y z w, thrust, ``velocity_body``, the seven modes). Float32 fields hold float32
values (exact in float64); the timestamp, the flag and the modes hold integers.
"""

from __future__ import annotations

# ---------------------------------------------------------------- setpoint_t, SP[0:N_SP]
SP_TIMESTAMP = 0
SP_POS = 1              # x, y, z
SP_VEL = 4
SP_ACC = 7
SP_JERK = 10
SP_ATT = 13             # roll, pitch, yaw (deg)
SP_RATE = 16            # roll, pitch, yaw rate (deg/s)
SP_QUAT = 19            # x, y, z, w
SP_THRUST = 23
SP_VBODY = 24           # velocity_body 0/1
SP_MODE = 25            # x, y, z, roll, pitch, yaw, quat: the Mode integers
N_SP = 32

# ---------------------------------------------------------------- traj_eval, EV[0:N_EV]
EV_POS = 0
EV_VEL = 3
EV_ACC = 6
EV_JERK = 9
EV_OMEGA = 12
EV_YAW = 15
N_EV = 16

# ---------------------------------------------------------------- a trajectory's pieces
PIECE_FLOATS = 33       # x[8] y[8] z[8] yaw[8] duration: the firmware's memory order
PIECE_DURATION = 32
