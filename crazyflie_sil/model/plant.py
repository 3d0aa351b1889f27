"""The physics plant: motors + rigid body + ground contact + crash detection, one tick a step.

This is the object the fast-path simulator and the ROS plant node drive (design.md §1,
§5): ``Plant.step(pwm)`` advances exactly one tick ``params.dt``:

1. **motors** (``motors.py``): PWM → RPM (cubic, ramp, lag) → thrust and body torques;
2. **rigid body** (``rigid_body.py``): Euler or RK4 with those inputs held over the tick,
   plus the rotor drag (``vehicle.rotor_drag``) with the rotor-speed sum Σω of the same RPM,
   also held; skipped entirely when the drag is (0, 0, 0);
3. **ground contact** (below);
4. **crash check** (below).

Time is ``tick·dt`` from an integer tick counter, never a running sum, so t is exact at
every tick (k·0.002 has no accumulated rounding, and ``/clock`` stamps are reproducible).

**Ground contact** (design.md §6: "the ground is a surface"). The vehicle stands on its
legs at z = 0; the ground can only push up (a unilateral contact):

* *Resting*: at the start of a step, if z ≤ 0, v_z ≤ 0 and the thrust cannot lift it
  (F·R33 < m·g, R33 = world-z component of the body z axis), the step is not integrated:
  z = 0, v = 0, ω = 0, roll and pitch levelled to 0 (it sits flat on its legs), yaw kept;
  ground friction holds it against any yaw or tilt torque. The reported acceleration is 0.
* *Lift-off*: with F·R33 ≥ m·g the step is integrated normally and the vehicle rises.
* *Touchdown*: if an integrated step ends with z < 0 (z crossed 0 downward, at any speed),
  the same clamp is applied: a perfectly inelastic landing, no bounce, no damage model — a
  hard landing is not a crash. The one exception: touching down with the body z axis below
  the horizon (upside down) is reported as the crash "tilt past 90 deg" (z is still clamped
  to 0 but the attitude is kept, so the crash is visible in the state).

So z < 0 never appears in the state.

**Crash detection** (design.md §6), after ground contact, in this order: any non-finite
state value ("non-finite state"), tilt past 90° — the body z axis pointing below the
horizontal, R33 < 0 ("tilt past 90 deg") — and leaving the box |x|, |y| ≤ ``bbox_xy``,
z ≤ ``bbox_z`` ("left bounding box: x=… m"). A crash is sticky: ``crashed`` keeps the
first reason, and ``step`` does nothing (no time advance) until ``reset``.

**Acceleration** (for an IMU): the world linear acceleration v' evaluated at the end of the
step (new attitude, this tick's thrust), i.e. consistent with the state reported at t_{k+1};
0 while resting on the ground (the impulse of a touchdown is not represented).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from crazyflie_sil.model.frames import quat_to_euler
from crazyflie_sil.model.motors import MotorModel, check_pwm
from crazyflie_sil.model.rigid_body import RigidBody
from crazyflie_sil.model.vehicle import VehicleParams

Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]


class Plant:
    """Simulated Crazyflie: call ``reset`` (done once by the constructor), then ``step``."""

    __slots__ = (
        "params", "motors", "_body", "_integrate", "_dt", "_mg", "_tick", "_crashed",
        "_on_ground", "_bb_xy", "_bb_z", "_has_drag",
    )

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.motors = MotorModel(params)
        self._body = RigidBody(params.mass, params.ixx, params.iyy, params.izz, params.gravity,
                               params.rotor_drag)
        self._has_drag = self._body.has_drag
        # Bound method chosen once: no per-tick dispatch on the integrator name.
        self._integrate = (
            self._body.step_rk4 if params.integrator == "rk4" else self._body.step_euler
        )
        self._dt = params.dt
        self._mg = params.mass * params.gravity
        self._bb_xy = params.bbox_xy
        self._bb_z = params.bbox_z
        self.reset()

    # ------------------------------------------------------------------ lifecycle
    def reset(
        self,
        position: Sequence[float] = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        *,
        velocity: Sequence[float] = (0.0, 0.0, 0.0),
        quaternion: Sequence[float] | None = None,
        omega: Sequence[float] = (0.0, 0.0, 0.0),
        pwm: Sequence[float] | None = None,
    ) -> None:
        """Start again at tick 0: by default at rest, level, motors stopped, at ``position``.

        ``position`` z must be ≥ 0 (the ground is z = 0); z = 0 is "on the ground". ``yaw``
        (rad) sets a level attitude. The keyword-only extras set up other initial
        conditions (tests, tools): ``velocity`` (world), ``quaternion`` (w, x, y, z; instead
        of ``yaw``, normalised), ``omega`` (body rates), and ``pwm`` (4 commands) to start
        with the motors already settled at that command's steady RPM (e.g. in hover).
        """
        values = (*position, yaw, *velocity, *omega, *(quaternion or ()))
        if len(position) != 3 or len(velocity) != 3 or len(omega) != 3:
            raise ValueError("position, velocity and omega must have 3 components")
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"reset: initial state must be finite, got {values!r}")
        if position[2] < 0.0:
            raise ValueError(f"position: z must be >= 0 (ground at z = 0), got {position[2]!r}")
        if quaternion is None:
            quaternion = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
        elif yaw != 0.0:
            raise ValueError("yaw: give either yaw or quaternion, not both")
        elif len(quaternion) != 4:
            raise ValueError(f"quaternion: expected (w, x, y, z), got {quaternion!r}")
        if pwm is not None:
            check_pwm(pwm)
        b = self._body
        b.set_state(position, velocity, quaternion, omega)
        self.motors.reset(pwm)
        self._tick = 0
        self._crashed: str | None = None
        self._on_ground = (
            b.pz == 0.0 and b.vx == 0.0 and b.vy == 0.0 and b.vz == 0.0
            and b.qx == 0.0 and b.qy == 0.0 and b.wx == 0.0 and b.wy == 0.0 and b.wz == 0.0
        )
        if not self._on_ground:
            thrust = sum(self.motors.thrust)
            b.set_acceleration(thrust, self.motors.speed_sum)

    def step(self, pwm: Sequence[float]) -> None:
        """Advance exactly one tick: motors, rigid body, ground contact, crash check.

        ``pwm``: 4 motor commands M1..M4 in 0..65535 (ValueError otherwise). No-op once
        ``crashed``.
        """
        if self._crashed is not None:
            return
        thrust, tx, ty, tz = self.motors.update(pwm)
        self._tick += 1
        b = self._body
        # Ground contact, resting case: skip the integration entirely (module docstring).
        if (b.pz <= 0.0 and b.vz <= 0.0
                and thrust * (1.0 - 2.0 * (b.qx * b.qx + b.qy * b.qy)) < self._mg):
            if not self._on_ground:
                self._rest()
                self._check_crash()  # e.g. came to rest outside the box
            return
        if self._has_drag:
            self._integrate(thrust, tx, ty, tz, self._dt, self.motors.speed_sum)
        else:
            self._integrate(thrust, tx, ty, tz, self._dt)
        if b.pz < 0.0:
            # Touchdown: z crossed 0 downward.
            if 1.0 - 2.0 * (b.qx * b.qx + b.qy * b.qy) < 0.0:
                b.pz = 0.0
                b.vx = b.vy = b.vz = 0.0
                self._crashed = "tilt past 90 deg"
                return
            self._rest()
            self._check_crash()
            return
        self._on_ground = False
        self._check_crash()

    def _rest(self) -> None:
        """Clamp to the rest state on the ground: z = 0, v = ω = 0, level, yaw kept."""
        b = self._body
        yaw = math.atan2(2.0 * (b.qw * b.qz + b.qx * b.qy), 1.0 - 2.0 * (b.qy * b.qy + b.qz * b.qz))
        b.pz = 0.0
        b.vx = b.vy = b.vz = 0.0
        b.wx = b.wy = b.wz = 0.0
        b.qw = math.cos(0.5 * yaw)
        b.qx = b.qy = 0.0
        b.qz = math.sin(0.5 * yaw)
        b.ax = b.ay = b.az = 0.0
        self._on_ground = True

    def _check_crash(self) -> None:
        b = self._body
        px = b.px
        py = b.py
        pz = b.pz
        s = (px + py + pz + b.vx + b.vy + b.vz + b.qw + b.qx + b.qy + b.qz
             + b.wx + b.wy + b.wz)
        # s − s is 0 for a finite sum and NaN if any term is ±inf or NaN (inf − inf = NaN).
        if s - s != 0.0:
            self._crashed = "non-finite state"
        elif b.qx * b.qx + b.qy * b.qy > 0.5:  # R33 = 1 − 2(x² + y²) < 0
            self._crashed = "tilt past 90 deg"
        else:
            bb = self._bb_xy
            if px > bb or px < -bb:
                self._crashed = f"left bounding box: x={px:.3f} m (limit ±{bb:g} m)"
            elif py > bb or py < -bb:
                self._crashed = f"left bounding box: y={py:.3f} m (limit ±{bb:g} m)"
            elif pz > self._bb_z:
                self._crashed = f"left bounding box: z={pz:.3f} m (limit {self._bb_z:g} m)"

    # ------------------------------------------------------------------ read-outs
    @property
    def tick(self) -> int:
        """Number of completed steps since ``reset``."""
        return self._tick

    @property
    def t(self) -> float:
        """Simulated time in s, ``tick·dt`` (exact, not accumulated)."""
        return self._tick * self._dt

    @property
    def position(self) -> Vec3:
        """World ENU position in m."""
        b = self._body
        return (b.px, b.py, b.pz)

    @property
    def velocity(self) -> Vec3:
        """World ENU velocity in m/s."""
        b = self._body
        return (b.vx, b.vy, b.vz)

    @property
    def quaternion(self) -> Vec4:
        """Attitude (w, x, y, z), unit, body FLU → world ENU."""
        b = self._body
        return (b.qw, b.qx, b.qy, b.qz)

    @property
    def omega(self) -> Vec3:
        """Body rates (p, q, r) in rad/s, body FLU."""
        b = self._body
        return (b.wx, b.wy, b.wz)

    @property
    def acceleration(self) -> Vec3:
        """World linear acceleration in m/s² at the end of the last step (module docstring)."""
        b = self._body
        return (b.ax, b.ay, b.az)

    @property
    def rotor_speed(self) -> Vec4:
        """Rotor speed magnitudes in rad/s, M1..M4 (directions: ``motors.SPIN_DIRECTIONS``)."""
        return self.motors.rotor_speed

    @property
    def rotor_thrust(self) -> Vec4:
        """Per-rotor thrust in N, M1..M4."""
        return self.motors.thrust

    @property
    def body(self) -> RigidBody:
        """The rigid body (its state and integrator constants)."""
        return self._body

    @property
    def weight(self) -> float:
        """m·g in N, the resting test's threshold (thrust·R33 < m·g stays on the ground)."""
        return self._mg

    @property
    def crashed(self) -> str | None:
        """First crash reason since ``reset``, or None."""
        return self._crashed

    @property
    def on_ground(self) -> bool:
        """True while resting on the ground (z = 0, clamped, see module docstring)."""
        return self._on_ground

    def euler_zyx(self) -> Vec3:
        """(roll φ, pitch θ, yaw ψ) in rad, standard ZYX of body FLU in world ENU.

        R = Rz(ψ)·Ry(θ)·Rx(φ) (report Eq. 5). θ > 0 is nose down (right-hand rule about
        body +y = left): *not* the firmware's legacy pitch, which is −θ (firmware.md §9,
        §11). At |θ| = 90° roll and yaw are not unique — why the state is a quaternion.
        """
        b = self._body
        return quat_to_euler(b.qw, b.qx, b.qy, b.qz)
