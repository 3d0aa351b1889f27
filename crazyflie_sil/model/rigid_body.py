"""6-DOF rigid-body equations of motion and their integrators (forward Euler, RK4).

State (world ENU, body FLU, SI; design.md §2): position r and velocity v in the world,
attitude as a unit quaternion q = (w, x, y, z) rotating body → world, body rates
ω = (p, q, r). The report's Eq. 1 uses ZYX angles; a quaternion is used instead so that
large angles (gimbal lock at ±90° pitch, Eq. 8) never break the integration.

Equations (report §III.A, corrected for a z-up world — Eq. 4 is written z-down and omits
the division by m):

    r' = v
    v' = R(q)·[0, 0, F]/m − [0, 0, g]              (Eq. 4, ENU)
    q' = ½ q ⊗ (0, ω)                               (replaces Eqs. 7–8)
    ω' = I⁻¹ (τ − ω × I ω),  I = diag(ixx, iyy, izz)   (Eq. 10)

with the total thrust F and body torque τ held constant over the step (zero-order hold of
the motor model). Integrators: ``step_euler`` is report Eq. 11, x_{k+1} = x_k + ẋ_k·dt on the
whole state at once (position uses the old velocity); ``step_rk4`` is classic RK4 on the same
13-dimensional ODE (intermediate quaternions are not normalised, as in textbook RK4). Both
renormalise the quaternion at the end of every step, so rounding cannot drift its norm.

**Why scalar Python:** a step is ~100–300 flops on 3- and 4-vectors, where numpy's per-call
overhead (≈1 µs per ufunc call) would dominate; plain floats in locals are ~10× faster,
which the ≥100× real-time target needs (design.md §9, crazyswarm2's ``backend/np.py`` does
the same). RK4 is written out using the structure of the ODE: (q, ω) do not depend on
(r, v), and v' depends only on q, so the translational stages reduce to
v₁ = v₀ + h/6·(a₁ + 2a₂ + 2a₃ + a₄) and r₁ = r₀ + h·v₀ + h²/6·(a₁ + a₂ + a₃) — algebraically
identical to RK4 on the full state. ``derivative`` is the same right-hand side as a plain
function; ``test/test_model_reference.py`` pins both to a numpy reference.

**Rotor drag** (Förster 2015, ``vehicle.rotor_drag``; off in the report's model). The
body-frame force F_D = K·(Σω_i)·R(q)ᵀv, K = diag(kx, ky, kz) ≤ 0, adds to v'

    v' = R(q)·[0, 0, F]/m + a_D − [0, 0, g],   a_D = R(q)·diag(cx, cy, cz)·R(q)ᵀ·v,
    c = K·(Σω_i)/m

(``drag_acceleration``, R(q) the rotation matrix of the quaternion, R₁₃ … R₃₃ written as
the thrust term writes them). Σω_i is an *input*, held over the step like F and τ (it comes
from the motors' RPM at the end of their tick, zero-order hold), while q and v are *state*.
So the drag is treated like every other state-dependent term: Euler evaluates it at
(q_k, v_k); RK4 evaluates it at each stage's own (q, v), with the stage velocities
v₀ + h/2·(a₁ − g e_z), v₀ + h/2·(a₂ − g e_z), v₀ + h·(a₃ − g e_z), where a_i is the
stage's thrust plus drag acceleration. That keeps RK4 fourth order in the drag too (the
drag frozen at v₀ would be a first-order error hidden inside RK4), and the combination
formulas above stay exact: they only use r' = v, which is linear, and a_i now includes
a_D. The end-of-step read-out (what an IMU would see) includes the drag at (q_{k+1},
v_{k+1}). With kx = ky = kz = 0 the term is *skipped*, not added as zero: adding 0.0·x
could turn a −0.0 into +0.0 or carry a NaN/inf, and the drag-free path must stay the
operations the compiled kernel and earlier bags were made with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

State = tuple[
    float, float, float, float, float, float, float, float, float, float, float, float, float
]
"""(px, py, pz, vx, vy, vz, qw, qx, qy, qz, p, q, r)."""


def drag_acceleration(w: float, x: float, y: float, z: float, vx: float, vy: float,
                      vz: float, cx: float, cy: float, cz: float) -> tuple[float, float, float]:
    """Rotor-drag acceleration in the world, R(q)·diag(cx, cy, cz)·R(q)ᵀ·v (module docstring).

    ``c`` = K·(Σω)/m per axis (kg/rad · rad/s / kg = 1/s); the velocity is taken to the body,
    scaled per body axis, and rotated back. R(q) is built from (w, x, y, z) as given (RK4's
    stage quaternions are not unit, as in the thrust term). One definition of these
    operations, in this order, for every integrator and read-out here — and for the kernel.
    """
    r11 = 1.0 - 2.0 * (y * y + z * z)
    r12 = 2.0 * (x * y - w * z)
    r13 = 2.0 * (x * z + w * y)
    r21 = 2.0 * (x * y + w * z)
    r22 = 1.0 - 2.0 * (x * x + z * z)
    r23 = 2.0 * (y * z - w * x)
    r31 = 2.0 * (x * z - w * y)
    r32 = 2.0 * (y * z + w * x)
    r33 = 1.0 - 2.0 * (x * x + y * y)
    bx = cx * (r11 * vx + r21 * vy + r31 * vz)
    by = cy * (r12 * vx + r22 * vy + r32 * vz)
    bz = cz * (r13 * vx + r23 * vy + r33 * vz)
    return (r11 * bx + r12 * by + r13 * bz,
            r21 * bx + r22 * by + r23 * bz,
            r31 * bx + r32 * by + r33 * bz)


class RigidBody:
    """Scalar state of the airframe and the two integrators. Not thread-safe, no checks.

    ``drag`` = (kx, ky, kz) in kg/rad, ``vehicle.rotor_drag`` (module docstring); the
    integrators and read-outs take the rotor-speed sum Σω (rad/s) as ``spin``.
    """

    __slots__ = (
        "mass", "ixx", "iyy", "izz", "gravity", "drag", "_has_drag", "_dkx", "_dky", "_dkz",
        "_inv_m", "_inv_ixx", "_inv_iyy", "_inv_izz", "_jx", "_jy", "_jz",
        "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
        "ax", "ay", "az",
    )

    def __init__(self, mass: float, ixx: float, iyy: float, izz: float, gravity: float,
                 drag: Sequence[float] = (0.0, 0.0, 0.0)) -> None:
        self.mass = mass
        self.ixx = ixx
        self.iyy = iyy
        self.izz = izz
        self.gravity = gravity
        self._inv_m = 1.0 / mass
        self._inv_ixx = 1.0 / ixx
        self._inv_iyy = 1.0 / iyy
        self._inv_izz = 1.0 / izz
        kx, ky, kz = (float(k) for k in drag)
        self.drag = (kx, ky, kz)
        # -0.0 == 0.0, so a -0.0 coefficient also counts as "no drag" (skipped).
        self._has_drag = kx != 0.0 or ky != 0.0 or kz != 0.0
        self._dkx = kx * self._inv_m
        self._dky = ky * self._inv_m
        self._dkz = kz * self._inv_m
        # Euler's equations, Eq. 10 with diagonal I:  p' = τx/ixx + jx·q·r, etc.
        self._jx = (iyy - izz) / ixx
        self._jy = (izz - ixx) / iyy
        self._jz = (ixx - iyy) / izz
        self.set_state((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    # ------------------------------------------------------------------ constants
    # Read-only, for code that re-implements the integrators elsewhere (the batch's
    # compiled kernel) and must use these exact floats rather than re-deriving them.
    @property
    def inv_mass(self) -> float:
        """1/mass, as the integrators use it."""
        return self._inv_m

    @property
    def inv_inertia(self) -> tuple[float, float, float]:
        """(1/ixx, 1/iyy, 1/izz), as the integrators use them."""
        return (self._inv_ixx, self._inv_iyy, self._inv_izz)

    @property
    def gyro_coupling(self) -> tuple[float, float, float]:
        """(jx, jy, jz) of Euler's equations: p' = τx/ixx + jx·q·r, etc."""
        return (self._jx, self._jy, self._jz)

    @property
    def drag_per_mass(self) -> tuple[float, float, float]:
        """(kx·(1/m), ky·(1/m), kz·(1/m)): times ``spin`` they are the c of
        ``drag_acceleration``."""
        return (self._dkx, self._dky, self._dkz)

    @property
    def has_drag(self) -> bool:
        """False when kx = ky = kz = 0: the drag term is then skipped, not added as zero."""
        return self._has_drag

    # ------------------------------------------------------------------ state access
    def set_state(
        self,
        position: Sequence[float],
        velocity: Sequence[float],
        quaternion: Sequence[float],
        omega: Sequence[float],
    ) -> None:
        """Set the state; the quaternion is normalised (ValueError if its norm is 0)."""
        self.px, self.py, self.pz = (float(v) for v in position)
        self.vx, self.vy, self.vz = (float(v) for v in velocity)
        qw, qx, qy, qz = (float(v) for v in quaternion)
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if not n > 0.0 or not math.isfinite(n):
            raise ValueError(f"quaternion: must have a finite non-zero norm, got {quaternion!r}")
        self.qw, self.qx, self.qy, self.qz = qw / n, qx / n, qy / n, qz / n
        self.wx, self.wy, self.wz = (float(v) for v in omega)
        self.ax = self.ay = self.az = 0.0

    @property
    def state(self) -> State:
        """The 13 state values as a tuple (see ``State``)."""
        return (self.px, self.py, self.pz, self.vx, self.vy, self.vz,
                self.qw, self.qx, self.qy, self.qz, self.wx, self.wy, self.wz)

    def set_acceleration(self, thrust: float, spin: float = 0.0) -> None:
        """Store v' at the current attitude for ``thrust`` (what an IMU would see now);
        ``spin`` = Σω in rad/s for the rotor drag."""
        f = 2.0 * thrust * self._inv_m
        qw = self.qw
        qx = self.qx
        qy = self.qy
        qz = self.qz
        self.ax = f * (qx * qz + qw * qy)
        self.ay = f * (qy * qz - qw * qx)
        self.az = f * (0.5 - qx * qx - qy * qy) - self.gravity
        if self._has_drag:
            dx, dy, dz = drag_acceleration(qw, qx, qy, qz, self.vx, self.vy, self.vz,
                                           self._dkx * spin, self._dky * spin,
                                           self._dkz * spin)
            self.ax += dx
            self.ay += dy
            self.az += dz

    # ------------------------------------------------------------------ equations
    def derivative(self, state: State, thrust: float, tx: float, ty: float, tz: float,
                   spin: float = 0.0) -> State:
        """ẋ = f(x, u) of the module docstring, as a plain function (for tests and tools);
        ``spin`` = Σω in rad/s for the rotor drag."""
        _px, _py, _pz, vx, vy, vz, qw, qx, qy, qz, p, q, r = state
        f = 2.0 * thrust * self._inv_m
        ax = f * (qx * qz + qw * qy)
        ay = f * (qy * qz - qw * qx)
        az = f * (0.5 - qx * qx - qy * qy) - self.gravity
        if self._has_drag:
            dx, dy, dz = drag_acceleration(qw, qx, qy, qz, vx, vy, vz, self._dkx * spin,
                                           self._dky * spin, self._dkz * spin)
            ax += dx
            ay += dy
            az += dz
        return (
            vx, vy, vz, ax, ay, az,
            0.5 * (-qx * p - qy * q - qz * r),
            0.5 * (qw * p + qy * r - qz * q),
            0.5 * (qw * q + qz * p - qx * r),
            0.5 * (qw * r + qx * q - qy * p),
            tx * self._inv_ixx + self._jx * q * r,
            ty * self._inv_iyy + self._jy * r * p,
            tz * self._inv_izz + self._jz * p * q,
        )

    # ------------------------------------------------------------------ integrators
    def step_euler(self, thrust: float, tx: float, ty: float, tz: float, h: float,
                   spin: float = 0.0) -> None:
        """Forward Euler over h (report Eq. 11), then renormalise q and store v'(t+h).

        ``spin`` = Σω (rad/s) for the rotor drag, evaluated at (q_k, v_k) and added to the
        new velocity as a separate h·a_D after the thrust-and-gravity update.
        """
        qw = self.qw
        qx = self.qx
        qy = self.qy
        qz = self.qz
        p = self.wx
        q = self.wy
        r = self.wz
        vx = self.vx
        vy = self.vy
        vz = self.vz
        f = 2.0 * thrust * self._inv_m
        g = self.gravity
        self.px += h * vx
        self.py += h * vy
        self.pz += h * vz
        self.vx = vx + h * f * (qx * qz + qw * qy)
        self.vy = vy + h * f * (qy * qz - qw * qx)
        self.vz = vz + h * (f * (0.5 - qx * qx - qy * qy) - g)
        drag = self._has_drag
        cx = self._dkx * spin
        cy = self._dky * spin
        cz = self._dkz * spin
        if drag:
            dx, dy, dz = drag_acceleration(qw, qx, qy, qz, vx, vy, vz, cx, cy, cz)
            self.vx += h * dx
            self.vy += h * dy
            self.vz += h * dz
        hh = 0.5 * h
        nw = qw + hh * (-qx * p - qy * q - qz * r)
        nx = qx + hh * (qw * p + qy * r - qz * q)
        ny = qy + hh * (qw * q + qz * p - qx * r)
        nz = qz + hh * (qw * r + qx * q - qy * p)
        self.wx = p + h * (tx * self._inv_ixx + self._jx * q * r)
        self.wy = q + h * (ty * self._inv_iyy + self._jy * r * p)
        self.wz = r + h * (tz * self._inv_izz + self._jz * p * q)
        k = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        qw = nw * k
        qx = nx * k
        qy = ny * k
        qz = nz * k
        self.qw = qw
        self.qx = qx
        self.qy = qy
        self.qz = qz
        self.ax = f * (qx * qz + qw * qy)
        self.ay = f * (qy * qz - qw * qx)
        self.az = f * (0.5 - qx * qx - qy * qy) - g
        if drag:
            dx, dy, dz = drag_acceleration(qw, qx, qy, qz, self.vx, self.vy, self.vz,
                                           cx, cy, cz)
            self.ax += dx
            self.ay += dy
            self.az += dz

    def step_rk4(self, thrust: float, tx: float, ty: float, tz: float, h: float,
                 spin: float = 0.0) -> None:
        """Classic RK4 over h with constant inputs, then renormalise q and store v'(t+h).

        ``spin`` = Σω (rad/s) for the rotor drag, held over the step; the drag is added to
        each stage's thrust acceleration a_i at that stage's (q, v) (module docstring).
        """
        w0 = self.qw
        x0 = self.qx
        y0 = self.qy
        z0 = self.qz
        p0 = self.wx
        q0 = self.wy
        r0 = self.wz
        f = 2.0 * thrust * self._inv_m
        g = self.gravity
        ax_ = tx * self._inv_ixx
        ay_ = ty * self._inv_iyy
        az_ = tz * self._inv_izz
        jx = self._jx
        jy = self._jy
        jz = self._jz
        hh = 0.5 * h
        vx0 = self.vx
        vy0 = self.vy
        vz0 = self.vz
        drag = self._has_drag
        cx = self._dkx * spin
        cy = self._dky * spin
        cz = self._dkz * spin
        # Stage 1 (k·q' holds ½ q ⊗ (0, ω) already halved: d = ½(...)).
        a1x = f * (x0 * z0 + w0 * y0)
        a1y = f * (y0 * z0 - w0 * x0)
        a1z = f * (0.5 - x0 * x0 - y0 * y0)
        if drag:
            dx, dy, dz = drag_acceleration(w0, x0, y0, z0, vx0, vy0, vz0, cx, cy, cz)
            a1x += dx
            a1y += dy
            a1z += dz
        kw1 = -x0 * p0 - y0 * q0 - z0 * r0
        kx1 = w0 * p0 + y0 * r0 - z0 * q0
        ky1 = w0 * q0 + z0 * p0 - x0 * r0
        kz1 = w0 * r0 + x0 * q0 - y0 * p0
        kp1 = ax_ + jx * q0 * r0
        kq1 = ay_ + jy * r0 * p0
        kr1 = az_ + jz * p0 * q0
        # Stage 2 at t + h/2 (quaternion increments use ½·h/2 because k holds 2q').
        c = 0.5 * hh
        w = w0 + c * kw1
        x = x0 + c * kx1
        y = y0 + c * ky1
        z = z0 + c * kz1
        p = p0 + hh * kp1
        q = q0 + hh * kq1
        r = r0 + hh * kr1
        a2x = f * (x * z + w * y)
        a2y = f * (y * z - w * x)
        a2z = f * (0.5 - x * x - y * y)
        if drag:
            dx, dy, dz = drag_acceleration(w, x, y, z, vx0 + hh * a1x, vy0 + hh * a1y,
                                           vz0 + hh * (a1z - g), cx, cy, cz)
            a2x += dx
            a2y += dy
            a2z += dz
        kw2 = -x * p - y * q - z * r
        kx2 = w * p + y * r - z * q
        ky2 = w * q + z * p - x * r
        kz2 = w * r + x * q - y * p
        kp2 = ax_ + jx * q * r
        kq2 = ay_ + jy * r * p
        kr2 = az_ + jz * p * q
        # Stage 3 at t + h/2.
        w = w0 + c * kw2
        x = x0 + c * kx2
        y = y0 + c * ky2
        z = z0 + c * kz2
        p = p0 + hh * kp2
        q = q0 + hh * kq2
        r = r0 + hh * kr2
        a3x = f * (x * z + w * y)
        a3y = f * (y * z - w * x)
        a3z = f * (0.5 - x * x - y * y)
        if drag:
            dx, dy, dz = drag_acceleration(w, x, y, z, vx0 + hh * a2x, vy0 + hh * a2y,
                                           vz0 + hh * (a2z - g), cx, cy, cz)
            a3x += dx
            a3y += dy
            a3z += dz
        kw3 = -x * p - y * q - z * r
        kx3 = w * p + y * r - z * q
        ky3 = w * q + z * p - x * r
        kz3 = w * r + x * q - y * p
        kp3 = ax_ + jx * q * r
        kq3 = ay_ + jy * r * p
        kr3 = az_ + jz * p * q
        # Stage 4 at t + h.
        w = w0 + hh * kw3
        x = x0 + hh * kx3
        y = y0 + hh * ky3
        z = z0 + hh * kz3
        p = p0 + h * kp3
        q = q0 + h * kq3
        r = r0 + h * kr3
        a4x = f * (x * z + w * y)
        a4y = f * (y * z - w * x)
        a4z = f * (0.5 - x * x - y * y)
        if drag:
            dx, dy, dz = drag_acceleration(w, x, y, z, vx0 + h * a3x, vy0 + h * a3y,
                                           vz0 + h * (a3z - g), cx, cy, cz)
            a4x += dx
            a4y += dy
            a4z += dz
        kw4 = -x * p - y * q - z * r
        kx4 = w * p + y * r - z * q
        ky4 = w * q + z * p - x * r
        kz4 = w * r + x * q - y * p
        kp4 = ax_ + jx * q * r
        kq4 = ay_ + jy * r * p
        kr4 = az_ + jz * p * q
        # Combine.  Translational: see module docstring (gravity is constant in every stage).
        h6 = h / 6.0
        hh6 = h * h6
        self.px += h * vx0 + hh6 * (a1x + a2x + a3x)
        self.py += h * vy0 + hh6 * (a1y + a2y + a3y)
        self.pz += h * vz0 + hh6 * (a1z + a2z + a3z) - 0.5 * h * h * g
        self.vx = vx0 + h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
        self.vy = vy0 + h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
        self.vz = vz0 + h6 * (a1z + 2.0 * (a2z + a3z) + a4z) - h * g
        h12 = 0.5 * h6
        w = w0 + h12 * (kw1 + 2.0 * (kw2 + kw3) + kw4)
        x = x0 + h12 * (kx1 + 2.0 * (kx2 + kx3) + kx4)
        y = y0 + h12 * (ky1 + 2.0 * (ky2 + ky3) + ky4)
        z = z0 + h12 * (kz1 + 2.0 * (kz2 + kz3) + kz4)
        self.wx = p0 + h6 * (kp1 + 2.0 * (kp2 + kp3) + kp4)
        self.wy = q0 + h6 * (kq1 + 2.0 * (kq2 + kq3) + kq4)
        self.wz = r0 + h6 * (kr1 + 2.0 * (kr2 + kr3) + kr4)
        k = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        w *= k
        x *= k
        y *= k
        z *= k
        self.qw = w
        self.qx = x
        self.qy = y
        self.qz = z
        self.ax = f * (x * z + w * y)
        self.ay = f * (y * z - w * x)
        self.az = f * (0.5 - x * x - y * y) - g
        if drag:
            dx, dy, dz = drag_acceleration(w, x, y, z, self.vx, self.vy, self.vz, cx, cy, cz)
            self.ax += dx
            self.ay += dy
            self.az += dz
