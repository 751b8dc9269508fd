# Kinematic drone of the orchard simulator (orchard_sim/drone.py, DroneConfig).
# Every key with its default; a bad value stops the launch with a ConfigError naming the key.
# Format of each comment: (type, unit, range) meaning.
radius: 0.3                        # (float, m, (0, 5]) radius of the collision sphere around base_link
max_speed: 2.0                     # (float, m/s, (0, 20]) horizontal speed limit; also the default goal speed
max_vertical_speed: 1.0            # (float, m/s, (0, 10]) vertical speed limit
max_accel: 2.0                     # (float, m/s^2, (0, 20]) limit on the norm of the velocity change per second
max_yaw_rate: 1.5                  # (float, rad/s, (0, 10]) yaw rate limit
max_gimbal_rate: 1.0               # (float, rad/s, (0, 10]) gimbal pitch rate limit
gimbal_min: -0.5                   # (float, rad, [-pi/2, pi/2]) lowest gimbal pitch (negative = camera looking up)
gimbal_max: 1.5707963267948966     # (float, rad, (gimbal_min, pi/2]) highest gimbal pitch (pi/2 = straight down)
default_tolerance: 0.1             # (float, m, (0, 5]) goal position tolerance when a goal gives 0
yaw_tolerance: 0.1                 # (float, rad, (0, pi]) goal yaw and gimbal tolerance
takeoff_altitude: 1.5              # (float, m, [radius, 100]) height above the ground of the takeoff goal
# home_x: 0.0                      # (float, m, finite) start x in the map; unset = chosen by the simulator
#                                     (rosparam cannot hold null: leave the key out to keep it unset)
# home_y: 0.0                      # (float, m, finite) start y in the map; unset = chosen by the simulator
home_yaw: 0.0                      # (float, rad, [-pi, pi]) start yaw, 0 = facing +x (east)
goal_timeout_factor: 3.0           # (float, -, [1, 100]) goal timeout = factor * nominal time (move + yaw + gimbal)
goal_timeout_min: 10.0             # (float, s, (0, 3600]) shortest goal timeout
