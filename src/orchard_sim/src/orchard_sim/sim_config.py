"""Configuration of the simulator loop (``config/sim.yaml``)."""
from dataclasses import asdict, dataclass

from orchard_plumbing.params import ConfigError, check_int, check_range, dataclass_from_dict


@dataclass
class SimConfig:
    physics_rate: float = 100.0      # Hz: drone integration and collision checks
    odom_rate: float = 50.0          # Hz: /odom and the odom -> base_link transform
    clock_rate: float = 50.0         # Hz: /clock (also at every frame, odometry and collision)
    real_time_factor: float = 1.0    # sim s per wall s; 0 = as fast as possible
    camera_enabled: bool = True      # render and publish the D435i streams
    noise_seed: int = -1             # depth-noise seed; -1 = the world seed
    renderer: str = "auto"           # raster (compiled scan converter) | raycast (Embree) | auto

    def __post_init__(self):
        self.validate()

    def validate(self):
        check_range("sim/physics_rate", self.physics_rate, 0.0, 1000.0, low_open=True)
        check_range("sim/odom_rate", self.odom_rate, 0.0, self.physics_rate, low_open=True)
        check_range("sim/clock_rate", self.clock_rate, 0.0, self.physics_rate, low_open=True)
        check_range("sim/real_time_factor", self.real_time_factor, 0.0, 100.0)
        if not isinstance(self.camera_enabled, bool):
            raise ConfigError("sim/camera_enabled", self.camera_enabled, "true or false")
        check_int("sim/noise_seed", self.noise_seed, -1)
        if self.renderer not in ("auto", "raster", "raycast"):
            raise ConfigError("sim/renderer", self.renderer, "auto, raster or raycast")

    @classmethod
    def from_dict(cls, values):
        return dataclass_from_dict(cls, dict(values), prefix="sim/")

    def to_dict(self):
        return asdict(self)
