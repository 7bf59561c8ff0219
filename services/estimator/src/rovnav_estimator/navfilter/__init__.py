"""The navigation filter (``EstimatorParams.position = "model"``): position, velocity through
the water and water current in one extended Kalman filter driven by a VideoRay surge/sway model.

``vehicle_model`` holds the physics (thrust map, damping, tether pull), ``ekf`` the filter
(predict, aiding updates, delayed fixes, innovation gating), ``params`` their declarations.
"""

from rovnav_estimator.navfilter.ekf import NavFilter, StepInputs
from rovnav_estimator.navfilter.vehicle_model import VehicleModel

__all__ = ["NavFilter", "StepInputs", "VehicleModel"]
