# Vehicle profile `sysid`: published system-identification values instead of the report's
# estimates (design.md §3). The thrust map is the report's (hover ≈ 41,600 PWM in both profiles).
/**:
  ros__parameters:
    profile: sysid                  # the profile name recorded in every bag
    firmware_variant: "2026.08"     # the current firmware
    vehicle:
      mass: 0.0286                  # same vehicle as the report (Crazyflie 2.1 + Flow Deck v2)
      ixx: 1.657e-5                 # Förster 2015, "System Identification of the Crazyflie 2.0", ETH
      iyy: 1.666e-5                 # Förster 2015
      izz: 2.926e-5                 # Förster 2015
      gravity: 9.81                 # standard gravity, report nomenclature
      rpm_poly: [1.280e-10, -1.513e-5, 0.8267, 874.0]   # report Eq. 28 (Bitcraze wiki data)
      ct: 0.15                      # report §III.C.6
      cp: 0.10                      # unused with yaw_torque=kappa
      rho: 1.225                    # report §III.C.6, air density
      prop_diameter: 0.045          # report §III.C.6, 45 mm
      arm_lever: 0.0325             # firmware.md §8/§10.8: ARM_LENGTH 46 mm centre-to-motor, /sqrt(2) per axis
      yaw_torque: kappa             # yaw torque proportional to thrust
      kappa: 0.006                  # Förster 2015 (5.96e-3 m); firmware THRUST2TORQUE 0.00599-0.00699
      motor_ramp_time: 0.0          # no ramp limit: the lag below models the motor dynamics
      motor_lag_tau: 0.02           # first-order motor lag; firmware.md §12: 15-30 ms smooths the rate loop
      integrator: rk4               # design.md §3: RK4 for the sysid profile
      dt: 0.002                     # design.md §4: 500 Hz plant tick
      bbox_xy: 10.0                 # crash box half-width, m (design.md §6)
      bbox_z: 10.0                  # crash box height, m (design.md §6)
      rotor_drag: [-9.1785e-7, -9.1785e-7, -10.311e-7]   # Förster 2015, K_aero kg/rad: F_body = K (sum of rotor rad/s) v_body
    sensing:
      position_std: 0.005           # report Table 3
      velocity_std: 0.02            # report Table 3
      attitude_std_deg: 0.2         # report Table 3
      rate_std_deg_s: 3.0           # report Table 3, raw gyro
      correlation_time: 0.0         # white noise, as in the report
