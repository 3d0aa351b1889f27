# Vehicle profile `lab4` (default): the values of the AE 483 Lab 4 report
# (shared/seed/000_7f5176f2057ca554.txt), so that the simulator reproduces the report's model.
# A profile is a ROS 2 params file: `--ros-args --params-file` loads it into the nodes, and
# the fast path reads the same file. Any value can be overridden on the command line
# (`crazyflie-sil fly --set vehicle.mass=0.030`).
/**:
  ros__parameters:
    profile: lab4                   # the profile name recorded in every bag
    firmware_variant: "2021.06"     # design.md §6: the seed-era firmware is the default with lab4
    vehicle:
      mass: 0.0286                  # report §III.D.1: 27 g Crazyflie + 1.6 g Flow Deck v2
      ixx: 2.965e-5                 # report Eq. 36 (cuboid + point-mass model)
      iyy: 2.990e-5                 # report Eq. 36
      izz: 5.948e-5                 # report Eq. 36
      gravity: 9.81                 # report nomenclature
      rpm_poly: [1.280e-10, -1.513e-5, 0.8267, 874.0]   # report Eq. 28, RPM(PWM) cubic fit (R=0.995)
      ct: 0.15                      # report §III.C.6, thrust coefficient, constant
      cp: 0.10                      # report §III.C.6, power coefficient, constant
      rho: 1.225                    # report §III.C.6, air density kg/m^3
      prop_diameter: 0.045          # report §III.C.6, 45 mm propeller
      arm_lever: 0.046              # report Eqs. 33-34: L/2 with L = 92 mm (the report's reading of L)
      yaw_torque: cp                # report Eq. 31: tau = CP rho n^2 D^5 / (2 pi); sign per firmware.md §11
      kappa: 0.006                  # unused with yaw_torque=cp
      motor_ramp_time: 0.18         # report §III.D.2: 180 ms from rest to full speed, RPM ramp limit
      motor_lag_tau: 0.0            # report has no first-order lag
      integrator: euler             # report Eq. 11, forward Euler at the 2 ms tick
      dt: 0.002                     # design.md §4: 500 Hz plant tick
      bbox_xy: 10.0                 # crash box (design.md §6), metres from the origin
      bbox_z: 10.0                  # crash box height, m (design.md §6)
      rotor_drag: [0.0, 0.0, 0.0]   # the report has no rotor drag (kx, ky, kz kg/rad; 0 = term off)
    sensing:
      position_std: 0.005           # report Table 3, m
      velocity_std: 0.02            # report Table 3, m/s
      attitude_std_deg: 0.2         # report Table 3, deg
      rate_std_deg_s: 3.0           # report Table 3, deg/s (added to the raw gyro, before the 80 Hz LPF)
      correlation_time: 0.0         # 0 = white noise drawn fresh every tick, as in the report
