"""Attitude filters selectable by ``EstimatorParams.attitude``.

``"thesis"`` is the 6-state Euler-angle filter of thesis 5.4, kept in :mod:`rovnav_estimator.core`
(its matrices in :mod:`rovnav_estimator.model`); ``"eskf"`` is the quaternion error-state filter
of :mod:`.eskf`. :func:`make_attitude` gives the object core.py steps, or None for the thesis.
"""

from __future__ import annotations

from rovnav_estimator.attitude.eskf import EskfAttitude
from rovnav_estimator.params import EstimatorParams

ATTITUDE_FILTERS = ("thesis", "eskf")


def make_attitude(params: EstimatorParams) -> EskfAttitude | None:
    if params.attitude == "eskf":
        return EskfAttitude(params)
    return None


__all__ = ["ATTITUDE_FILTERS", "EskfAttitude", "make_attitude"]
