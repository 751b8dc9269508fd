# Training of YOLOv3 / YOLOv3-tiny (`rosrun orchard_yolo train`), orchard_yolo.train.TrainConfig.
# Defaults are the paper's (section 8.1: PyTorch-YOLOv3, batch 8 / 16, learning rate 1e-4 from the
# COCO-pretrained Darknet weights, 1000 epochs, 416x416 images from section 5). A unit test keeps this
# file equal to the dataclass; command-line options override single keys.
model: yolov3-tiny          # (str) yolov3-tiny | yolov3 | path of a Darknet cfg (sec. 7)
data: ""                    # (str) dataset folder of `rosrun orchard_sim make_dataset --out DIR`, a .data or list file
out: runs/train             # (str) output folder: last.pt, best.pt, history.json, curves.png
epochs: 1000                # (int, >= 1) the paper's 1000 (sec. 8.1)
batch_size: 0               # (int, >= 0) 0 = the paper's: 16 for yolov3-tiny, 8 for yolov3 (sec. 8.1)
lr: 0.0001                  # (float, (0, 1)) the paper's learning rate (sec. 8.1, from COCO weights)
lr_schedule: constant       # (str) constant (the paper) | cosine (decays to lr_final_ratio * lr)
lr_final_ratio: 0.05        # (float, (0, 1]) end of the cosine schedule
warmup_epochs: 0.0          # (float, epochs, >= 0) linear warm-up (Darknet's burn_in)
optimizer: adam             # (str) adam (PyTorch-YOLOv3's) | adamw | sgd (momentum 0.9, Nesterov)
weight_decay: 0.0005        # (float, >= 0) Darknet's decay, on convolution weights only
img_size: 416               # (int, px, multiple of 32) network input (sec. 5: 416x416)
pretrained: ""              # (str) Darknet .weights (COCO, 80 classes: the heads are re-initialised) or a .pt
pretrained_classes: 80      # (int) class count of the pretrained Darknet weights
seed: 0                     # (int) batch order and augmentation draws
threads: 2                  # (int) torch CPU threads
workers: 0                  # (int) DataLoader processes (0 = in the training process)
val_conf_threshold: 0.01    # (float, [0, 1)) lowest score ranked for the validation AP
val_every: 1                # (int, epochs) validation mAP after every this many epochs (sec. 8.1: every epoch)
checkpoint_minutes: 10.0    # (float, min, 0 = off) also save last.pt inside an epoch this often
max_batches: 0              # (int) stop each epoch after N batches (0 = all; smoke tests)
limit_train: 0              # (int) use only the first N training images (0 = all)
limit_val: 0                # (int) use only the first N validation images (0 = all)
grad_clip: 10.0             # (float) max gradient norm
precision: auto             # (str) fp32 | bf16 (autocast) | auto = bf16 where the CPU has AMX / AVX512-BF16
progress: true              # (bool) progress bar per epoch
augment:                    # training augmentation (PyTorch-YOLOv3 / Darknet style); 0 switches one off
  flip_lr: 0.5              # (float, probability) horizontal flip
  hsv_h: 0.015              # (float, fraction of the hue circle) hue jitter
  hsv_s: 0.5                # (float) saturation gain jitter
  hsv_v: 0.4                # (float) value (exposure) gain jitter
  scale: 0.25               # (float) random scale in [1 - scale, 1 + scale]
  translate: 0.1            # (float, fraction of the side) random shift
  min_box_keep: 0.25        # (float, [0, 1]) a box clipped to less of its area than this is dropped
