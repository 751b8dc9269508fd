"""Parameters of a procedural orchard world (config/world.yaml documents every key).

The defaults are the paper's simulated orchard (section 4: 15 trees, 3 rows of 5) of young apple
trees, with the ground vegetation and background forest the paper's real data had (sections 5, 9).
"""
import dataclasses
from dataclasses import dataclass

from orchard_plumbing.params import ConfigError, check_choice, check_int, check_range, dataclass_from_dict

SEASONS = ("leafy", "leafless")

# Largest layouts accepted: far beyond any mission, small enough to catch a typo (rows=300).
MAX_ROWS = 100
MAX_TREES_PER_ROW = 200
MAX_SPACING = 50.0


@dataclass
class WorldConfig:
    """One orchard world; every length in metres, every angle in degrees."""
    rows: int = 3                       # number of tree rows
    trees_per_row: int = 5              # planting slots per row
    row_spacing: float = 4.0            # between row centre lines (m)
    tree_spacing: float = 1.5           # between trees along a row (m)
    row_angle: float = 0.0              # rows vs the map x axis (deg, counter-clockwise)
    missing: int = 0                    # planting slots left empty, chosen at random
    height_min: float = 1.5             # tree heights are uniform in [height_min, height_max] (m)
    height_max: float = 3.0
    seed: int = 0                       # every random choice of the world derives from it
    season: str = "leafy"               # "leafy" | "leafless" (the paper's test set was leafless)
    day: int = 0                        # lighting of the day; read by lighting.py, kept here as a world arg
    position_jitter: float = 0.05       # std of the planting position error (m)
    trunk_diameter_min: float = 0.04    # stem diameter 0.3 m above the ground (m)
    trunk_diameter_max: float = 0.08
    branch_count_min: int = 4           # scaffold branches per tree
    branch_count_max: int = 8
    branch_angle_min: float = 30.0      # scaffold angle from vertical (deg)
    branch_angle_max: float = 70.0
    leaf_density: float = 0.7           # 0..1: number and size of leaf clumps (leafy season)
    vegetation_fraction: float = 0.3    # fraction of stems with a vegetation clump near them
    vegetation_height_max: float = 0.5  # tallest ground vegetation (m)
    ground_clutter: float = 0.0         # 0..1: drip line, clods and grass tufts along the rows
    slope_deg: float = 0.0              # ground slope (deg)
    slope_azimuth_deg: float = 0.0      # direction of steepest ascent, from the map x axis (deg)
    forest: bool = True                 # background forest around the orchard
    forest_distance: float = 8.0        # orchard edge to the nearest forest geometry (m)
    forest_depth: float = 6.0           # width of the forest band (m)
    origin_x: float = 0.0               # map position of the first tree of the first row (m)
    origin_y: float = 0.0
    flight_margin: float = 5.0          # flight bounds = orchard rectangle + this margin (m)
    max_altitude: float = 8.0           # top of the flight bounds above the ground (m)

    def __post_init__(self):
        self.validate()

    def validate(self):
        """Raise ConfigError naming the first bad field and its allowed range; return self.

        Integer fields given as integral floats (3.0, from a launch arg) are stored as int.
        """
        self.rows = check_int("rows", self.rows, 1, MAX_ROWS)
        self.trees_per_row = check_int("trees_per_row", self.trees_per_row, 1, MAX_TREES_PER_ROW)
        check_range("tree_spacing", self.tree_spacing, 0.0, MAX_SPACING, low_open=True)
        # The localisation tells rows apart by the gap between them (sec. 4.3): wider than a tree's.
        check_range("row_spacing", self.row_spacing, self.tree_spacing if self.rows > 1 else 0.0, MAX_SPACING,
                    low_open=True)
        check_range("row_angle", self.row_angle, -360.0, 360.0)
        # At least one tree must remain, or there is nothing to scout.
        self.missing = check_int("missing", self.missing, 0, self.rows * self.trees_per_row - 1)
        # Below 1 m there is hardly a stem at 0.3 m to measure and no crown above it.
        check_range("height_min", self.height_min, 1.0, 10.0)
        check_range("height_max", self.height_max, self.height_min, 10.0)
        self.seed = check_int("seed", self.seed, 0, 2 ** 63 - 1)
        check_choice("season", self.season, SEASONS)
        self.day = check_int("day", self.day, 0, 10 ** 6)
        # Jitter beyond a quarter of the spacing would let neighbouring stems swap places.
        check_range("position_jitter", self.position_jitter, 0.0,
                    0.25 * min(self.row_spacing, self.tree_spacing))
        check_range("trunk_diameter_min", self.trunk_diameter_min, 0.0, 0.5, low_open=True)
        check_range("trunk_diameter_max", self.trunk_diameter_max, self.trunk_diameter_min, 0.5)
        self.branch_count_min = check_int("branch_count_min", self.branch_count_min, 0, 30)
        self.branch_count_max = check_int("branch_count_max", self.branch_count_max,
                                          self.branch_count_min, 30)
        check_range("branch_angle_min", self.branch_angle_min, 0.0, 90.0)
        check_range("branch_angle_max", self.branch_angle_max, self.branch_angle_min, 90.0)
        check_range("leaf_density", self.leaf_density, 0.0, 1.0)
        check_range("vegetation_fraction", self.vegetation_fraction, 0.0, 1.0)
        # 0.15 m is the shortest clump the generator makes.
        check_range("vegetation_height_max", self.vegetation_height_max, 0.15, 2.0)
        check_range("ground_clutter", self.ground_clutter, 0.0, 1.0)
        check_range("slope_deg", self.slope_deg, 0.0, 10.0)
        check_range("slope_azimuth_deg", self.slope_azimuth_deg, -360.0, 360.0)
        if not isinstance(self.forest, bool):
            raise ConfigError("forest", self.forest, "true or false")
        check_range("forest_distance", self.forest_distance, 0.0, 100.0, low_open=True)
        check_range("forest_depth", self.forest_depth, 0.0, 50.0, low_open=True)
        check_range("origin_x", self.origin_x, -1e5, 1e5)
        check_range("origin_y", self.origin_y, -1e5, 1e5)
        check_range("flight_margin", self.flight_margin, 0.0, 100.0)
        # The drone scouts 0.5 m above the tallest tree (paper section 4.1): leave room for it.
        check_range("max_altitude", self.max_altitude, self.height_max + 0.5, 100.0)
        # Store floats as floats, so to_dict() round-trips through YAML with stable types.
        for f in dataclasses.fields(self):
            if f.type in (float, "float"):
                setattr(self, f.name, float(getattr(self, f.name)))
        return self

    @property
    def n_slots(self):
        """Planting slots, empty ones included."""
        return self.rows * self.trees_per_row

    @property
    def n_trees(self):
        return self.n_slots - self.missing

    @property
    def leafy(self):
        return self.season == "leafy"

    @classmethod
    def from_dict(cls, values, prefix=""):
        """WorldConfig from a dict (e.g. the ~world ROS parameters); unknown keys are refused."""
        return dataclass_from_dict(cls, dict(values), prefix)

    def to_dict(self):
        return dataclasses.asdict(self)
