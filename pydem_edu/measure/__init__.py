"""Measurements: pure functions of a simulation or of recorded states."""

from pydem_edu.measure.impacts import ImpactResult, normal_impact

__all__ = ["ImpactResult", "normal_impact"]
