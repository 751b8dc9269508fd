#!/usr/bin/env python3
"""`make bench`: seconds per training step of YOLOv3-tiny and YOLOv3 on this CPU, and the schedule
they imply.

The training loop's own step (orchard_yolo.train: forward in channels-last, the YOLOv3 loss,
backward, gradient clipping, Adam), batch `--batch` (the paper's 8 for YOLOv3, 16 for tiny), at
each `--sizes` input side, on random images with a few boxes each (the step's cost does not depend
on what the images show), bf16 autocast where the CPU has AMX / AVX512-BF16 (as `train` does),
fp32 elsewhere. Printed: the median of `--steps` timed steps after one warm-up, and the hours per
epoch and per `--epochs` epochs over `--images` training images (the default dataset: 1008).

Options: --models yolov3-tiny,yolov3  --sizes 416,320  --steps 2  --images 1008  --epochs 50
"""
import argparse
import math
import os
import sys
import time
import types

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))

import torch  # noqa: E402
from orchard_plumbing.cpu import detect_cpu  # noqa: E402

from orchard_yolo.loss import YoloLoss  # noqa: E402
from orchard_yolo.model import build_model  # noqa: E402
from orchard_yolo.train import BATCH_BY_MODEL, TrainConfig, _train_step, make_optimizer  # noqa: E402

THREADS = 2


def random_batch(batch, size, rng):
    imgs = torch.from_numpy(rng.random((batch, 3, size, size), dtype=np.float32))
    rows = []
    for k in range(batch):
        for _ in range(3):
            w, h = rng.uniform(0.1, 0.3), rng.uniform(0.3, 0.8)
            rows.append([k, 0, rng.uniform(w / 2, 1 - w / 2), rng.uniform(h / 2, 1 - h / 2), w, h])
    return imgs, torch.tensor(rows, dtype=torch.float32)


def time_steps(name, size, batch, steps, bf16):
    torch.manual_seed(0)
    model = build_model(name).train().to(memory_format=torch.channels_last)
    cfg = TrainConfig(model=name, batch_size=batch)
    run = types.SimpleNamespace(model=model, optimizer=make_optimizer(cfg, model), loss_fn=YoloLoss(model),
                                bf16=bf16)
    rng = np.random.default_rng(0)
    times = []
    for i in range(steps + 1):
        imgs, targets = random_batch(batch, size, rng)
        t0 = time.perf_counter()
        _train_step(run, cfg, imgs, targets, cfg.lr)
        if i:                     # the first step warms up oneDNN's kernels
            times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--models", default="yolov3-tiny,yolov3")
    p.add_argument("--sizes", default="416,320", help="input sides, comma separated (416,320)")
    p.add_argument("--steps", type=int, default=2, help="timed steps per model and size (2)")
    p.add_argument("--batch", type=int, default=0, help="batch (default: 8 for yolov3, 16 for tiny)")
    p.add_argument("--images", type=int, default=1008, help="training images per epoch (1008)")
    p.add_argument("--epochs", type=int, default=50, help="epochs of the schedule (50)")
    args = p.parse_args()
    torch.set_num_threads(THREADS)
    cpu = detect_cpu()
    bf16 = cpu.has_bf16
    print("[bench_train_step] %s, torch %s, %d threads, %s" % (cpu.describe(), torch.__version__, THREADS,
                                                              "bf16 autocast" if bf16 else "fp32"))
    print("  %-12s %5s %6s %10s %12s %14s" % ("model", "side", "batch", "s / step", "h / epoch",
                                              "h / %d epochs" % args.epochs))
    for name in args.models.split(","):
        batch = args.batch or BATCH_BY_MODEL[name]
        for size in (int(s) for s in args.sizes.split(",")):
            s = time_steps(name, size, batch, args.steps, bf16)
            per_epoch = math.ceil(args.images / batch) * s / 3600.0
            print("  %-12s %5d %6d %10.1f %12.2f %14.1f" % (name, size, batch, s, per_epoch, per_epoch * args.epochs),
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
