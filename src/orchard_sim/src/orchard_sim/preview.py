"""One PNG that shows a world to a person (ROS-free): ``render_preview(WorldConfig, path)``.

Left, the top view in the map frame: background forest (crowns and trunks), the planted orchard
rectangle, the flight bounds, ground vegetation clumps, every orchard tree as its crown circle
(crown_width) around its stem, with its id, and the rows labelled at their start; the preview
camera and its colour field of view. Right, what that camera sees from the lane: the D435i colour
frame with the per-frame truth boxes (solid: labelled by the dataset rule, full = whole tree in
view, partial = cut by the border; dashed grey: in view but not labelled), and the noisy depth
frame of the depth stream, 0-3 m on a colour map, invalid pixels black.
"""
import math
from dataclasses import dataclass

import numpy as np
from orchard_plumbing import atomic_io

from .camera_model import CameraConfig, T_map_optical
from .dataset import base_pose_for_optical, label_decision, stream_intrinsics, tree_image_fractions
from .depth_noise import apply_depth_noise
from .frame_truth import TreeVertexIndex, tree_boxes
from .lighting import lighting_for_day
from .mesh import build_mesh
from .orchard import generate_world, row_frame
from .raster import make_renderer
from .world import MATERIAL_FOREST_LEAF, OWNER_FOREST, OWNER_VEGETATION
from .world_config import WorldConfig

DEPTH_VMAX = 3.0   # m, top of the depth colour map (the paper's depth limit)


@dataclass
class PreviewCamera:
    """Where the preview camera stands, in the row frame of the world (m, degrees).

    row: the row it faces; lane: +1 looks at it from the lane on its +across side (between it and
    the next row), -1 from the other side; u: along the row from the first planting slot (None =
    the middle); standoff: from the row centre line (None = half the row spacing, the lane centre);
    height: of the colour optical centre above the ground; pitch_deg: + = looking down.
    """
    row: int = 0
    lane: int = 1
    u: float = None
    standoff: float = None
    height: float = 1.5
    pitch_deg: float = 5.0

    def pose(self, world):
        """(x, y, h, yaw, pitch) of the colour optical centre (h above the ground)."""
        wc = world.config
        origin, along, across = row_frame(wc)
        lane = 1 if self.lane >= 0 else -1
        if wc.rows == 1 or not 0 <= self.row < wc.rows:
            row = min(max(self.row, 0), wc.rows - 1)
        else:
            row = self.row
        u = 0.5 * (wc.trees_per_row - 1) * wc.tree_spacing if self.u is None else self.u
        d = 0.5 * wc.row_spacing if self.standoff is None else self.standoff
        xy = origin + u * along + (row * wc.row_spacing + lane * d) * across
        facing = -lane * across
        return (float(xy[0]), float(xy[1]), float(self.height), math.atan2(facing[1], facing[0]),
                math.radians(self.pitch_deg))


def render_preview(world_cfg=None, path="world.png", camera=None, resolution=(1280, 720), dpi=100):
    """Write the preview PNG of ``world_cfg`` to ``path``; returns a dict of what it shows."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    world_cfg = WorldConfig() if world_cfg is None else world_cfg
    camera = PreviewCamera() if camera is None else camera
    world = generate_world(world_cfg)
    mesh = build_mesh(world)
    renderer = make_renderer(mesh, lighting_for_day(world_cfg.day), seed=world_cfg.seed)
    index = TreeVertexIndex(mesh)
    cam = CameraConfig()
    w, h = resolution
    ci, di = stream_intrinsics("color", w, h), stream_intrinsics("depth", w, h)
    x, y, hc, yaw, pitch = camera.pose(world)
    base = base_pose_for_optical(world, cam, x, y, hc, yaw, pitch)
    Tc = T_map_optical(*base, cam, stream="color")
    Td = T_map_optical(*base, cam, stream="depth")
    rng = np.random.default_rng([world_cfg.seed, 77])
    cview = renderer.render(Tc, ci, want_color=True, rng=rng)
    dview = renderer.render(Td, di, want_color=False)
    depth = apply_depth_noise(dview.z, cam.noise, rng, cam.depth_min, cam.depth_max)
    boxes = tree_boxes(world, mesh, Tc, ci, cview, cam.depth_max, index)
    fractions = tree_image_fractions(index, Tc, ci)

    fig = Figure(figsize=(19.2, 10.0), dpi=dpi)
    FigureCanvasAgg(fig)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.08], left=0.04, right=0.97, top=0.92, bottom=0.05,
                          wspace=0.12, hspace=0.16)
    ax_top = fig.add_subplot(gs[:, 0])
    ax_rgb = fig.add_subplot(gs[0, 1])
    ax_depth = fig.add_subplot(gs[1, 1])
    _draw_top_view(ax_top, world, (x, y, yaw), ci.hfov_deg,
                   "%.1f m up, pitch %.0f deg" % (hc, math.degrees(pitch)))
    labelled = _draw_colour(ax_rgb, cview.rgb, boxes, fractions, ci, world)
    _draw_depth(fig, ax_depth, depth, di)
    heights = [t.height for t in world.trees]
    fig.suptitle("orchard_sim world: %d rows x %d slots (%d trees), seed %d, %s, day %d | row spacing %.2f m, "
                 "tree spacing %.2f m, row angle %.0f deg | heights %.2f-%.2f m"
                 % (world_cfg.rows, world_cfg.trees_per_row, len(world.trees), world_cfg.seed, world_cfg.season,
                    world_cfg.day, world_cfg.row_spacing, world_cfg.tree_spacing, world_cfg.row_angle,
                    min(heights), max(heights)), fontsize=14)
    atomic_io.write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi))
    return dict(path=path, trees=len(world.trees), boxes=len(boxes), labelled=labelled,
                camera=dict(x=x, y=y, height=hc, yaw=yaw, pitch=pitch),
                valid_depth_fraction=float(np.mean(depth > 0)))


def _draw_top_view(ax, world, cam_xy_yaw, hfov_deg, cam_label=""):
    from matplotlib.patches import Circle, Ellipse, Polygon, Rectangle, Wedge

    wc = world.config
    p = world.primitives
    # Background forest: crowns (big ellipsoids) and trunks.
    forest = (p.ell_owner == OWNER_FOREST) & (p.ell_material == MATERIAL_FOREST_LEAF)
    for c, r in zip(p.ell_center[forest], p.ell_radii[forest]):
        ax.add_patch(Ellipse(c[:2], 2 * r[0], 2 * r[1], facecolor="#1f5a26", edgecolor="none", alpha=0.35, zorder=1))
    trunks = p.seg_owner == OWNER_FOREST
    ax.plot(p.seg_p0[trunks, 0], p.seg_p0[trunks, 1], ".", color="#4a3320", ms=3, zorder=2)
    # Ground vegetation clumps.
    veg = p.ell_owner == OWNER_VEGETATION
    for c, r in zip(p.ell_center[veg], p.ell_radii[veg]):
        ax.add_patch(Ellipse(c[:2], 2 * r[0], 2 * r[1], facecolor="#b5c43a", edgecolor="#6d7a1c", lw=0.5,
                             alpha=0.9, zorder=3))
    # Extent: the flight bounds plus the near edge of the forest.
    lo, hi = world.bounds_min, world.bounds_max
    margin = max(min(wc.forest_distance + 2.0, 12.0) - wc.flight_margin, 1.0) if wc.forest else 1.0
    extent = max(hi[0] - lo[0], hi[1] - lo[1]) + 2 * margin
    # Ids about half a tree spacing tall: readable on the paper's 15 trees and on 10 x 30.
    points_per_m = 8.5 * 72.0 / extent
    font = float(np.clip(0.45 * min(wc.tree_spacing, wc.row_spacing) * points_per_m, 4.0, 10.0))
    # Orchard rectangle and flight bounds.
    ax.add_patch(Polygon(world.orchard_corners, closed=True, fill=False, ls="--", lw=1.5, ec="#5b4a2e",
                         zorder=4))
    ax.add_patch(Rectangle(lo[:2], hi[0] - lo[0], hi[1] - lo[1], fill=False, ls=":", lw=1.8, ec="#c0392b",
                           zorder=4))
    # Row centre lines and labels.
    origin, along, across = row_frame(wc)
    for r in range(wc.rows):
        a = origin + r * wc.row_spacing * across - 0.5 * wc.tree_spacing * along
        b = origin + r * wc.row_spacing * across + (wc.trees_per_row - 0.5) * wc.tree_spacing * along
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="#8d6e4a", lw=0.8, alpha=0.6, zorder=4)
        t = a - 0.45 * wc.tree_spacing * along
        ax.text(t[0], t[1], "row %d" % r, ha="right", va="center", fontsize=font + 1, color="#5b4a2e",
                rotation=wc.row_angle, rotation_mode="anchor", zorder=8)
    # Orchard trees: crown circle, stem, id.
    leafy = wc.leafy
    for t in world.trees:
        ax.add_patch(Circle((t.x, t.y), 0.5 * t.crown_width, facecolor="#4caf50" if leafy else "none",
                            edgecolor="#1b5e20" if leafy else "#6d4c41", lw=1.0, alpha=0.55 if leafy else 0.9,
                            zorder=5))
        ax.add_patch(Circle((t.x, t.y), max(0.5 * t.trunk_diameter, 0.04), color="#3e2723", zorder=6))
        ax.text(t.x, t.y + 0.12 * wc.tree_spacing, "%d" % t.id, ha="center", va="bottom", fontsize=font,
                fontweight="bold", zorder=7)
    # Preview camera and its colour field of view.
    cx, cy, yaw = cam_xy_yaw
    ax.add_patch(Wedge((cx, cy), 3.0, math.degrees(yaw) - hfov_deg / 2, math.degrees(yaw) + hfov_deg / 2,
                       facecolor="#2980b9", alpha=0.18, edgecolor="#2980b9", zorder=6))
    ax.plot([cx], [cy], marker="o", color="#2980b9", ms=8, zorder=9)
    ax.annotate("camera %s" % cam_label, (cx, cy), xytext=(9, 9), textcoords="offset points", color="#1a5276",
                fontsize=max(font, 8.0), va="bottom", zorder=9,
                bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=1.0))
    ax.set_xlim(lo[0] - margin, hi[0] + margin)
    ax.set_ylim(lo[1] - margin, hi[1] + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("map x (m, east)")
    ax.set_ylabel("map y (m, north)")
    ax.set_facecolor("#e8e4c9")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_title("top view: tree ids and crowns, stems, vegetation (yellow-green), forest (dark green)")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Line2D([], [], ls="--", color="#5b4a2e", label="orchard rectangle"),
               Line2D([], [], ls=":", color="#c0392b", lw=1.8, label="flight bounds"),
               Patch(facecolor="#4caf50" if leafy else "none", edgecolor="#1b5e20" if leafy else "#6d4c41",
                     alpha=0.7, label="tree crown (crown width), id"),
               Line2D([], [], ls="none", marker="o", color="#3e2723", ms=4, label="stem"),
               Patch(facecolor="#b5c43a", edgecolor="#6d7a1c", label="ground vegetation"),
               Patch(facecolor="#1f5a26", alpha=0.35, label="background forest"),
               Patch(facecolor="#2980b9", alpha=0.3, label="preview camera, colour FOV (3 m)")]
    ax.legend(handles=handles, loc="upper right", fontsize=9, framealpha=0.9)


def _draw_colour(ax, rgb, boxes, fractions, intr, world):
    from matplotlib.patches import Rectangle

    ax.imshow(rgb, extent=(0, intr.width, intr.height, 0), interpolation="bilinear")
    labelled = 0
    for b in boxes:
        ok, _ = label_decision(b, fractions.get(b.tree_id, 0.0), intr)
        labelled += ok
        colour = ("#00e676" if b.fully_in_view else "#ffd600") if ok else "#bdbdbd"
        ax.add_patch(Rectangle((b.x_min, b.y_min), b.x_max - b.x_min, b.y_max - b.y_min, fill=False,
                               ec=colour, lw=2.0 if ok else 1.0, ls="-" if ok else "--"))
        if ok:
            text = ("%d  %.2f m%s" % (b.tree_id, b.height, "" if b.fully_in_view else " (partial)")
                    if len(boxes) <= 8 else "%d" % b.tree_id)
            ax.text(b.x_min + 4, b.y_min + 4, text,
                    color="black", fontsize=9, va="top",
                    bbox=dict(facecolor=colour, edgecolor="none", alpha=0.85, pad=1.5))
    ax.set_xlim(0, intr.width)
    ax.set_ylim(intr.height, 0)
    ax.set_title("colour %dx%d (%.0fx%.0f deg) with truth boxes: green full, yellow partial, grey dashed "
                 "not labelled" % (intr.width, intr.height, intr.hfov_deg, intr.vfov_deg), fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    return int(labelled)


def _draw_depth(fig, ax, depth, intr):
    import matplotlib

    cmap = matplotlib.colormaps["turbo"].copy()
    cmap.set_bad("black")
    shown = np.ma.masked_where(~(depth > 0), depth)
    im = ax.imshow(shown, cmap=cmap, vmin=0.0, vmax=DEPTH_VMAX, extent=(0, intr.width, intr.height, 0),
                   interpolation="nearest")
    ax.set_title("depth %dx%d (%.0fx%.0f deg), D435i noise model, 0-%.0f m, invalid black (%.0f %% valid)"
                 % (intr.width, intr.height, intr.hfov_deg, intr.vfov_deg, DEPTH_VMAX,
                    100.0 * np.mean(depth > 0)), fontsize=10)
    ax.set_xticks([])
    ax.set_yticks([])
    cb = fig.colorbar(im, ax=ax, fraction=0.035, pad=0.01)
    cb.set_label("depth (m)")
