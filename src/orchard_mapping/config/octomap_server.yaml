# OctoMap mapping nodelet (orchard_mapping/OctomapServerNodelet, octomap_server_node), private
# namespace. Names and defaults are octomap_server's where it has the parameter; the paper mapped
# with octomap_server (sec. 4.2). Format of each comment: (type, unit, range) meaning.
frame_id: map                  # (str) fixed frame of the map; clouds are transformed into it by tf
resolution: 0.05               # (float, m, [0.001, 10]) voxel edge; octomap_server's default
sensor_model:
  max_range: 3.0               # (float, m, <= 0 = unlimited) rays clipped here: the D435i depth range the
                               #   paper used (sec. 9); octomap_server's default is -1 (unlimited)
  hit: 0.7                     # (float, -, (0.5, 1)) P(occupied | hit)
  miss: 0.4                    # (float, -, (0, 0.5)) P(occupied | ray passes)
  min: 0.12                    # (float, -, (0, 1)) clamping minimum
  max: 0.97                    # (float, -, (min, 1)) clamping maximum
pointcloud_min_z: -1.0e+30     # (float, m) points below this map z are not inserted (octomap_server: -inf)
pointcloud_max_z: 1.0e+30      # (float, m) points above this map z are not inserted (octomap_server: +inf)
occupancy_min_z: -1.0e+30      # (float, m) occupied voxels below this are not published / projected
occupancy_max_z: 1.0e+30       # (float, m) occupied voxels above this are not published / projected
filter_speckles: false         # (bool) drop occupied voxels without an occupied neighbour when publishing
latch: true                    # (bool) latched topics (octomap_server: true); a topic without subscribers is
                               #   built when its first subscriber connects, not at every publish_period
centers_at_resolution: true    # (bool) a pruned occupied leaf gives all its voxel centres on
                               #   octomap_point_cloud_centers (the paper's downsampled cloud, sec. 4.3);
                               #   false = one centre per leaf, as octomap_server
color_factor: 0.8              # (float, -, [0, 1]) hue range of the height colouring (octomap_server)
publish_period: 1.0            # (float, s of ROS time, >= 0) how often the map is published; 0 = after every
                               #   cloud (octomap_server's behaviour, costly for a large latched map)
tf_timeout: 0.2                # (float, s, [0, 10]) wait this long for the sensor pose at a cloud's stamp
queue_size: 5                  # (int, -, [1, 1000]) cloud subscriber queue
map_file: ""                   # (str) .bt or .ot map loaded at start ("" = start empty)
