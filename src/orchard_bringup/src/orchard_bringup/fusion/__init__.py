"""Per-tree fusion of the two perception methods, the fused detector and the per-frame evaluation
(the paper's section 8 and its conclusion). ROS-free: plain numbers, NumPy arrays
and 4x4 transforms in, dicts out; nodes/tree_fusion converts the messages.

| module | concern |
|---|---|
| records.py | Detection / DetectionFrame / TruthBox records the other modules share |
| config.py | FusionConfig: every parameter of config/fusion.yaml, validated |
| geometry.py | a detection into the map frame from the camera pose at its stamp; projection |
| association.py | detection -> nearest mapped tree within a gate; trees from the detections |
| tree_fusion.py | per-tree mean / std / views per method and the fused (inverse-variance) value |
| fused_detector.py | YOLO boxes gate which PCP clusters are trees (method "fused") |
| frame_eval.py | section 8 scoring per frame: PCP / fused clusters, YOLO boxes at 3 IoUs |
| height_table.py | the paper's table 2: per-tree mean vs truth, mean error and std (cm) |
| session.py | the state of a run: frames in, trees and perception.json out |
| perception_json.py | the perception.json document (contracts.md) and its atomic write |
| draw.py | example frames with boxes and heights |
| examples.py | which fused frames become example frames, and their PNGs |
| save.py | the ~save service: perception.json + examples, and its answer |
| throttled_log.py | one error line per problem and period; callbacks that log instead of dying |
| ros_conversions.py | orchard_msgs <-> the records above (message modules only, no rospy) |
"""
