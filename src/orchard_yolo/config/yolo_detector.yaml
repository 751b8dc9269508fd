# Node yolo_detector (private parameters, `rosparam load` by launch/yolo_detector.launch) and the
# detector settings that `evaluate`, `export` and the bench read too (block `detector`).
# One default per parameter: unit tests keep the blocks equal to orchard_yolo's dataclasses
# (detect.DetectorConfig, height.HeightConfig) and the node reads its other keys with these values.
model: yolov3-tiny          # (str) yolov3-tiny | yolov3: the network (sec. 7) and the published method name
weights: ""                 # (str) .pt checkpoint, Darknet .weights or .onnx; "" = the package's
                            #   weights/<model>_orchard.pt (trained on the simulator's orchard, README)
runtime: auto               # (str) auto (onnxruntime-int8 where this CPU runs it exactly and clearly faster: x86 VNNI / AMX,
                            #   ARM dot product; else onnxruntime; the choice and why in the log) | onnxruntime (fp32,
                            #   batch norm folded) | onnxruntime-int8 | torch
int8_model: ""              # (str) int8 .onnx (`rosrun orchard_yolo export --int8`); "" = quantized at start-up from the
                            #   int8 calibration beside the weights (NAME.int8.json), when there is one
threads: 2                  # (int, >= 1) CPU threads of the runtime
maxpool_padding: darknet    # (str) darknet | zeros: yolov3-tiny's stride-1 maxpool edge; zeros for a model trained
                            #   with PyTorch-YOLOv3 (with detector/resize_mode: pytorchyolo), README
map_frame: map              # (str) frame of /trees/map when its header has none (REP-105)
use_depth: true             # (bool) subscribe to the aligned depth (stem-depth height; distance without a map)
depth_max_age: 0.1          # (float, s) max stamp difference between a colour image and the depth used with it
depth_buffer: 10            # (int, >= 1) latest aligned depth images kept; each colour image takes the one of its
                            #   stamp (the detector lags ~0.2 s behind, "the latest" would be a later frame's)
depth_wait: 0.3             # (float, s of wall time, >= 0) wait this long for the aligned depth of the image's stamp
image_queue: 3              # (int, >= 1) colour images queued while the detector works: a burst of frames under
                            #   load is answered, not dropped (1 = always the newest, lowest latency)
tf_timeout: 2.0             # (float, s of wall time) longest wait for the camera <- map transform at the image
                            #   stamp while tf has not yet reached that stamp (an image may come before its tf on a
                            #   busy machine: a missed one changes the height); no wait once tf is past it
min_image_side: 32          # (int, px) smaller colour images are ignored with a warning
publish_annotated: true     # (bool) publish yolo/image_annotated (boxes + heights, the paper's figure 9)
log_throttle: 5.0           # (float, s) repeat period of a problem's log after its first, unthrottled, report
model_retry: 30.0           # (float, s) retry loading a model that failed to load this often
gate_topic: ""              # (str) orchard_msgs/RecordingGate topic: frames it closes are skipped (the mission's
                            #   /mission/recording, set by perception.launch live); "" or no switch heard = every frame
gate_wait: 0.3              # (float, s of wall time) wait for a gate switch that may still be on its way

detector:                   # orchard_yolo.detect.DetectorConfig
  img_size: 416             # (int, px, multiple of 32) network input side (sec. 5: images resized to 416x416)
  conf_threshold: 0.1       # (float, [0, 1]) score = objectness x class score kept as a detection; the
                            #   best-F1 score of the shipped weights on the validation split (0.096 at IoU 0.5,
                            #   README). PyTorch-YOLOv3's detect (sec. 8.1) uses 0.5, at which the shipped
                            #   model (12 epochs from scratch, objectness trained toward the IoU) finds 14 %.
  nms_threshold: 0.4        # (float, (0, 1]) IoU above which a lower-scored overlapping box is dropped
  max_detections: 100       # (int, >= 1) per image, after NMS
  resize_mode: stretch      # (str) stretch: resize to 416x416 as the dataset does (sec. 5) | letterbox |
                            #   pytorchyolo (black borders to a square, nearest: PyTorch-YOLOv3's detect_image)

height:                     # orchard_yolo.height.HeightConfig (sec. 8.1: height from the box and the distance)
  stem_x_min: 0.4           # (float, [0, 1]) stem region: fraction of the box width from its left edge ...
  stem_x_max: 0.6           #   ... to here
  stem_y_min: 0.6           # (float, [0, 1]) stem region: fraction of the box height from its top edge ...
  stem_y_max: 0.95          #   ... to here (the trunk below the crown, above the ground line)
  min_depth_pixels: 10      # (int, >= 1) valid depth pixels needed in the stem region
  depth_min: 0.1            # (float, m) nearer depth is invalid (D435i minimum range)
  depth_max: 10.0           # (float, m) farther depth is invalid
  require_full_box: true    # (bool) NaN height (width) for a box touching the top / bottom (left / right) border
  border_px: 2.0            # (float, px) distance to the border that counts as touching
  map_match_margin: 0.1     # (float, fraction of the box width) a mapped stem may project this far outside the box
  map_match_depth_band: 1.0 # (float, m, >= 0) only stems this close to the nearest one in the box column match:
                            #   the visible row (rows behind, seen through the lane, project into the same column)
  map_match_required: true  # (bool) with a map, a box no mapped stem projects into gets no height or width (a crown
                            #   cut by the image side, its stem out of view; its depth is the crown's near side)
  depth_map_agreement: 0.5  # (float, m, >= 0) a stem depth farther than this from the matched mapped stem's is not
                            #   the tree's (a row behind seen through a gap: the near row's crowns): depth height
                            #   NaN; 0: no check
  above_gap: 0.1            # (float, fraction of the box height, >= 0) gap between the box top and the band above it
  above_band: 0.15          # (float, fraction of the box height, >= 0) band above the box whose depth tells whether the
                            #   tree goes on there (a trunk seen close, boxed below the image top): then no height,
                            #   as for a box cut by the border (sec. 8.1 measured trees seen whole); 0: no check
  above_agreement: 0.3      # (float, m, > 0) band depth this close to the stem's is the same tree
  above_fraction: 0.3       # (float, (0, 1]) share of the band's valid depth pixels at the stem's depth: it goes on
