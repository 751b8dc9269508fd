# Simulated Intel RealSense D435i (orchard_sim camera_model.CameraConfig, private namespace ~camera).
# Format of each comment: (type, unit, range) meaning. The paper recorded RGB-D with a D435i and
# depth at 1280x720 (sec. 5) and used depth only up to 3 m (sec. 9).
# Frames: camera_link (x forward, y left, z up) in base_link; optical frames z forward, x right,
# y down; depth optical frame at camera_link, colour optical frame color_offset_y along +y.

depth:                        # depth stream: /camera/depth/image_rect_raw (16UC1, mm), camera_info
  width: 1280                 # (int, px, 1280x720 | 848x480 | 640x480) sec. 5: depth recorded at 1280x720
  height: 720                 # (int, px, see width) image height
  # hfov_deg: 87.0            # (float, deg, [10, 120]) horizontal FOV; unset = the D435i's at this
                              #   resolution: 87 at 1280x720 and 848x480, 71.2 at 640x480 (a 4:3 crop)
  # vfov_deg: 58.0            # (float, deg, [10, 120]) vertical FOV; unset = the D435i's: 58
  fps: 15.0                   # (float, Hz, [0.5, 90]) frame rate in sim time
color:                        # colour stream: /camera/color/image_raw (rgb8), camera_info
  width: 1280                 # (int, px, 1280x720 | 640x480) colour resolution (YOLO resizes it to 416x416, sec. 5)
  height: 720                 # (int, px, see width) image height
  # hfov_deg: 69.0            # (float, deg, [10, 120]) horizontal FOV; unset = the D435i's RGB FOV at
                              #   this resolution: 69 at 1280x720, 54.5 at 640x480
  # vfov_deg: 42.0            # (float, deg, [10, 120]) vertical FOV; unset = the D435i's: 42
  fps: 15.0                   # (float, Hz, [0.5, 90]) frame rate in sim time
depth_min: 0.28               # (float, m, [0.1, 1]) closest valid depth (D435i min-Z at 1280x720); nearer = 0
depth_max: 3.0                # (float, m, (depth_min, 10]) farthest published depth: sec. 9, the 3 m depth limit
color_offset_y: 0.015         # (float, m, [-0.1, 0.1]) colour optical centre along +y of camera_link (D435i)
mount_x: 0.1                  # (float, m, [-1, 1]) camera_link (gimbal pivot) ahead of base_link
mount_z: -0.05                # (float, m, [-1, 1]) camera_link above (+) / below (-) base_link
publish_cloud: true           # (bool) publish /camera/depth/color/points (organized xyz + rgb, NaN invalid)
publish_aligned_depth: true   # (bool) publish /camera/aligned_depth_to_color/image_raw
# The colour lens: the raw colour image and the depth aligned to it are distorted and their
# camera_info carries D, as realsense-ros publishes a D435i's colour stream; zeros = a pinhole
# lens, as the paper's Gazebo camera (sec. 5).
color_distortion: [0.0, 0.0, 0.0, 0.0, 0.0]  # (5 floats, -, each [-2, 2]) plumb_bob k1 k2 p1 p2 k3

noise:                        # D435i stereo error model (depth_noise.DepthNoiseConfig), sec. 5 sensor
  rms_coeff: 0.005            # (float, 1/m, [0, 0.1]) depth noise sigma = rms_coeff * z^2: 2 cm (1 %) at 2 m
  dropout_prob: 0.005         # (float, -, [0, 1]) probability that a pixel has no depth at random
  hole_count: 2.0             # (float, -, [0, 100]) mean number of blob holes per frame (Poisson)
  hole_radius_px: 8.0         # (float, px, [0.5, 200]) mean radius of a blob hole, in stream pixels
  edge_threshold: 0.08        # (float, m, (0, 10]) depth step to a 4-neighbour that marks a discontinuity
  edge_dropout_prob: 0.6      # (float, -, [0, 1]) probability that a pixel on a discontinuity has no depth
  # Flying pixels, as real stereo edges give; 0 = none, as the paper's Gazebo camera (sec. 5).
  flying_pixel_prob: 0.0      # (float, -, [0, 1]) probability that a kept pixel on a discontinuity to a farther surface reads a depth between the two
  seed: -1                    # (int, -, >= -1) noise seed; -1 = the simulator's noise seed (sim/noise_seed)
