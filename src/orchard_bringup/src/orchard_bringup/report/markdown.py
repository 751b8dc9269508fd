"""report.md: the tables, the figures linked (PNG files beside it), example frames linked."""
from .tables import all_tables


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def table_md(table):
    lines = ["## " + table.title, ""]
    if table.rows:
        lines.append("| " + " | ".join(_cell(h) for h in table.header) + " |")
        lines.append("|" + "|".join("---" for _ in table.header) + "|")
        lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in table.rows]
        lines.append("")
    lines += ["_%s_" % _cell(n) for n in table.notes if n]
    if table.notes:
        lines.append("")
    return lines


def render(report, figures, examples):
    """figures: [(file name, caption)] written beside report.md; examples: [(path relative to the
    output folder, caption)]."""
    lines = ["# OrchardScout report", "",
             "Generated %s from %s. Source: %s. Machine: %s." % (
                 report["generated_utc"],
                 ", ".join(k for k, present in report["inputs"].items() if present) or "no input files",
                 report.get("source") or "unknown", report["machine"]["cpu"]),
             "Every figure is also in `report.json` (keys in REPORT.md); per-tree data in "
             "[report_trees.csv](report_trees.csv) and [trees.geojson](trees.geojson).", ""]
    for table in all_tables(report):
        lines += table_md(table)
    lines += ["## Figures", ""]
    if not figures:
        lines += ["_No figure: nothing to plot in the inputs._", ""]
    for name, caption in figures:
        lines += ["![%s](%s)" % (_cell(caption), name), "", "_%s_" % _cell(caption), ""]
    lines += ["## Example frames", ""]
    if not examples:
        lines += ["_No example frame in perception.json._", ""]
    for path, caption in examples:
        lines += ["![%s](%s)" % (_cell(caption), path), "", "_%s_" % _cell(caption), ""]
    return "\n".join(lines)
