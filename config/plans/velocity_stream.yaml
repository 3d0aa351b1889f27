# Streamed world-frame velocity setpoints between a high-level takeoff and landing
# (cflib Commander.send_velocity_world_setpoint(vx, vy, vz, yawrate): m/s, deg/s): take off
# with the high-level commander, fly a 1 m square at 0.5 m/s and turn 90° at 45 deg/s by
# streaming at 10 Hz (the first streamed setpoint stops the high-level commander), then hand
# control back with notify_stop and land with the high-level commander from where the stream
# left the vehicle. It shows mixing both command sources. Total 16 s.
name: velocity_stream
timeout: 25.0
gains: {}                # firmware defaults
sequence:
  - takeoff: {height: 1.0, duration: 2.0}
  - wait: 1.0
  - setpoints: {type: velocity_world, rate: 10, duration: 2.0, values: [0.5, 0.0, 0.0, 0.0]}
  - setpoints: {type: velocity_world, rate: 10, duration: 2.0, values: [0.0, 0.5, 0.0, 0.0]}
  - setpoints: {type: velocity_world, rate: 10, duration: 2.0, values: [-0.5, 0.0, 0.0, 0.0]}
  - setpoints: {type: velocity_world, rate: 10, duration: 2.0, values: [0.0, -0.5, 0.0, 0.0]}
  - setpoints: {type: velocity_world, rate: 10, duration: 2.0, values: [0.0, 0.0, 0.0, 45.0]}
  - setpoints: {type: velocity_world, rate: 10, duration: 1.0, values: [0.0, 0.0, 0.0, 0.0]}
  - notify_stop: {}      # the high-level commander may take over again (same tick: no gap)
  - land: {height: 0.0, duration: 2.0}
  - stop: {}
