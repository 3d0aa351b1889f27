"""Noise and estimator stand-in (report Table 3), seeded and reproducible."""

from crazyflie_sil.sensing.estimator import ImuFields, OdomFields, Sensors, truth_fields
from crazyflie_sil.sensing.noise import NoiseParams, SensorNoise

__all__ = ["ImuFields", "NoiseParams", "OdomFields", "SensorNoise", "Sensors", "truth_fields"]
