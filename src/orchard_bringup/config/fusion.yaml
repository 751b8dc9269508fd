# nodes/tree_fusion: per-tree fusion of PCP and YOLO, the fused detector and the section 8
# evaluation (orchard_bringup/fusion, FusionConfig; the defaults equal the dataclass, checked by
# test/unit/test_fusion_config.py). Format of each comment: (type, unit, range) meaning.
map_frame: map                     # (str) frame of /trees/map, /trees/fused and the association

association:                       # beyond the paper: which tree a detection belongs to
  gate: 0.6                        # (float, m, (0, 10]) map x-y distance from a detection to the nearest mapped tree;
                                   #   below half the tree spacing (1.5 m, sec. 4) so neighbours stay apart
  cluster_radius: 0.5              # (float, m, (0, 10]) without /trees/map: leader clustering radius of detections
  min_views: 2                     # (int, -, [1, 1000]) without a map: views a tree built from detections needs

fusion:                            # per-tree fusion (beyond the paper)
  sigma_floor_pcp: 0.05            # (float, m, (0, 10]) smallest per-view height sigma of PCP in the inverse-variance
                                   #   mean (measured in fusion.test, leafless: 5 +- 3 cm per tree)
  sigma_floor_yolo: 0.25           # (float, m, (0, 10]) the same for YOLO: the floor stands for the method's error,
                                   #   bias included, which its own scatter does not show (paper table 2: tiny
                                   #   28.2 +- 17.7 cm; fusion.test: +28 cm bias, 7 cm scatter)
  outlier_mad_k: 3.0               # (float, -, [0, 100]) per tree and method, views beyond k x max(1.4826 MAD, the
                                   #   method's sigma floor above; heights only) of the median are dropped (3 views or
                                   #   more); 0 keeps all. The floor keeps a tight group from cutting another whole
  yolo_height: paper               # (str, paper|depth) YOLO height of the tree: paper = /yolo/detections (box x
                                   #   map distance / fy, sec. 8.1), depth = /yolo/detections_depth (stem depth)

fused:                             # the fused detector of the paper's conclusion (sec. 9)
  gate_iou: 0.5                    # (float, -, [0, 1]) row overlap (1-D IoU) of a PCP cluster's projected box with a
                                   #   YOLO box holding its stem column, to keep it (fused_detector.py)
  min_confidence: 0.1              # (float, -, [0, 1]) YOLO score a gating box needs (orchard_yolo's conf_threshold)
  pair_max_dt: 0.1                 # (float, s, [0, 10]) PCP and YOLO frames this close in time are one frame
  crown_ratio: 0.5                 # (float, -, (0, 10]) crown width / height drawn for a cluster without a width

evaluation:                        # the paper's section 8 against /sim/ground_truth/frame
  min_visible: 0.5                 # (float, -, [0, 1]) visible_fraction of a "full tree", sec. 8.1 "a full tree
                                   #   visible in the input": YOLO with the colour FrameTruth's fully_in_view (not
                                   #   in_depth_range: RGB sees past 3 m); PCP/fused with the depth rule below
                                   #   (fusion/frame_eval.py)
  tp_gate: 0.5                     # (float, m, (0, 10]) cluster stem to true stem for "the cluster holds the tree"
  tp_min_height_ratio: 0.7         # (float, -, [0, 1]) cluster height within (1 - ratio) x true height: "the whole
                                   #   tree" (orchard_pcp/evaluate.py: 70 % of the rows)
  roi_half_angle_x_deg: 25.0       # (float, deg, (0, 89]) orchard_pcp's ROI (roi/half_angle_x_deg): full trees outside
                                   #   the PCP input are no FN (sec. 6 "ROI around the centre")
  roi_half_angle_y_deg: 29.0       # (float, deg, (0, 89]) orchard_pcp roi/half_angle_y_deg
                                   #   PCP/fused full tree (depth rule): the true tree's base, top, crown sides and
                                   #   near side, in the cloud's optical frame at its stamp, lie inside this frustum
  roi_z_min: 0.2                   # (float, m, [0, 50]) ... with the near side beyond this (orchard_pcp roi/z_min)
  roi_boundary_margin: 0.05        # (float, m, [0, 1]) ... at least this far from its planes (orchard_pcp
                                   #   checks/boundary_margin: a nearer point makes the cluster partial, sec. 6)
  depth_max: 3.0                   # (float, m, (0, 100]) ... and base and top (the tree axis) within the depth
                                   #   range, sec. 9 (FrameTruth's in_depth_range wants the crown's far side too)
  yolo_min_visible: 0.30           # (float, -, [0, 1]) YOLO truth boxes: orchard_sim's labelling rule LABEL_MIN_VISIBLE
  yolo_min_side: 0.02              # (float, -, [0, 1]) ... LABEL_MIN_SIDE, box side / image side
  min_seen: 2                      # (int, -, [1, 1000]) table 2: trees seen (full) in at least this many frames (sec. 8.1)

node:                              # nodes/tree_fusion's own (ROS plumbing)
  use_gate: true                   # (bool) only frames while /mission/recording is true count (false for bags)
  publish_rate: 1.0                # (float, Hz, (0, 50]) /trees/fused
  tf_timeout: 2.0                  # (float, s wall, [0, 10]) longest wait for the camera pose at a stamp while tf has
                                   #   not reached it (a busy CPU delays tf); none once tf is past it
  image_buffer: 15                 # (int, -, [1, 300]) latest colour images kept for example frames
  examples_max: 6                  # (int, -, [0, 100]) example frames written under OUTPUT/frames/
  example_interval: 5.0            # (float, s, [0, 3600]) at least this much (sim) time between two examples
  log_throttle: 5.0                # (float, s, (0, 3600]) repeat period of a problem's log line
  output: ""                       # (str) folder of perception.json and frames/ (launch arg `output`)
  source: live                     # (str, live|bag) written into perception.json
