# Procedural orchard world of the simulator (orchard_sim/world_config.py, WorldConfig).
# Every key with its default; a bad value stops the launch with a ConfigError naming the key.
# Format of each comment: (type, unit, range) meaning - paper section where it applies.
# Frame: map (REP-103/105: x east, y north, z up); the ground is z = slope_x * x + slope_y * y.
rows: 3                       # (int, -, [1, 100]) number of tree rows - sec. 4 (the paper's world: 15 trees)
trees_per_row: 5              # (int, -, [1, 200]) planting slots per row - sec. 4
row_spacing: 4.0              # (float, m, (tree_spacing, 50]; (0, 50] for one row) between row centre lines: rows farther apart than trees - sec. 4.3
tree_spacing: 1.5             # (float, m, (0, 50]) between trees along a row - sec. 4.3
row_angle: 0.0                # (float, deg, [-360, 360]) rows vs the map x axis, counter-clockwise; rows stack at +90 deg
missing: 0                    # (int, -, [0, rows*trees_per_row - 1]) planting slots left empty at random; ids stay contiguous
height_min: 1.5               # (float, m, [1, 10]) shortest tree (ground to highest point) - sec. 8.1 height truth
height_max: 3.0               # (float, m, [height_min, 10]) tallest tree; young apple trees - sec. 4.1 (h_tree_max)
seed: 0                       # (int, -, [0, 2^63-1]) every random choice of the world; other seeds = other trees - sec. 5
season: leafy                 # (str, -, leafy|leafless) leafless = wood only, as the paper's test set - sec. 9
day: 0                        # (int, -, [0, 1e6]) lighting of the day (lighting.py); another day for test sets - sec. 5
position_jitter: 0.05         # (float, m, [0, spacing/4]) std of the planting position error
trunk_diameter_min: 0.04      # (float, m, (0, 0.5]) stem diameter 0.3 m above the ground, lower bound
trunk_diameter_max: 0.08      # (float, m, [trunk_diameter_min, 0.5]) stem diameter at 0.3 m, upper bound
branch_count_min: 4           # (int, -, [0, 30]) scaffold branches per tree, lower bound
branch_count_max: 8           # (int, -, [branch_count_min, 30]) scaffold branches per tree, upper bound
branch_angle_min: 30.0        # (float, deg, [0, 90]) scaffold angle from vertical, lower bound
branch_angle_max: 70.0        # (float, deg, [branch_angle_min, 90]) scaffold angle from vertical, upper bound
leaf_density: 0.7             # (float, -, [0, 1]) number and size of leaf clumps when leafy; 0 = none
vegetation_fraction: 0.3      # (float, -, [0, 1]) fraction of stems with ground vegetation 0.15-0.4 m from them - sec. 9
vegetation_height_max: 0.5    # (float, m, [0.15, 2]) tallest ground vegetation clump - sec. 5, 9
ground_clutter: 0.0           # (float, -, [0, 1]) a drip line, clods and grass tufts up to 15 cm along the rows (real ground; beyond the paper)
slope_deg: 0.0                # (float, deg, [0, 10]) ground slope (RANSAC still finds one plane) - sec. 6
slope_azimuth_deg: 0.0        # (float, deg, [-360, 360]) direction of steepest ascent, from the map x axis
forest: true                  # (bool, -, true|false) background forest around the orchard - sec. 5, 9
forest_distance: 8.0          # (float, m, (0, 100]) orchard edge to the nearest forest geometry; beyond the 3 m depth range - sec. 9
forest_depth: 6.0             # (float, m, (0, 50]) width of the forest band
origin_x: 0.0                 # (float, m, [-1e5, 1e5]) map x of the first tree of the first row
origin_y: 0.0                 # (float, m, [-1e5, 1e5]) map y of the first tree of the first row
flight_margin: 5.0            # (float, m, [0, 100]) flight bounds = orchard rectangle (half a spacing of border) + this
max_altitude: 8.0             # (float, m, [height_max + 0.5, 100]) top of the flight bounds above the ground - sec. 4.1
