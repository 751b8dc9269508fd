"""trees.geojson: every tree as a Point feature with its estimates, for farm tools (QGIS...).

Coordinates are in the `map` frame: x east, y north, in metres, origin the map origin (where the
simulator's world / the mapping started), not longitude / latitude. RFC 7946 dropped the "crs"
member and reserves plain coordinates for WGS 84, so we write no "crs" (a made-up one would be
misread) and say so in a top-level "coordinate_frame" member and in each feature's "frame"
property; a GIS user assigns a local engineering CRS, or georeferences with one known point."""
import json

COORDINATE_FRAME = {
    "frame": "map",
    "type": "local metric (not WGS 84)",
    "units": "m",
    "axes": "x east, y north (REP-103)",
    "origin": "origin of the map frame: the mapping / simulator world origin",
}


def _feature(t):
    truth = t.get("truth") or {}
    if t.get("estimated"):
        x, y, kind = t.get("x"), t.get("y"), "estimated"
    else:
        x, y, kind = truth.get("x"), truth.get("y"), "missed_true_tree"
    if x is None or y is None:
        return None
    props = {"frame": "map", "kind": kind, "id": t.get("id"), "row": t.get("row"),
             "position_source": t.get("position_source"), "position_error_m": t.get("position_error_m"),
             "truth": truth or None}
    for q in ("height", "trunk_diameter", "crown_width"):
        props[q] = t.get(q) or {}
    return {"type": "Feature", "id": "tree-%s" % (t.get("id") if t.get("estimated") else "truth-%s" % truth.get("id")),
            "geometry": {"type": "Point", "coordinates": [x, y]}, "properties": props}


def build(trees):
    features = [f for f in (_feature(t) for t in trees) if f is not None]
    return {"type": "FeatureCollection", "coordinate_frame": COORDINATE_FRAME, "features": features}


def render(trees):
    return json.dumps(build(trees), indent=1, allow_nan=False) + "\n"
