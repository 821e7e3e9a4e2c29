"""Measurements: pure functions of a simulation or of recorded states."""

from pydem_edu.measure.deposit import (
    DepositMetrics,
    deposit_metrics,
    front_position,
    gap_rule_extent,
    rear_position,
    solid_thickness_profile,
    spread,
    thickness,
    travel_angle,
)
from pydem_edu.measure.impacts import ImpactResult, normal_impact

__all__ = [
    "DepositMetrics",
    "ImpactResult",
    "deposit_metrics",
    "front_position",
    "gap_rule_extent",
    "normal_impact",
    "rear_position",
    "solid_thickness_profile",
    "spread",
    "thickness",
    "travel_angle",
]
