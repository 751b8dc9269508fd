"""report.html: one self-contained file (inline CSS, every image a data: URI) with the content of
report.md, so it can be mailed or opened offline."""
import base64
import html

from .tables import all_tables

STYLE = """
body { font-family: sans-serif; max-width: 1100px; margin: 1em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 0.3em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; white-space: nowrap; }
th { background: #eee; } td:first-child, th:first-child { text-align: left; }
td.paper { color: #666; background: #f7f7f7; }
p.note { color: #555; font-size: 0.85em; font-style: italic; margin: 0.2em 0; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #444; font-size: 0.9em; }
"""


def data_uri(png_bytes):
    return "data:image/png;base64," + base64.b64encode(png_bytes).decode("ascii")


def table_html(table):
    e = html.escape
    out = ["<h2>%s</h2>" % e(table.title)]
    if table.rows:
        out.append("<table><tr>%s</tr>" % "".join("<th>%s</th>" % e(h) for h in table.header))
        for row in table.rows:
            cells = []
            for header, cell in zip(table.header, row):
                cls = ' class="paper"' if header == "paper" else ""
                cells.append("<td%s>%s</td>" % (cls, e(str(cell))))
            out.append("<tr>%s</tr>" % "".join(cells))
        out.append("</table>")
    out += ['<p class="note">%s</p>' % e(str(n)) for n in table.notes if n]
    return "\n".join(out)


def _figure(png, caption):
    return '<figure><img src="%s" alt="%s"><figcaption>%s</figcaption></figure>' % (
        data_uri(png), html.escape(caption, quote=True), html.escape(caption))


def render(report, figures, examples):
    """figures and examples: [(PNG bytes, caption)]."""
    e = html.escape
    inputs = ", ".join(k for k, present in report["inputs"].items() if present) or "no input files"
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             "<title>OrchardScout report</title><style>%s</style></head><body>" % STYLE,
             "<h1>OrchardScout report</h1>",
             "<p>Generated %s from %s. Source: %s. Machine: %s.</p>" % (
                 e(report["generated_utc"]), e(inputs), e(str(report.get("source") or "unknown")),
                 e(str(report["machine"]["cpu"]))),
             "<p>Every figure is also in <code>report.json</code>; per-tree data in "
             '<a href="report_trees.csv">report_trees.csv</a> and <a href="trees.geojson">trees.geojson</a>.</p>']
    parts += [table_html(t) for t in all_tables(report)]
    parts.append("<h2>Figures</h2>")
    parts += [_figure(png, caption) for png, caption in figures] or ['<p class="note">No figure.</p>']
    parts.append("<h2>Example frames</h2>")
    parts += [_figure(png, caption) for png, caption in examples] or [
        '<p class="note">No example frame in perception.json.</p>']
    parts.append("</body></html>\n")
    return "\n".join(parts)
