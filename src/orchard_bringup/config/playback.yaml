# nodes/playback (private parameters, `rosparam load` by launch/playback.launch; launch args and
# command-line options override them). Format of each comment: (type, unit, range) meaning.
# One default per parameter: orchard_bringup.playback.config.PlaybackConfig has the same values
# (test_playback_config.py keeps them equal).
layout: auto                 # (str) auto | mission | realsense: auto = mission when /tf reaches map_frame
camera: camera               # (str) realsense-ros namespace of the colour and depth topics
topics:                      # bag topic names; "" = the realsense-ros name in `camera` (DESIGN.md).
  color: ""                  #   (str) colour image (raw; or this name + /compressed)
  color_info: ""             #   (str) colour camera_info
  depth: ""                  #   (str) depth image, 16UC1 mm (raw; or + /compressedDepth)
  depth_info: ""             #   (str) depth camera_info
  aligned_depth: ""          #   (str) depth aligned to colour (raw; or + /compressedDepth)
  points: ""                 #   (str) PointCloud2 (realsense-ros pointcloud filter)
use_tf: auto                 # (str) auto | true | false: auto = use the bag's tf when it links map_frame to
                             #   camera_frame; otherwise map -> camera_frame is fixed by the two keys below
camera_pitch: 0.0            # (float, deg, [-90, 90]) fixed camera pitch without tf, + = looking down (the
                             #   paper held the D435i horizontal between the rows, sec. 5)
camera_height: 1.2           # (float, m, [0, 100]) fixed camera height above the ground without tf
gravity: auto                # (str) auto | imu | pitch: without tf, the camera's pitch and roll from the bag's D435i
                             #   accelerometer (.../accel/sample, its first 2 s; auto: when it has one that reads
                             #   gravity, else camera_pitch; imu: refuse a bag without one), so heights are along
                             #   gravity however the camera was held (beyond the paper's horizontal camera, sec. 5)
pcp_input: auto              # (str) auto | cloud | depth | aligned: auto = the point cloud when the bag has one,
                             #   else the depth image + camera_info (orchard_pcp input:=depth), else the depth
                             #   aligned to colour + the colour camera_info (realsense-ros aligned-depth recordings)
mapping: auto                # (str) auto | true | false: OctoMap + tree localisation (sec. 4.2-4.3) from the
                             #   bag's clouds; auto = when it has a point cloud and tf
step: true                   # (bool) true: publish the bag message by message, waiting for each detector's
                             #   answer (deterministic, as fast as the detectors); false: rosbag play -r rate
frames: all                  # (str) all | answered: answered gives each detector only the frames its live run
                             #   answered (the /pcp/detections and /yolo/detections a mission bag records beside
                             #   them), so the replay averages the views the live run did, however busy either
                             #   machine was; step mode only
rate: 0.2                    # (float, -, [0.001, 100]) rosbag play rate when step is false (frames are
                             #   dropped, differently on each run, when the detectors fall behind)
settle: 0.05                 # (float, s wall, [0, 10]) pause before a frame when its detector was just given
                             #   other inputs (camera_info, aligned depth), so they arrive before the frame
state_settle: 0.2            # (float, s wall, [0, 10]) pause after a replayed /mission/recording switch or latched
                             #   topic (/trees/map): tree_fusion stamps the switch with its clock on arrival and YOLO
                             #   matches boxes to /trees/map, so they must arrive before the next frame (the same
                             #   frames count, with the same map, as live)
reorder_window: 0.5          # (float, s of bag time, [0, 60]) step mode plays messages sorted by header stamp,
                             #   a frame after its camera_info / aligned depth, within this window (a recorder
                             #   writes them in arrival order)
answer_timeout: 60.0         # (float, s wall, [0.1, 3600]) longest wait for a detector's answer to one frame
max_missed_answers: 3        # (int, -, >= 1) frames in a row without answer before playback stops waiting for
                             #   that detector (logged as an error; the run is then marked not deterministic)
startup_timeout: 120.0       # (float, s wall, [1, 3600]) wait for the detectors (and mapper) to subscribe
save_timeout: 30.0           # (float, s wall, [0.1, 3600]) wait for /tree_fusion/save and localise_trees
map_frame: map               # (str) fixed frame (REP-105)
camera_frame: camera_link    # (str) camera body frame of realsense-ros; the fixed pose is map -> this
mapping_points: /playback/mapping/points   # (str) topic the mapper reads the bag's clouds from (a topic of its
                             #   own, so that the perception pass does not insert them again)
verify: true                 # (bool) read every message once before playing: a truncated bag fails up front
report: true                 # (bool) call orchard_bringup.report.write_report(output) at the end
season: leafy                # (str, leafy|leafless) trees in the bag: orchard_pcp config/pcp_SEASON.yaml (perception.launch)
pcp_overlay: ""              # (str) orchard_pcp parameter overlay in place of the season's ("" = the season's); close
                             #   recordings of trunks: orchard_pcp config/pcp_trunks.yaml
pcp_trunk_views: false       # (bool) PCP also publishes the stems it measures alone (a trunk diameter, no height):
                             #   trunk diameters from views where no tree is whole
yolo_model: ""               # (str) "" = perception.launch's default (yolov3-tiny) | yolov3-tiny | yolov3
yolo_weights: ""             # (str) "" = orchard_yolo's weights for yolo_model
