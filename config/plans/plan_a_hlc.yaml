# Plan A (report §IV, Tables 4-5) flown by the high-level commander, as a cflib script would:
# takeoff to the first waypoint, then a go_to to each next one, with a 1 s wait for each hold.
# It shows the sequence-plan form of a waypoint plan: the same positions and gains as
# plan_a.yaml, but the firmware's planner shapes each move (a rest-to-rest polynomial of
# `duration` s) instead of a position step. The vehicle starts on the ground at the origin, so
# the takeoff ends at waypoint 1 (0, 0, 0.5). Each go_to covers 1.12 m in 3 s (peak speed
# about 0.82 m/s). Total 21 s.
name: A_hlc
timeout: 30.0
gains:                   # report Table 5, as plan_a.yaml
  posCtlPid.xKp: 2.2
  posCtlPid.xKi: 0.0
  posCtlPid.xKd: -0.05
  posCtlPid.yKp: 2.2
  posCtlPid.yKi: 0.0
  posCtlPid.yKd: -0.05
  posCtlPid.zKp: 2.6
  posCtlPid.zKi: 0.4
  posCtlPid.zKd: 0.05
sequence:
  - takeoff: {height: 0.5, duration: 2.0}                              # waypoint 1
  - wait: 1.0                                                          # hold
  - go_to: {position: [1.0, 0.0, 1.0], yaw: 0.0, duration: 3.0}        # waypoint 2
  - wait: 1.0
  - go_to: {position: [1.0, 1.0, 0.5], yaw: 0.0, duration: 3.0}        # waypoint 3
  - wait: 1.0
  - go_to: {position: [0.0, 1.0, 1.0], yaw: 0.0, duration: 3.0}        # waypoint 4
  - wait: 1.0
  - go_to: {position: [0.0, 0.0, 0.5], yaw: 0.0, duration: 3.0}        # waypoint 5
  - wait: 1.0
  - land: {height: 0.0, duration: 2.0}
  - stop: {}
