"""The paper's noise figures, in one place for the plant, the EKF's defaults and the offline studies.

The paper ("Simulations") corrupts the measured velocities and the actuation with N(0, 0.1 I3) and
the accelerations with N(0, 0.03 I3). We read the second argument as the standard deviation
(``roboat_sim.noise`` explains why); the ``*_COVARIANCE_*`` values are the other reading. The LiDAR-NDT
pose noise is not in the paper: a typical NDT accuracy.
"""

from __future__ import annotations

import math

VELOCITY_STD = 0.1  # [m/s, rad/s] measured velocities; also [N, N m] on the actuation
ACCEL_STD_MPS2 = 0.03  # [m/s^2] measured accelerations
VELOCITY_COVARIANCE_STD = math.sqrt(VELOCITY_STD)  # the covariance reading: 0.316
ACCEL_COVARIANCE_STD_MPS2 = math.sqrt(ACCEL_STD_MPS2)  # 0.173
NDT_POSITION_STD_M = 0.02
NDT_YAW_STD_RAD = 0.01
