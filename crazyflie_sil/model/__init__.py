"""The physics plant of the Crazyflie 2.1 SIL simulator (pure Python, no ROS).

World ENU, body FLU, SI units (design.md §2). ``Plant`` is what the simulator and the ROS
plant node drive; ``VehicleParams`` is built from the ``vehicle:`` block of a profile;
``MotorModel`` maps PWM to rotor speed, thrust and torques (report §III.C.6, firmware.md §11).
"""

from crazyflie_sil.model.motors import SPIN_DIRECTIONS, MotorModel, hover_pwm, pwm_for_thrust
from crazyflie_sil.model.plant import Plant
from crazyflie_sil.model.rigid_body import RigidBody
from crazyflie_sil.model.vehicle import PWM_MAX, VehicleParams

__all__ = [
    "PWM_MAX",
    "SPIN_DIRECTIONS",
    "MotorModel",
    "Plant",
    "RigidBody",
    "VehicleParams",
    "hover_pwm",
    "pwm_for_thrust",
]
