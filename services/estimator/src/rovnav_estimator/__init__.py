"""rovnav estimator: thesis 5.4 attitude Kalman filter, depth and dead-reckoned position."""

from rovnav_estimator.core import Estimator
from rovnav_estimator.params import EstimatorParams

__all__ = ["Estimator", "EstimatorParams"]
