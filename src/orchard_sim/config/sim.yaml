# Simulator loop (orchard_sim sim_node, private namespace ~sim).
physics_rate: 100.0      # (float, Hz, (0, 1000]) drone integration and collision checks
odom_rate: 50.0          # (float, Hz, (0, physics_rate]) /odom and odom->base_link tf
clock_rate: 50.0         # (float, Hz, (0, physics_rate]) /clock, and with every frame, odometry and collision
                         #   (each subscriber wakes for every /clock: not at every physics tick)
real_time_factor: 1.0    # (float, -, [0, 100]) sim seconds per wall second; 0 = as fast as possible.
                         #   Rendering slower than this slows sim time down: no promised frame is skipped.
camera_enabled: true     # (bool) render and publish the D435i streams (toggle at run time: /camera/enable)
noise_seed: -1           # (int, -, >= -1) depth-noise seed; -1 = the world seed
renderer: auto           # (str, -, auto|raster|raycast) the D435i's renderer: raster = the compiled scan
                         #   converter (render/), raycast = Embree (slower, same images); auto = raster
                         #   where liborchard_render.so loads, else raycast with a warning
