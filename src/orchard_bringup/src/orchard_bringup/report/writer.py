"""write_report(output_dir): read the JSON inputs, render every report file in memory, then write
them atomically, report.json last. An error while reading or rendering changes no file; each file
is replaced whole (temp file + os.replace), so an older report stays intact until its successor is
complete."""
import json
import os

from . import atomic, build, examples, geojson_out, html_page, markdown, plots, trees_csv
from .inputs import load_inputs

REPORT_FILES = ("report.json", "report.md", "report.html", "report_trees.csv", "trees.geojson")


def render(output_dir, inputs):
    """(report dict, [(file name, bytes)]) without touching the disk."""
    report = build.build_report(inputs)
    paths = (inputs.get("mission") or {}).get("paths") or {}
    figures = plots.render_all(report["trees"], paths, inputs.get("trees_csv"))
    frames = examples.load(output_dir, report["examples"])
    report["examples"] = [entry for entry, _ in frames]
    report["plots"] = {name: caption for name, caption, _ in figures}
    report["files"] = [name for name, _, _ in figures] + list(REPORT_FILES)
    md = markdown.render(report, [(name, caption) for name, caption, _ in figures],
                         [(entry["file"], examples.caption(entry)) for entry, data in frames if data])
    page = html_page.render(report, [(png, caption) for _, caption, png in figures],
                            [(data, examples.caption(entry)) for entry, data in frames if data])
    text = json.dumps(build._finite(report), indent=2, allow_nan=False) + "\n"
    files = [(name, png) for name, _, png in figures]
    files += [("report_trees.csv", trees_csv.render(report["trees"]).encode("utf-8")),
              ("trees.geojson", geojson_out.render(report["trees"]).encode("utf-8")),
              ("report.md", md.encode("utf-8")),
              ("report.html", page.encode("utf-8")),
              ("report.json", text.encode("utf-8"))]
    return report, files


def write_report(output_dir):
    """Build OUTPUT/report.json, report.md, report.html, report_trees.csv, trees.geojson and the
    report_*.png figures from OUTPUT's mission.json, localisation.json, perception.json (each
    optional). Returns the report dict. Raises FileNotFoundError (no such folder) or
    inputs.ReportInputError (a malformed input, named)."""
    inputs = load_inputs(output_dir)
    report, files = render(output_dir, inputs)
    atomic.commit(output_dir, files)
    # A figure of an earlier run that has no data now would be stale: the report no longer shows it.
    for name, _, _ in plots.FIGURES:
        if name not in report["plots"] and os.path.exists(os.path.join(output_dir, name)):
            os.unlink(os.path.join(output_dir, name))
    return report
