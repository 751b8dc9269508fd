"""ROS-free core of ``playback.launch``: rosbag inspection, layout detection, the fixed camera pose
used when a bag has no /tf, image decompression and the deterministic frame-by-frame stepping.

| module | concern |
|---|---|
| cli.py | the command line, and the options to a checked plan |
| bag_inspection.py, layout.py | what the bag holds; what to play from it (PlaybackPlan) |
| config.py, errors.py | PlaybackConfig (config/playback.yaml); PlaybackError |
| stepping.py, step_pass.py | the schedule of publishing and waiting; one pass carried out on a port |
| answers.py | which frame each detector owes an answer to, and the answers |
| readiness.py | the connections still missing before the first message |
| camera_pose.py, static_tf.py | the fixed camera pose without tf; the merged /tf_static |
| decompress.py | compressed images to raw ones |
| live_answers.py | the frames a mission's live detectors answered (frames:=answered) |
| perception_args.py, children.py | the launches playback starts, and their processes |
| rate_mode.py | ``rosbag play`` at a rate (not deterministic) |
| frame_log.py, results.py | every answer; playback.json, the fusion's save and the report, exit status |

ros_io/ is the ROS side (publishers, subscribers, service calls); nodes/playback is the thin shell
that parses the options and wires them.
"""
