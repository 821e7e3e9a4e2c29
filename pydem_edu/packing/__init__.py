"""Packing generators: fill a polygon with particles before a run (REDF, paper section 2)."""

from pydem_edu.packing.redf import Packing, expected_count, polygon_area, redf_pack

__all__ = ["Packing", "expected_count", "polygon_area", "redf_pack"]
