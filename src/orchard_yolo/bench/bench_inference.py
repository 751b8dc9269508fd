#!/usr/bin/env python3
"""`make bench`: ms per 416x416 image and FPS of YOLOv3-tiny and YOLOv3 on each CPU runtime.

Batch 1, 2 threads, measured side by side in one run. Baseline: a plain PyTorch eval-mode forward
of the same network (batch norm not folded, fp32). Runtimes: PyTorch with batch norm folded,
ONNX Runtime fp32 (folded; the default path of detect / the node / evaluate), ONNX Runtime int8
(static quantization, QDQ, 7-bit weights: the same integers on every CPU; and 8-bit, exact only with
VNNI / AMX / on ARM; calibrated on training images when a dataset is found, else on synthetic
images, which changes only their accuracy, not their speed), and the runtime that `auto` picks for
this CPU (named with the CPU's features). Target: the default path at least 2x the baseline.

Options: --models yolov3-tiny,yolov3  --runs N  --data DIR (calibration images)  --no-int8
"""
import argparse
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))

import torch  # noqa: E402

from orchard_yolo.detect import DetectorConfig, detect  # noqa: E402
from orchard_yolo.cpu_features import choose_runtime, detect_cpu  # noqa: E402
from orchard_yolo.export import OnnxRunner, export_onnx, fold_batchnorm, quantize_int8  # noqa: E402
from orchard_yolo.model import build_model, load_model  # noqa: E402
from orchard_yolo.darknet_cfg import default_weights  # noqa: E402

THREADS = 2
SIZE = DetectorConfig.img_size


def timed(fn, runs, warmup=2):
    for _ in range(warmup):
        fn()
    t = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return 1000.0 * float(np.median(t))


def calibration(data, n):
    if data and os.path.exists(os.path.join(data, "train.txt")):
        from orchard_yolo.data import YoloDataset
        ds = YoloDataset(data, "train", SIZE)
        idx = np.linspace(0, len(ds) - 1, min(n, len(ds))).astype(int)
        return [ds[i][0][None] for i in idx], "%d training images of %s" % (len(idx), data)
    rng = np.random.default_rng(0)
    return [rng.random((1, 3, SIZE, SIZE), dtype=np.float32) for _ in range(n)], "%d synthetic images" % n


def bench_model(name, runs, data, int8, tmp):
    weights = default_weights(name)
    model = load_model(name, weights) if weights else build_model(name).eval()
    x = torch.rand(1, 3, SIZE, SIZE)
    xn = x.numpy()
    rows = []
    with torch.inference_mode():
        base = timed(lambda: model(x), runs)
        rows.append(("pytorch eval forward (baseline)", base))
        folded = fold_batchnorm(model)
        rows.append(("pytorch, batch norm folded", timed(lambda: folded(x), runs)))
    onnx_path = os.path.join(tmp, name + ".onnx")
    export_onnx(model, onnx_path, SIZE)
    ort = OnnxRunner(onnx_path, threads=THREADS)
    rows.append(("onnxruntime fp32 (default path)", timed(lambda: ort.predict(xn), runs)))
    img = (np.random.default_rng(1).random((720, 1280, 3)) * 255).astype(np.uint8)
    cfg = DetectorConfig()
    rows.append(("  detect() 1280x720 on the default path", timed(lambda: detect(ort, img, cfg), runs)))
    note = ""
    if int8:
        calib, note = calibration(data, 16 if name == "yolov3" else 32)
        for bits in (7, 8):
            q_path = os.path.join(tmp, "%s.int8_%d.onnx" % (name, bits))
            t0 = time.time()
            quantize_int8(onnx_path, q_path, calib, weight_bits=bits)
            note += ", %d-bit quantized in %.0f s" % (bits, time.time() - t0)
            q = OnnxRunner(q_path, threads=THREADS)
            rows.append(("onnxruntime int8, %d-bit weights%s" % (bits, "" if bits == 7 else " (needs VNNI)"),
                         timed(lambda: q.predict(xn), runs)))
    print("\n%s (%s weights, %d parameters), 416x416, batch 1, %d threads" % (
        name, "shipped" if weights else "random", model.summary()["parameters"], THREADS))
    print("  %-42s %9s %7s %9s" % ("runtime", "ms/image", "FPS", "vs base"))
    for label, ms in rows:
        print("  %-42s %9.1f %7.1f %8.2fx" % (label, ms, 1000.0 / ms, base / ms))
    default = rows[2][1]
    print("  default path speed-up %.2fx (target 2x: %s)%s" % (
        base / default, "met" if base / default >= 2 else "NOT met", ("; int8: " + note) if note else ""))
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--models", default="yolov3-tiny,yolov3")
    p.add_argument("--runs", type=int, default=0, help="timed runs per runtime (default 20 tiny, 5 yolov3)")
    p.add_argument("--data", default=os.environ.get("ORCHARD_YOLO_DATA", "/tmp/orchard_dataset"),
                   help="dataset for int8 calibration (default $ORCHARD_YOLO_DATA or /tmp/orchard_dataset)")
    p.add_argument("--no-int8", action="store_true")
    args = p.parse_args()
    torch.set_num_threads(THREADS)
    cpu = detect_cpu()
    print("[bench_inference] %s, torch %s, %d threads" % (cpu.describe(), torch.__version__, THREADS))
    print("[bench_inference] runtime auto picks here: %s (%s)" % choose_runtime(cpu, 7))
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.models.split(","):
            runs = args.runs or (20 if name == "yolov3-tiny" else 5)
            bench_model(name, runs, args.data, not args.no_int8, tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
