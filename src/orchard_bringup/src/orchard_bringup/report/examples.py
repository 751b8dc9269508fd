"""Example frames (drawn by tree_fusion with boxes and heights) that perception.json lists: each is
checked to be a PNG inside the output folder before the report links or embeds it."""
import os

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def load(output_dir, examples):
    """[(entry with "exists" and maybe "problem", PNG bytes or None)] for each example entry."""
    root = os.path.realpath(output_dir)
    out = []
    for e in examples:
        entry = dict(e)
        rel = entry.get("file")
        data, problem = None, None
        if not isinstance(rel, str) or not rel:
            problem = "no \"file\" in the example"
        else:
            path = os.path.realpath(os.path.join(root, rel))
            if os.path.commonpath([root, path]) != root:
                problem = "%s lies outside the output folder" % rel
            elif not os.path.isfile(path):
                problem = "%s does not exist" % rel
            else:
                with open(path, "rb") as f:
                    data = f.read()
                if not data.startswith(PNG_MAGIC):
                    data, problem = None, "%s is not a PNG file" % rel
        entry["exists"] = data is not None
        if problem:
            entry["problem"] = problem
        out.append((entry, data))
    return out


def caption(entry):
    methods = entry.get("methods")
    text = os.path.basename(entry.get("file") or "?")
    if methods:
        text += ": " + ", ".join(str(m) for m in methods)
    if entry.get("stamp") is not None:
        text += " (t = %s s)" % entry["stamp"]
    return text
