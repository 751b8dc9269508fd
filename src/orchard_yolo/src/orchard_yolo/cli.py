"""Command lines of ``rosrun orchard_yolo train | evaluate | export | info`` (ROS-free).

Defaults come from one place each: TrainConfig (config/train.yaml mirrors it), DetectorConfig
(the detector block of config/yolo_detector.yaml mirrors it). An option left out keeps that default; ``--config FILE``
overlays a YAML file of the same keys first.
"""
import argparse
import json
import os
import sys
import tempfile
from dataclasses import fields

from orchard_plumbing import atomic_io
from orchard_plumbing.yaml_file import read_yaml

from .darknet_cfg import MODEL_NAMES, PACKAGE_DIR

CONFIG_DIR = os.path.join(PACKAGE_DIR, "config")


def _load_yaml(path):
    """The mapping of a config YAML; YamlFileError (a ValueError naming the file) when it is not one."""
    return read_yaml(path)


def _add_dataclass_args(parser, cls, skip=(), prefix=""):
    for f in fields(cls):
        if f.name in skip or f.type not in (int, float, str, bool, "int", "float", "str", "bool"):
            continue
        opt = "--" + prefix + f.name.replace("_", "-")
        t = f.type if isinstance(f.type, type) else {"int": int, "float": float, "str": str, "bool": bool}[f.type]
        if t is bool:
            parser.add_argument(opt, dest=prefix.replace("-", "_") + f.name, type=_bool, default=None,
                                metavar="true|false", help="(default %s)" % f.default)
        else:
            parser.add_argument(opt, dest=prefix.replace("-", "_") + f.name, type=t, default=None,
                                help="(default %s)" % (f.default,))


def _bool(text):
    if text.lower() in ("1", "true", "yes", "on"):
        return True
    if text.lower() in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError("expected true or false, got %r" % text)


def _overlay(obj, values, prefix=""):
    for f in fields(obj):
        v = values.get(prefix + f.name)
        if v is not None:
            setattr(obj, f.name, v)
    return obj


# --- train ---------------------------------------------------------------------------------------
def train_main(argv=None):
    from .data import Augment
    from .train import TrainConfig, TrainConfigError, train
    p = argparse.ArgumentParser(
        prog="train", description="Train YOLOv3 / YOLOv3-tiny on a make_dataset folder (paper section 8.1). "
        "Writes OUT/last.pt (resumable state), OUT/best.pt (best validation mAP@0.5), history.json, curves.png.")
    p.add_argument("--config", help="YAML of TrainConfig keys (default: config/train.yaml)")
    p.add_argument("--resume", action="store_true", help="go on from OUT/last.pt (same run, more epochs allowed)")
    _add_dataclass_args(p, TrainConfig)
    _add_dataclass_args(p, Augment, prefix="aug-")
    args = p.parse_args(argv)
    try:
        cfg = TrainConfig.from_dict(_load_yaml(args.config or os.path.join(CONFIG_DIR, "train.yaml")))
        _overlay(cfg, vars(args))
        _overlay(cfg.augment, vars(args), prefix="aug_")
        cfg.validate()
        history = train(cfg, resume=args.resume)
    except (TrainConfigError, ValueError, OSError) as exc:
        print("train: error: %s" % exc, file=sys.stderr)
        return 2
    if history:
        best = max((h for h in history if h.get("val_map50") is not None), key=lambda h: h["val_map50"],
                   default=None)
        if best:
            print("train: best validation mAP@0.5 %.4f at epoch %d -> %s"
                  % (best["val_map50"], best["epoch"], os.path.join(cfg.out, "best.pt")))
    return 0


# --- evaluate ------------------------------------------------------------------------------------
def _runner_args(p):
    p.add_argument("--model", default=None, help="model name (%s) or cfg path; default: the cfg stored in "
                   "the checkpoint" % " | ".join(MODEL_NAMES))
    p.add_argument("--weights", required=True, help=".pt checkpoint, Darknet .weights or exported .onnx")
    p.add_argument("--runtime", default="auto", help="auto (default: the fastest exact runtime for this CPU, "
                   "named in the output) | onnxruntime (fp32) | onnxruntime-int8 | torch")
    p.add_argument("--int8", default=None, help="int8 .onnx for onnxruntime-int8 (orchard_yolo export --int8; "
                   "default: quantized at start-up from NAME.int8.json beside the weights)")
    p.add_argument("--threads", type=int, default=2, help="CPU threads (2)")
    p.add_argument("--maxpool-padding", default="darknet", choices=("darknet", "zeros"),
                   help="stride-1 maxpool edge: darknet (default) | zeros (a model trained with PyTorch-YOLOv3)")


def evaluate_main(argv=None):
    from .detect import DetectorConfig, DetectorConfigError
    from .evaluate import evaluate_runner, format_table, report_entry
    from .export import make_runner
    p = argparse.ArgumentParser(prog="evaluate", description="Precision, recall and AP at IoU 0.25 / 0.50 / "
                                "0.75 and FPS on a dataset split, in the paper's table 1 layout (section 8).")
    _runner_args(p)
    p.add_argument("--data", required=True, help="make_dataset folder, .data file or image list")
    p.add_argument("--split", default="test", help="test (default) | valid | train")
    p.add_argument("--config", help="YAML with DetectorConfig keys (default: config/yolo_detector.yaml, block detector)")
    _add_dataclass_args(p, DetectorConfig)
    p.add_argument("--limit", type=int, default=None, help="only the first N images")
    p.add_argument("--json", default=None, help="write the results as JSON here")
    p.add_argument("--profile", default=None, help="write the split's score profile here (shipped beside the "
                   "weights as NAME.scores.json: the report compares a run's detections with it)")
    p.add_argument("--name", default=None, help="method name in the table (default: the model name)")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    try:
        det_cfg = detector_config_from_yaml(args.config)
        _overlay(det_cfg, vars(args)).validate()
        runner, model = make_runner(args.weights, args.model, args.runtime, args.threads, det_cfg.img_size,
                                    args.int8, maxpool_padding=args.maxpool_padding)
        runner.threads = args.threads
        runtime = runner.runtime
        print("evaluate: runtime %s (%s) on %s" % (runtime, runner.runtime_reason, runner.cpu.describe()))
        if runner.runtime_warning:
            print("evaluate: warning: %s" % runner.runtime_warning, file=sys.stderr)
        summary = model.summary() if model is not None else _onnx_summary(args)
        res = evaluate_runner(runner, args.data, args.split, det_cfg, args.limit, progress=not args.quiet)
    except (DetectorConfigError, ValueError, OSError) as exc:
        print("evaluate: error: %s" % exc, file=sys.stderr)
        return 2
    name = args.name or summary.get("name") or "model"
    print(format_table([(name, res, summary)]))
    print("\n%d images, %.1f ms per image (%s, %d threads, batch 1, %s); conf %.2f, NMS %.2f; best-F1 score "
          "threshold at IoU 0.5: %s" % (res["images"], res["ms_per_image"], runtime, args.threads, res["machine"],
                                        res["conf_threshold"], res["nms_threshold"],
                                        "-" if res["best_f1_conf_threshold_iou50"] is None else
                                        "%.3f (F1 %.3f)" % (res["best_f1_conf_threshold_iou50"], res["best_f1_iou50"])))
    if args.json:
        out = dict(method=name, runtime=runtime, summary=summary, results=res,
                   report=report_entry(res, summary, runtime), weights=os.path.abspath(args.weights),
                   data=os.path.abspath(args.data))
        atomic_io.write_json(args.json, out, allow_nan=True)
        print("evaluate: wrote %s" % args.json)
    if args.profile:
        profile = dict(res["score_profile"], split=args.split, data=os.path.basename(os.path.abspath(args.data)),
                       weights=os.path.basename(args.weights), runtime=runtime)
        atomic_io.write_json(args.profile, profile)
        print("evaluate: wrote %s" % args.profile)
    return 0


def _onnx_summary(args):
    """Layer / parameter counts when only an .onnx file is given (needs --model)."""
    if args.model:
        from .model import build_model
        return build_model(args.model).summary()
    return dict(name=os.path.basename(args.weights), layers=0, parameters=0)


def detector_config_from_yaml(path=None):
    """DetectorConfig from the ``detector:`` block of a YAML (default config/yolo_detector.yaml)."""
    from .detect import DetectorConfig
    values = _load_yaml(path or os.path.join(CONFIG_DIR, "yolo_detector.yaml"))
    return DetectorConfig.from_dict(values.get("detector", values))


# --- export --------------------------------------------------------------------------------------
def export_main(argv=None):
    from .checkpoint import save_model
    from .darknet_weights import write_darknet_weights
    from .export import INT8_WEIGHT_BITS, export_onnx, int8_calibration_path
    from .model import load_model
    p = argparse.ArgumentParser(prog="export", description="Convert weights: ONNX (batch norm folded), int8 "
                                "ONNX (static quantization), int8 calibration, Darknet .weights, compact fp16 / "
                                "int8 checkpoint.")
    p.add_argument("--model", default=None, help="model name or cfg (default: the checkpoint's)")
    p.add_argument("--weights", required=True, help=".pt checkpoint or Darknet .weights")
    p.add_argument("--onnx", help="write the fp32 ONNX model here")
    p.add_argument("--int8", help="write the int8 ONNX model here (ranges from --data, --calibration, or "
                   "NAME.int8.json beside the weights)")
    p.add_argument("--int8-bits", type=int, default=INT8_WEIGHT_BITS, choices=(7, 8),
                   help="int8 weight bits: 7 (default) computes the same integers on every CPU; 8 is exact "
                   "only with VNNI, AMX or on ARM (it loses boxes on x86 CPUs without VNNI)")
    p.add_argument("--write-calibration", metavar="OUT.json",
                   help="write the activations' ranges over --data here (an int8 calibration: the node and "
                   "evaluate quantize from NAME.int8.json beside the weights at start-up)")
    p.add_argument("--calibration", metavar="FILE.json", help="int8 calibration to quantize --int8 from")
    p.add_argument("--data", action="append", help="dataset folder, .data file or image list whose training "
                   "images calibrate int8; repeat it to calibrate over several worlds and seasons")
    p.add_argument("--calibration-images", type=int, default=64,
                   help="calibration images, spread evenly over the --data sets (64)")
    p.add_argument("--darknet", help="write a Darknet .weights file here")
    p.add_argument("--compact", help="write a compact orchard_yolo checkpoint here (see --dtype)")
    p.add_argument("--dtype", default="fp16", help="fp16 (default) | int8 | fp32, for --compact")
    p.add_argument("--meta", help="JSON file merged into the compact checkpoint's meta (provenance)")
    p.add_argument("--img-size", type=int, default=None, help="ONNX input size (default: yolo_detector.yaml detector/img_size)")
    p.add_argument("--maxpool-padding", default="darknet", choices=("darknet", "zeros"),
                   help="stride-1 maxpool edge of the ONNX models: darknet (default) | zeros (a PyTorch-YOLOv3 model)")
    args = p.parse_args(argv)
    try:
        for target in (args.onnx, args.int8, args.write_calibration, args.darknet, args.compact):
            if target:   # a device, FIFO, folder or link is refused before any model is loaded
                atomic_io.check_target(target)
        if args.write_calibration and not args.data:
            raise ValueError("--write-calibration needs --data DIR (training images for calibration)")
        model = load_model(args.model, args.weights, maxpool_padding=args.maxpool_padding)
        img = args.img_size or detector_config_from_yaml().img_size
        if args.onnx or args.int8 or args.write_calibration:
            with tempfile.TemporaryDirectory(prefix="orchard_yolo_export_") as tmp:
                fp32 = args.onnx or os.path.join(tmp, "fp32.onnx")
                export_onnx(model, fp32, img)
                if args.onnx:
                    print("export: %s (fp32, batch norm folded, %dx%d)" % (fp32, img, img))
                _export_int8(args, fp32, img, int8_calibration_path(args.weights))
        if args.darknet:
            write_darknet_weights(model, args.darknet)
            print("export: %s (Darknet .weights, header 0.2.0)" % args.darknet)
        if args.compact:
            meta = {}
            if args.meta:
                with open(args.meta) as f:
                    meta = json.load(f)
            save_model(args.compact, model, dtype=args.dtype, meta=meta)
            print("export: %s (%s, %.1f MB)" % (args.compact, args.dtype, os.path.getsize(args.compact) / 1e6))
    except (ValueError, OSError) as exc:
        print("export: error: %s" % exc, file=sys.stderr)
        return 2
    return 0


def _export_int8(args, fp32, img, beside):
    """export's --write-calibration and --int8 on an exported fp32 model."""
    from .export import quantize_int8, write_int8_calibration
    calib = calibration_batches(args.data, args.calibration_images, img) if args.data else None
    if args.write_calibration:
        write_int8_calibration(fp32, args.write_calibration, calib, args.weights, source=", ".join(os.path.basename(os.path.normpath(d)) for d in args.data))
        print("export: %s (int8 calibration: the activations' ranges over %d images of %s)"
              % (args.write_calibration, len(calib), ", ".join(args.data)))
    if not args.int8:
        return
    ranges_file = None
    if calib is None:
        ranges_file = args.calibration or (beside if os.path.isfile(beside) else None)
        if ranges_file is None:
            raise ValueError("--int8 needs --data DIR (training images for calibration), --calibration FILE, "
                             "or an int8 calibration beside the weights (%s)" % beside)
    _, excluded = quantize_int8(fp32, args.int8, calib, weight_bits=args.int8_bits, calibration_file=ranges_file)
    print("export: %s (int8, %d-bit weights, ranges from %s; kept in float: %s)"
          % (args.int8, args.int8_bits, ranges_file or "%d calibration images" % len(calib),
             ", ".join(excluded) or "none"))


def calibration_batches(data, n, img_size):
    """n training images spread evenly over the datasets ``data`` (one or a list) as (1, 3, S, S)
    float32 batches."""
    import numpy as np
    from .data import YoloDataset
    sets = [YoloDataset(d, "train", img_size) for d in ([data] if isinstance(data, str) else data)]
    per = [n // len(sets) + (1 if i < n % len(sets) else 0) for i in range(len(sets))]
    out = []
    for ds, k in zip(sets, per):
        idx = np.linspace(0, len(ds) - 1, min(k, len(ds))).astype(int)
        out += [ds[i][0][None] for i in idx]
    return out


# --- info ----------------------------------------------------------------------------------------
def info_main(argv=None):
    from .evaluate import PAPER_TABLE1
    from .model import build_model
    p = argparse.ArgumentParser(prog="info", description="Layers and parameters of the networks vs the paper's table 1.")
    p.add_argument("models", nargs="*", default=list(MODEL_NAMES))
    args = p.parse_args(argv)
    summaries = []
    for name in args.models:
        try:
            summaries.append((name, build_model(name).summary()))
        except (ValueError, OSError) as exc:        # a malformed or missing cfg (CfgError is a ValueError)
            print("info: error: %s: %s" % (name, exc), file=sys.stderr)
            return 2
    print("%-14s %8s %12s %6s %12s   %s" % ("model", "layers", "conv layers", "yolo", "parameters", "paper (table 1)"))
    for name, s in summaries:
        ref = PAPER_TABLE1.get(name)
        print("%-14s %8d %12d %6d %12d   %s" % (name, s["layers"], s["conv_layers"], s["yolo_layers"], s["parameters"],
                                              "%d layers, %.1e parameters" % (ref["layers"], ref["parameters"])
                                              if ref else ""))
    return 0
