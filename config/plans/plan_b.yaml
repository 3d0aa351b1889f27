# Flight plan B (report §IV, Tables 4-5): hold only the first and last waypoints; pass the others.
name: B
tolerance: 0.05
timeout: 60.0
yaw_deg: 0.0
gains:                   # report Table 5
  posCtlPid.xKp: 3.3
  posCtlPid.xKi: 0.1
  posCtlPid.xKd: 0.1
  posCtlPid.yKp: 3.6
  posCtlPid.yKi: 0.1
  posCtlPid.yKd: 0.1
  posCtlPid.zKp: 1.9
  posCtlPid.zKi: 0.2
  posCtlPid.zKd: 0.1
waypoints:
  - {position: [0.0, 0.0, 0.5], hold: 1.0}
  - {position: [1.0, 0.0, 1.0], hold: 0.0}
  - {position: [1.0, 1.0, 0.5], hold: 0.0}
  - {position: [0.0, 1.0, 1.0], hold: 0.0}
  - {position: [0.0, 0.0, 0.5], hold: 1.0}
