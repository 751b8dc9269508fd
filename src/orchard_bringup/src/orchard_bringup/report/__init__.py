"""The mission report (ROS-free): report.json, report.md, report.html, report_trees.csv,
trees.geojson and report_*.png from OUTPUT's mission.json, localisation.json and perception.json.
Keys documented in src/orchard_bringup/REPORT.md."""
from .inputs import ReportInputError
from .writer import write_report

__all__ = ["write_report", "ReportInputError"]
