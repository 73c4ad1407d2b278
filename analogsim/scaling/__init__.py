"""Scaling: from problem units to machine units and machine time, and the
scaling tables the programmers of the period filled in by hand."""

from .tables import ScalingTable, scaling_table, write_tables, stale_tables

__all__ = ["ScalingTable", "scaling_table", "write_tables", "stale_tables"]
