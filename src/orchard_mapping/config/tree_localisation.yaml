# Tree and row localisation (tree_localisation_node, private namespace), paper sec. 4.3, and the
# waypoints that follow from it (fig. 5). Same defaults as orchard_mapping::LocalisationConfig,
# CollectionConfig and LanePassConfig. Re-read at every localisation.
# Format of each comment: (type, unit, range) meaning.
frame_id: map                  # (str) frame of the voxel centres and of every output
resolution: 0.05               # (float, m, > 0) voxel size of the map (the mapping nodelet's resolution)
update_period: 0.0             # (float, s, >= 0) also localise on new centres this often; 0 = on service calls only
ground_z: 0.0                  # (float, m) ground height in the map
ground_threshold: 0.6          # (float, m, (0, 10]) sec. 4.3 "ground points removed using a threshold": voxels
                               #   below ground_z + this (ground, vegetation up to 0.5 m, trunks) are not crown
cluster_tolerance: 0.2         # (float, m, (0, 10]) sec. 4.3 Euclidean clustering distance of the projected points
min_cluster_voxels: 30         # (int, -, [1, 1e9]) smaller clusters are noise
min_tree_height: 1.0           # (float, m, [0, 100]) lower clusters are not trees (young apple trees: 1.5-3 m)
min_tree_separation: 1.0       # (float, m, (0, 100]) crown tops closer than this are one tree; farther tops in
                               #   one cluster (touching crowns) split it. Below the tree spacing, above a crown radius
top_local_radius: 0.3          # (float, m, (0, 10]) a crown top is the highest column within this radius
centre_method: auto            # (str, bbox | top | stem | auto) tree centre: bbox = centre of the cluster's
                               #   bounding box (the paper's sec. 4.3); top = middle of the crown top; stem = the
                               #   mapped trunk; auto = stem where the trunk is mapped, else top
top_band: 0.1                  # (float, m, (0, 10]) columns reaching this close to the highest voxel form the top
top_radius: 1.0                # (float, m, (0, 10]) ... if this close to the highest column
stem_min_z: 0.05               # (float, m above ground_z) trunk band bottom
stem_max_z: 0.9                # (float, m above ground_z, > stem_min_z) trunk band top (first scaffolds 0.5-0.9 m)
stem_search_radius: 0.4        # (float, m, (0, 10]) trunk searched this close to the crown top
stem_min_height: 0.5           # (float, m, (0, 10]) vertical extent of voxels a trunk column must span: a trunk
                               #   seen from the side spans the band; from the scouting altitude (3 m range) the
                               #   band shows at most 0.4 m of branch bases
stem_base_max_z: 0.35          # (float, m above ground_z, (stem_min_z, stem_max_z]) ... and reach below this:
                               #   a trunk seen from the side does; from the scouting altitude nothing below
                               #   ~0.45 m is within the 3 m range
stem_radius: 0.1               # (float, m, (0, 1]) trunk voxels averaged in a disc this wide, moved to their
                               #   centroid until it settles (mean shift from the best column)
row_tolerance: 1.0             # (float, m, (0, 100]) sec. 4.3 rows are farther apart than trees: trees within
                               #   this distance across the row direction share a row
collection:                    # data-collection waypoints (fig. 5): one per tree, camera horizontal, facing it
  hfov: 87.0                   # (float, deg, (0, 180)) camera horizontal FoV (D435i depth 1280x720)
  vfov: 58.0                   # (float, deg, (0, 180)) camera vertical FoV
  max_range: 3.0               # (float, m, (0, 100]) depth range (sec. 9)
  range_margin: 0.2            # (float, m, [0, max_range)) keep the tree axis this far inside the range
  fov_margin: 2.0              # (float, deg, [0, 30]) keep the tree this far inside the FoV edges
  drone_radius: 0.3            # (float, m, [0, 10]) collision sphere (orchard_sim drone radius)
  clearance: 0.2               # (float, m, [0, 10]) extra distance from any crown
  min_altitude: 0.5            # (float, m, [0, 100]) lowest camera altitude
  altitude: 0.0                # (float, m, <= 100) camera altitude; <= 0 = half of each tree's height
  default_row_spacing: 4.0     # (float, m, (0, 100]) lane width assumed when there is a single row
  camera_mount_x: 0.1          # (float, m, [-1, 1]) camera_link ahead of base_link (orchard_sim camera.yaml
                               #   mount_x): the poses are the drone's, the FoV and range the camera's
  camera_mount_z: -0.05        # (float, m, [-1, 1]) camera_link above base_link (orchard_sim mount_z)
lane_pass:                     # lane pass: every lane flown facing each row from both sides (maps the trunks)
  altitude: 1.0                # (float, m, (0, 100]) above lane vegetation (<= 0.5 m) plus the drone radius
  extension: 1.5               # (float, m, [0, 100]) beyond the outermost trees: turns clear of the crowns
  default_row_spacing: 4.0     # (float, m, (0, 100]) lane width assumed when there is a single row
