"""Fast CPU inference: batch-norm folding, ONNX export, ONNX Runtime, int8 quantization (ROS-free).

* ``fold_batchnorm(model)``: a copy whose convolutions carry the batch norm (w' = w g / s,
  b' = beta - mean g / s with s = sqrt(var + eps)); same outputs, fewer operations.
* ``export_onnx(model, path_or_None)``: the folded eval-mode network with its [yolo] decoding, input
  ``images`` (B, 3, S, S) float32 in [0, 1], output ``predictions`` (B, N, 5 + C); returns the
  bytes when no path is given (the node exports in memory at start-up).
* ``OnnxRunner``: an ONNX Runtime session (CPU, ``threads`` intra-op threads) with
  ``predict(batch)``, the default path of ``detect`` / the node / ``evaluate``.
* ``quantize_int8(fp32_onnx, out, calibration_images | calibration_file)``: ONNX Runtime static
  quantization (QDQ, per-channel 7-bit weights by default, uint8 activations, MinMax ranges) of the
  convolutions; the heads and the decoding stay float.
* ``write_int8_calibration`` / ``read_int8_calibration``: the activations' ranges of a model's
  calibration kept in a small JSON beside its weights (NAME.int8.json, bound to them by sha256), so
  the node quantizes at start-up in about a second without images.

``make_runner(weights, runtime)`` builds any of them from a checkpoint / .weights / .onnx file;
runtime ``auto`` picks the fastest exact one for the CPU at hand (cpu_features).
"""
import copy
import hashlib
import io
import json
import os
import tempfile
import warnings

import numpy as np
import torch
import torch.nn as nn
from orchard_plumbing import atomic_io

from .cpu_features import RUNTIMES

OPSET = 17
INT8_WEIGHT_BITS = 7     # reduce_range: the same integers on every CPU (cpu_features)
INT8_BITS_KEY = "orchard_yolo.int8_weight_bits"
CALIBRATION_FORMAT = "orchard_yolo int8 calibration 1"


def fold_batchnorm(model):
    """A deep copy of a Darknet model with every BatchNorm2d folded into its convolution."""
    folded = copy.deepcopy(model).eval()
    for m in folded.module_list:
        if isinstance(m, nn.Sequential) and hasattr(m, "bn"):
            conv, bn = m.conv, m.bn
            std = torch.sqrt(bn.running_var + bn.eps)
            gamma = bn.weight / std
            fused = nn.Conv2d(conv.in_channels, conv.out_channels, conv.kernel_size, conv.stride,
                              conv.padding, conv.dilation, conv.groups, bias=True)
            with torch.no_grad():
                fused.weight.copy_(conv.weight * gamma.view(-1, 1, 1, 1))
                fused.bias.copy_(bn.bias - bn.running_mean * gamma)
            m.conv = fused
            m.bn = nn.Identity()
    return folded


def export_onnx(model, path=None, img_size=416, fold=True, opset=OPSET):
    """Export the (folded) model to ONNX; writes ``path`` or returns the model bytes."""
    net = fold_batchnorm(model) if fold else copy.deepcopy(model).eval()
    dummy = torch.zeros(1, 3, img_size, img_size)
    buf = io.BytesIO()
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")   # the tracer's notes on constant grids (fixed input size)
        torch.onnx.export(net, (dummy,), buf, input_names=["images"], output_names=["predictions"],
                          dynamic_axes={"images": {0: "batch"}, "predictions": {0: "batch"}},
                          opset_version=opset, dynamo=False, do_constant_folding=True)
    data = buf.getvalue()
    if path is None:
        return data
    atomic_io.write_bytes(path, data)
    return path


class OnnxRunner:
    """ONNX Runtime CPU session with ``predict(batch) -> (B, N, 5 + C)``."""

    def __init__(self, model_bytes_or_path, threads=2, runtime="onnxruntime", reference=False):
        """``reference``: no graph optimisation, so an int8 (QDQ) model runs as dequantize + float
        convolution: the exact integers any CPU without saturation computes, slowly (a check)."""
        import onnxruntime as ort
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads) if threads else 0
        so.inter_op_num_threads = 1
        so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        so.graph_optimization_level = (ort.GraphOptimizationLevel.ORT_DISABLE_ALL if reference
                                       else ort.GraphOptimizationLevel.ORT_ENABLE_ALL)
        so.log_severity_level = 3
        what = model_bytes_or_path if isinstance(model_bytes_or_path, str) else "the ONNX model in memory"
        if isinstance(model_bytes_or_path, str) and not os.path.isfile(model_bytes_or_path):
            raise ValueError("%s: no such ONNX file" % model_bytes_or_path)
        try:
            self.session = ort.InferenceSession(model_bytes_or_path, sess_options=so,
                                                providers=["CPUExecutionProvider"])
        except Exception as exc:   # onnxruntime's own classes (InvalidProtobuf, Fail, ...), not ValueError
            raise ValueError("%s is not an ONNX model onnxruntime can load: %s"
                             % (what, str(exc).split(" : ")[-1].strip())) from exc
        self.input_name = self.session.get_inputs()[0].name
        shape = self.session.get_inputs()[0].shape
        self.img_size = shape[2] if isinstance(shape[2], int) else None
        self.runtime = runtime

    def predict(self, batch):
        return self.session.run(None, {self.input_name: np.ascontiguousarray(batch, dtype=np.float32)})[0]


class _CalibrationReader:
    """onnxruntime.quantization CalibrationDataReader over preprocessed images."""

    def __init__(self, batches, input_name):
        self.it = iter([{input_name: b} for b in batches])

    def get_next(self):
        return next(self.it, None)


def int8_calibration_path(weights):
    """The int8 calibration shipped beside a weights file: NAME.int8.json for NAME.pt / NAME.weights."""
    return os.path.splitext(str(weights))[0] + ".int8.json"


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_int8_calibration(path, weights=None):
    """The ranges of an int8 calibration file (ONNX Runtime's TensorsData dict); ValueError when it
    is malformed or was made for other weights than ``weights``."""
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, ValueError) as exc:
        raise ValueError("%s: not an int8 calibration file: %s" % (path, exc)) from exc
    if not isinstance(doc, dict) or doc.get("format") != CALIBRATION_FORMAT or \
            not isinstance(doc.get("ranges"), dict) or not isinstance(doc["ranges"].get("data"), dict):
        raise ValueError("%s: not an int8 calibration file (format %r expected)" % (path, CALIBRATION_FORMAT))
    if weights is not None and doc.get("weights_sha256") not in (None, _sha256(weights)):
        raise ValueError("%s was calibrated for other weights than %s (sha256 differs): run "
                         "`orchard_yolo export --write-calibration` for these weights" % (path, weights))
    return doc


def write_int8_calibration(fp32_path, out_path, calibration, weights=None, source=""):
    """Calibrate the activations' ranges of an exported model on ``calibration`` batches and write
    them (with the weights' sha256) as an int8 calibration file; returns its dict."""
    from onnxruntime.quantization import CalibrationMethod, QuantFormat, QuantType, quantize_static
    atomic_io.check_target(out_path)
    with tempfile.TemporaryDirectory(prefix="orchard_yolo_int8_") as tmp:
        cache = os.path.join(tmp, "ranges.json")
        name = _input_name(fp32_path)
        quantize_static(fp32_path, os.path.join(tmp, "q.onnx"), _CalibrationReader(calibration, name),
                        quant_format=QuantFormat.QDQ, per_channel=True, weight_type=QuantType.QInt8,
                        activation_type=QuantType.QUInt8, op_types_to_quantize=["Conv"],
                        calibrate_method=CalibrationMethod.MinMax, calibration_cache_path=cache)
        with open(cache) as f:
            ranges = json.load(f)
    doc = dict(format=CALIBRATION_FORMAT, method="MinMax", images=len(calibration), source=source,
               weights=os.path.basename(str(weights)) if weights else None,
               weights_sha256=_sha256(weights) if weights else None, ranges=ranges)
    atomic_io.write_json(out_path, doc)
    return doc


def _input_name(onnx_path):
    import onnx
    return onnx.load(onnx_path, load_external_data=False).graph.input[0].name


def _float_convolutions(model):
    """Names of the convolutions kept in float: the first (3 input channels: the image's full
    range in 8 bits, little int8 speed-up) and the heads, whose output the [yolo] layer reshapes
    unactivated (the boxes and scores the decoding exponentiates). With the first in float the
    shipped yolov3-tiny's AP50 stays within 0.43 points of fp32 on three held-out sets, 0.97 without."""
    consumers = {}
    for n in model.graph.node:
        for i in n.input:
            consumers.setdefault(i, []).append(n.op_type)
    convs = [n for n in model.graph.node if n.op_type == "Conv"]
    heads = [n.name for n in convs if "Reshape" in consumers.get(n.output[0], [])
             and "LeakyRelu" not in consumers.get(n.output[0], [])]
    return ([convs[0].name] if convs and convs[0].name not in heads else []) + heads


def quantize_int8(fp32_path, out_path, calibration=None, keep_float=True, weight_bits=INT8_WEIGHT_BITS,
                  calibration_file=None, calibration_doc=None):
    """Static int8 quantization of an exported model (QDQ, per-channel int8 weights, uint8
    activations; the first and the head convolutions stay float with ``keep_float``). The ranges
    come from ``calibration`` ((1, 3, S, S) float32 training batches), an int8 calibration file or
    its read dict (``calibration_doc``).
    ``weight_bits`` 7 (ONNX Runtime's reduce_range) computes the same integers on every CPU; 8 only
    on CPUs with VNNI, AMX or ARM's kernels (cpu_features). The bits are kept in the model's
    metadata (``int8_weight_bits``). Returns (out_path, excluded node names)."""
    import onnx
    from onnxruntime.quantization import CalibrationMethod, QuantFormat, QuantType, quantize_static
    from onnxruntime.quantization.shape_inference import quant_pre_process
    if weight_bits not in (7, 8):
        raise ValueError("int8 weight bits: 7 or 8, not %r" % (weight_bits,))
    if calibration is None and calibration_file is None and calibration_doc is None:
        raise ValueError("int8 quantization needs calibration images or an int8 calibration file")
    atomic_io.check_target(out_path)   # before the scratch files are written
    model = onnx.load(fp32_path)
    exclude = _float_convolutions(model) if keep_float else []
    with tempfile.TemporaryDirectory(prefix="orchard_yolo_int8_") as tmp:
        src = os.path.join(tmp, "pre.onnx")
        try:
            quant_pre_process(fp32_path, src, skip_symbolic_shape=True)
        except Exception:  # pre-processing is an optimisation only
            src = fp32_path
        cache, reader = None, None
        if calibration_file is not None or calibration_doc is not None:
            cache = os.path.join(tmp, "ranges.json")
            with open(cache, "w") as f:
                json.dump((calibration_doc or read_int8_calibration(calibration_file))["ranges"], f)
        else:
            reader = _CalibrationReader(calibration, model.graph.input[0].name)
        quantized = os.path.join(tmp, "int8.onnx")
        quantize_static(src, quantized, reader, quant_format=QuantFormat.QDQ, per_channel=True,
                        reduce_range=weight_bits == 7, weight_type=QuantType.QInt8,
                        activation_type=QuantType.QUInt8, op_types_to_quantize=["Conv"], nodes_to_exclude=exclude,
                        calibrate_method=CalibrationMethod.MinMax, calibration_cache_path=cache)
        q = onnx.load(quantized)
        onnx.helper.set_model_props(q, {INT8_BITS_KEY: str(weight_bits)})
        atomic_io.write_bytes(out_path, q.SerializeToString())
    return out_path, exclude


def int8_weight_bits(onnx_path):
    """7 or 8 for an int8 model of ``quantize_int8`` (8 for one without the note: ONNX Runtime's
    default); None for a model without QuantizeLinear / QLinearConv nodes (float)."""
    import onnx
    try:
        m = onnx.load(onnx_path, load_external_data=False)
    except Exception as exc:
        raise ValueError("%s is not an ONNX model: %s" % (onnx_path, exc)) from exc
    props = {p.key: p.value for p in m.metadata_props}
    if INT8_BITS_KEY in props:
        return int(props[INT8_BITS_KEY])
    quantized = any(n.op_type in ("QuantizeLinear", "QLinearConv", "ConvInteger") for n in m.graph.node)
    return 8 if quantized else None


def _int8_runner_from_calibration(model, calibration_file, threads, img_size, weights):
    """An int8 OnnxRunner built at start-up from the fp32 export and a calibration file (~1 s)."""
    doc = read_int8_calibration(calibration_file, weights)   # refuses ranges made for other weights
    with tempfile.TemporaryDirectory(prefix="orchard_yolo_int8_") as tmp:
        fp32 = export_onnx(model, os.path.join(tmp, "fp32.onnx"), img_size)
        int8 = os.path.join(tmp, "int8.onnx")
        quantize_int8(fp32, int8, calibration_doc=doc)
        with open(int8, "rb") as f:
            data = f.read()
    return OnnxRunner(data, threads, "onnxruntime-int8")


def make_runner(weights, cfg=None, runtime="auto", threads=2, img_size=416, int8_path=None, cpu=None,
                maxpool_padding="darknet"):
    """(runner, model or None) for a weights file (.pt checkpoint, Darknet .weights, or .onnx).

    runtime: auto (the default: cpu_features.choose_runtime for this CPU), onnxruntime (fp32,
    folded), onnxruntime-int8 (``int8_path``, or the int8 calibration NAME.int8.json beside the
    weights, quantized at start-up), torch (the reference). The runner's ``runtime`` is the one
    chosen, ``runtime_reason`` why, ``cpu`` the CpuFeatures. ``maxpool_padding``: load_model's (zeros
    for a model trained with PyTorch-YOLOv3). Raises ValueError subclasses / OSError."""
    from .cpu_features import detect_cpu
    if runtime not in RUNTIMES:
        raise ValueError("runtime %r: one of %s" % (runtime, ", ".join(RUNTIMES)))
    cpu = cpu or detect_cpu()
    if int8_path and not os.path.isfile(int8_path):
        raise ValueError("int8 model %r: no such file (orchard_yolo export --int8)" % int8_path)
    if str(weights).endswith(".onnx"):
        return _onnx_file_runner(weights, runtime, threads, cpu), None
    from .model import load_model
    model = load_model(cfg, weights, maxpool_padding=maxpool_padding)
    if runtime == "torch":
        torch.set_num_threads(int(threads) if threads else torch.get_num_threads())
        from .detect import TorchRunner
        return _explained(TorchRunner(model, threads), cpu, "asked for"), model
    return _onnx_runner(model, weights, runtime, threads, img_size, int8_path, cpu), model


def _onnx_file_runner(weights, runtime, threads, cpu):
    """An exported .onnx file runs as it is (fp32, or int8 when it holds quantized nodes)."""
    if runtime == "torch":
        raise ValueError("runtime torch needs a .pt or .weights file, not %s" % weights)
    runner = OnnxRunner(weights, threads)     # refuses a missing or malformed file by name
    bits = int8_weight_bits(weights)
    runner.runtime = "onnxruntime-int8" if bits else "onnxruntime"
    return _explained(runner, cpu, "an .onnx file runs as it is", bits)


def _onnx_runner(model, weights, runtime, threads, img_size, int8_path, cpu):
    """ONNX Runtime for a loaded model: int8 from ``int8_path`` or the calibration beside the
    weights where asked (or where ``auto`` picks it), fp32 otherwise."""
    from .cpu_features import choose_runtime
    calibration = int8_calibration_path(weights)
    calibration = calibration if os.path.isfile(calibration) else None
    reason = "asked for"
    if runtime == "auto":
        bits = int8_weight_bits(int8_path) if int8_path else (INT8_WEIGHT_BITS if calibration else None)
        runtime, reason = choose_runtime(cpu, bits)
    if runtime == "onnxruntime-int8":
        if int8_path:
            return _explained(OnnxRunner(int8_path, threads, runtime), cpu, reason, int8_weight_bits(int8_path))
        if calibration is None:
            raise ValueError("runtime onnxruntime-int8 needs an int8 .onnx file (orchard_yolo export --int8) or "
                             "an int8 calibration beside the weights (%s)" % int8_calibration_path(weights))
        try:
            runner = _int8_runner_from_calibration(model, calibration, threads, img_size, weights)
            return _explained(runner, cpu, reason + "; quantized at start-up from " + calibration, INT8_WEIGHT_BITS)
        except ValueError as exc:
            if reason == "asked for":
                raise
            reason = "the int8 calibration was refused (%s)" % exc   # auto: fp32 instead
    return _explained(OnnxRunner(export_onnx(model, None, img_size), threads, "onnxruntime"), cpu, reason)


def _explained(runner, cpu, reason, int8_bits=None):
    """Name on the runner why it was chosen, and warn where an int8 model is not exact here."""
    from .cpu_features import int8_exact
    runner.cpu, runner.runtime_reason, runner.runtime_warning = cpu, reason, None
    if int8_bits and not int8_exact(cpu, int8_bits):
        runner.runtime_warning = ("the int8 model has %d-bit weights and %s has no VNNI: its int16 sums "
                                  "saturate and boxes are lost or made up (export --int8 writes 7-bit weights "
                                  "that every CPU runs exactly)" % (int8_bits, cpu.brand))
    return runner
