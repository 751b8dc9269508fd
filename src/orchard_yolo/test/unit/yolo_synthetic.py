"""A tiny YOLO-format dataset of synthetic "trees" (bright trunk + crown on a plain background),
written in the make_dataset layout (images/ labels/ SPLIT.txt), for fast tests."""
import os

import cv2
import numpy as np


def make_dataset(root, n_train=8, n_valid=4, n_test=4, size=64, seed=0):
    rng = np.random.default_rng(seed)
    for split, n in (("train", n_train), ("valid", n_valid), ("test", n_test)):
        os.makedirs(os.path.join(root, "images", split), exist_ok=True)
        os.makedirs(os.path.join(root, "labels", split), exist_ok=True)
        paths = []
        for i in range(n):
            img = np.full((size, size, 3), (90, 140, 200), dtype=np.uint8)   # sky-ish background (BGR)
            img[size * 2 // 3:] = (60, 110, 80)                               # ground
            lines = []
            for _ in range(int(rng.integers(1, 3))):
                w = int(rng.integers(size // 6, size // 3))
                h = int(rng.integers(size // 3, size * 3 // 4))
                x = int(rng.integers(0, size - w))
                y = int(rng.integers(0, size - h))
                cv2.rectangle(img, (x + w // 2 - 1, y + h // 2), (x + w // 2 + 1, y + h - 1), (30, 60, 90), -1)
                cv2.ellipse(img, (x + w // 2, y + h // 3), (w // 2, h // 3), 0, 0, 360, (40, 200, 40), -1)
                lines.append("0 %.6f %.6f %.6f %.6f\n" % ((x + w / 2) / size, (y + h / 2) / size, w / size, h / size))
            p = os.path.join(root, "images", split, "%s_%03d.png" % (split, i))
            cv2.imwrite(p, img)
            with open(os.path.join(root, "labels", split, "%s_%03d.txt" % (split, i)), "w") as f:
                f.writelines(lines)
            paths.append(p)
        with open(os.path.join(root, split + ".txt"), "w") as f:
            f.write("".join(p + "\n" for p in paths))
    return root


def confident_tiny(seed=0):
    """A random yolov3-tiny in eval mode with varied batch norm and confident objectness (boxes to
    compare between runtimes)."""
    import torch
    from orchard_yolo.model import build_model
    torch.manual_seed(seed)
    m = build_model("yolov3-tiny")
    with torch.no_grad():
        for mod in m.modules():
            if isinstance(mod, torch.nn.BatchNorm2d):
                mod.running_mean.uniform_(-0.3, 0.3)
                mod.running_var.uniform_(0.5, 2.0)
                mod.weight.uniform_(0.5, 1.5)
        m.module_list[15].conv.bias.view(3, 6)[:, 4] = 2.0
        m.module_list[22].conv.bias.view(3, 6)[:, 4] = 2.0
    return m.eval()
