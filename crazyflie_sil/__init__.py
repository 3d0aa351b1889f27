"""crazyflie_sil: software-in-the-loop simulator of the Crazyflie 2.1 cascaded PID firmware.

Everything outside ``nodes/`` (and the launcher in ``cli``) is plain Python/numpy with no ROS
import, so the core can be tested and run on the fast path without a ROS runtime.
"""

__version__ = "0.1.0"
