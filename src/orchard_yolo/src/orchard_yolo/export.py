"""Fast CPU inference: batch-norm folding, ONNX export, ONNX Runtime, int8 quantization (ROS-free).

* ``fold_batchnorm(model)``: a copy whose convolutions carry the batch norm (w' = w g / s,
  b' = beta - mean g / s with s = sqrt(var + eps)); same outputs, fewer operations.
* ``export_onnx(model, path_or_None)``: the folded eval-mode network with its [yolo] decoding, input
  ``images`` (B, 3, S, S) float32 in [0, 1], output ``predictions`` (B, N, 5 + C); returns the
  bytes when no path is given (the node exports in memory at start-up).
* ``OnnxRunner``: an ONNX Runtime session (CPU, ``threads`` intra-op threads) with
  ``predict(batch)``, the default path of ``detect`` / the node / ``evaluate``.
* ``quantize_int8(fp32_onnx, out, calibration_images)``: ONNX Runtime static quantization (QDQ,
  per-channel int8 weights, uint8 activations, MinMax calibration on training images) of the
  convolutions; the decoding stays float.

``make_runner(weights, runtime)`` builds any of them from a checkpoint / .weights / .onnx file.
"""
import copy
import io
import os
import warnings

import numpy as np
import torch
import torch.nn as nn
from orchard_plumbing import atomic_io

RUNTIMES = ("onnxruntime", "onnxruntime-int8", "torch")
OPSET = 17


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

    def __init__(self, model_bytes_or_path, threads=2, runtime="onnxruntime"):
        import onnxruntime as ort
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads) if threads else 0
        so.inter_op_num_threads = 1
        so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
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


def quantize_int8(fp32_path, out_path, calibration, exclude_heads=True):
    """Static int8 quantization of an exported model; ``calibration`` is a list of (1, 3, S, S)
    float32 batches (training images). The head convolutions (before each [yolo]) stay float
    when ``exclude_heads``: they hold the boxes and scores the decoding exponentiates."""
    import onnx
    from onnxruntime.quantization import CalibrationMethod, QuantFormat, QuantType, quantize_static
    from onnxruntime.quantization.shape_inference import quant_pre_process
    atomic_io.check_target(out_path)   # before the scratch file beside it is written
    model = onnx.load(fp32_path)
    convs = [n for n in model.graph.node if n.op_type == "Conv"]
    exclude = []
    if exclude_heads:
        # Head convolutions: their output is reshaped by the [yolo] layer, not activated.
        consumers = {}
        for n in model.graph.node:
            for i in n.input:
                consumers.setdefault(i, []).append(n.op_type)
        exclude = [n.name for n in convs if "Reshape" in consumers.get(n.output[0], [])
                   and "LeakyRelu" not in consumers.get(n.output[0], [])]
    pre = out_path + ".pre.onnx"
    try:
        quant_pre_process(fp32_path, pre, skip_symbolic_shape=True)
        src = pre
    except Exception:  # pre-processing is an optimisation only
        src = fp32_path
    name = model.graph.input[0].name
    try:
        atomic_io.write_with(out_path, lambda tmp: quantize_static(
            src, tmp, _CalibrationReader(calibration, name), quant_format=QuantFormat.QDQ, per_channel=True,
            weight_type=QuantType.QInt8, activation_type=QuantType.QUInt8, op_types_to_quantize=["Conv"],
            nodes_to_exclude=exclude, calibrate_method=CalibrationMethod.MinMax))
    finally:
        if os.path.exists(pre):
            os.unlink(pre)
    return out_path, exclude


def make_runner(weights, cfg=None, runtime="onnxruntime", threads=2, img_size=416, int8_path=None):
    """(runner, model or None) for a weights file (.pt checkpoint, Darknet .weights, or .onnx).

    runtime: onnxruntime (fp32, folded; the default), onnxruntime-int8 (needs ``int8_path`` or an
    ``.int8.onnx`` file), torch (the reference). Raises ValueError subclasses / OSError."""
    if runtime not in RUNTIMES:
        raise ValueError("runtime %r: one of %s" % (runtime, ", ".join(RUNTIMES)))
    if str(weights).endswith(".onnx"):
        if runtime == "torch":
            raise ValueError("runtime torch needs a .pt or .weights file, not %s" % weights)
        return OnnxRunner(weights, threads, runtime), None
    from .model import load_model
    model = load_model(cfg, weights)
    if runtime == "torch":
        torch.set_num_threads(int(threads) if threads else torch.get_num_threads())
        from .detect import TorchRunner
        return TorchRunner(model, threads), model
    if runtime == "onnxruntime-int8":
        if not int8_path or not os.path.exists(int8_path):
            raise ValueError("runtime onnxruntime-int8 needs an int8 .onnx file (orchard_yolo export --int8); "
                             "got %r" % int8_path)
        return OnnxRunner(int8_path, threads, runtime), model
    return OnnxRunner(export_onnx(model, None, img_size), threads, runtime), model
