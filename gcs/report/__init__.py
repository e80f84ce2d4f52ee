"""Flight report: metrics and figures from recorded telemetry (standard MAVLink messages only)."""

from gcs.report.metrics import Analysis, Survey, analyse
from gcs.report.telemetry import Flight, extract
from gcs.report.writer import write_report

__all__ = ["Analysis", "Flight", "Survey", "analyse", "extract", "write_report"]
