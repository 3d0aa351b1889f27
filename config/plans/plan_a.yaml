# Flight plan A (report §IV, Tables 4-5): hover 1 s within 5 cm of each of five waypoints.
name: A
tolerance: 0.05          # m, the 5 cm ball around each waypoint
timeout: 60.0            # s of simulated time before the flight ends as `timeout`
yaw_deg: 0.0
gains:                   # report Table 5, position PID gains (firmware posCtlPid.* parameters)
  posCtlPid.xKp: 2.2
  posCtlPid.xKi: 0.0
  posCtlPid.xKd: -0.05
  posCtlPid.yKp: 2.2
  posCtlPid.yKi: 0.0
  posCtlPid.yKd: -0.05
  posCtlPid.zKp: 2.6
  posCtlPid.zKi: 0.4
  posCtlPid.zKd: 0.05
waypoints:
  - {position: [0.0, 0.0, 0.5], hold: 1.0}
  - {position: [1.0, 0.0, 1.0], hold: 1.0}
  - {position: [1.0, 1.0, 0.5], hold: 1.0}
  - {position: [0.0, 1.0, 1.0], hold: 1.0}
  - {position: [0.0, 0.0, 0.5], hold: 1.0}
