# Streamed hover setpoints at 10 Hz (cflib Commander.send_hover_setpoint(vx, vy, yawrate,
# zdistance): m/s in the body frame, deg/s, m), no high-level commander at all, as cflib's
# hover examples do: climb by a ramp of heights (one row per send), hover, move 1 m forward at
# 0.5 m/s, hover, descend by a ramp, then cut the motors with a stop setpoint. It shows
# streaming steps, `values` as rows, and a stream-only flight (the setpoints must keep coming:
# the firmware's watchdog levels out after 500 ms without one). Total 8 s.
name: hover_stream
timeout: 15.0
gains: {}                # firmware defaults
sequence:
  - setpoints:           # climb: 10 rows at 10 Hz = 1 s
      type: hover
      rate: 10
      values:
        - [0.0, 0.0, 0.0, 0.05]
        - [0.0, 0.0, 0.0, 0.10]
        - [0.0, 0.0, 0.0, 0.15]
        - [0.0, 0.0, 0.0, 0.20]
        - [0.0, 0.0, 0.0, 0.25]
        - [0.0, 0.0, 0.0, 0.30]
        - [0.0, 0.0, 0.0, 0.35]
        - [0.0, 0.0, 0.0, 0.40]
        - [0.0, 0.0, 0.0, 0.45]
        - [0.0, 0.0, 0.0, 0.50]
  - setpoints: {type: hover, rate: 10, duration: 2.0, values: [0.0, 0.0, 0.0, 0.5]}   # hover
  - setpoints: {type: hover, rate: 10, duration: 2.0, values: [0.5, 0.0, 0.0, 0.5]}   # forward
  - setpoints: {type: hover, rate: 10, duration: 2.0, values: [0.0, 0.0, 0.0, 0.5]}   # hover
  - setpoints:           # descend: 9 rows = 0.9 s
      type: hover
      rate: 10
      values:
        - [0.0, 0.0, 0.0, 0.45]
        - [0.0, 0.0, 0.0, 0.40]
        - [0.0, 0.0, 0.0, 0.35]
        - [0.0, 0.0, 0.0, 0.30]
        - [0.0, 0.0, 0.0, 0.25]
        - [0.0, 0.0, 0.0, 0.20]
        - [0.0, 0.0, 0.0, 0.15]
        - [0.0, 0.0, 0.0, 0.10]
        - [0.0, 0.0, 0.0, 0.05]
  - setpoints: {type: stop, rate: 10, duration: 0.1}   # one send_stop_setpoint: motors off
