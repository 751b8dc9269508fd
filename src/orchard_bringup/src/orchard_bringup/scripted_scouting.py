"""A scripted scouting pattern for the demo flight, until the mission executive exists.

The drone flies over every row's centre line, lane by lane in a snake, at a fixed clearance above
the tallest possible tree (the paper's 0.5 m, section 4.1) with the camera straight down. It uses
only what a farmer knows of the field: rows, spacings, angle and the first tree's position.
"""
import math
from dataclasses import dataclass
from typing import List


@dataclass
class Waypoint:
    x: float
    y: float
    z: float
    yaw: float            # rad, heading along the row
    gimbal_pitch: float   # rad, pi/2 = straight down


def row_snake(rows, trees_per_row, row_spacing, tree_spacing, row_angle_deg, origin_x, origin_y,
              altitude, overshoot=1.0) -> List[Waypoint]:
    """Two waypoints per row (its ends plus `overshoot` m), alternating direction row by row."""
    if rows < 1 or trees_per_row < 1:
        raise ValueError("rows and trees_per_row must be >= 1, got %r and %r" % (rows, trees_per_row))
    a = math.radians(row_angle_deg)
    along = (math.cos(a), math.sin(a))
    across = (-math.sin(a), math.cos(a))
    length = (trees_per_row - 1) * tree_spacing
    points = []
    for r in range(rows):
        ends = [-overshoot, length + overshoot]
        yaw = a
        if r % 2 == 1:
            ends.reverse()
            yaw = a + math.pi
        for s in ends:
            x = origin_x + s * along[0] + r * row_spacing * across[0]
            y = origin_y + s * along[1] + r * row_spacing * across[1]
            points.append(Waypoint(x, y, altitude, math.atan2(math.sin(yaw), math.cos(yaw)), math.pi / 2))
    return points


def path_length(points):
    return sum(math.dist((p.x, p.y, p.z), (q.x, q.y, q.z)) for p, q in zip(points, points[1:]))
