"""int8 on every CPU: 7-bit weights computed exactly everywhere, the calibration shipped beside the
weights, and the runtime chosen at start-up for the CPU at hand."""
import json

import numpy as np
import pytest

from orchard_yolo.checkpoint import save_model
from orchard_yolo.cli import export_main
from orchard_yolo.cpu_features import CpuFeatures, choose_runtime, detect_cpu, int8_exact
from orchard_yolo.export import (OnnxRunner, export_onnx, int8_calibration_path, int8_weight_bits, make_runner,
                                 quantize_int8, read_int8_calibration, write_int8_calibration)
from orchard_yolo.model import build_model
from yolo_synthetic import confident_tiny

SIZE = 128
AVX2 = CpuFeatures("AMD EPYC", "x86_64", frozenset({"avx2", "fma"}))
SKYLAKE_SP = CpuFeatures("Intel Xeon Gold 6148", "x86_64", frozenset({"avx2", "avx512f", "avx512bw"}))
CASCADE_LAKE = CpuFeatures("Intel Xeon Gold 6248", "x86_64", frozenset({"avx2", "avx512f", "avx512_vnni"}))
SAPPHIRE_RAPIDS = CpuFeatures("Intel Xeon Platinum 8480", "x86_64",
                              frozenset({"avx2", "avx512f", "avx512_vnni", "amx_int8", "amx_bf16"}))
ARM_DOT = CpuFeatures("Cortex-A78AE", "aarch64", frozenset({"asimd", "asimddp"}))
ARM_PLAIN = CpuFeatures("Cortex-A57", "aarch64", frozenset({"asimd"}))


@pytest.fixture(scope="module")
def tiny():
    return confident_tiny(1)


@pytest.fixture(scope="module")
def shipped_like(tiny, tmp_path_factory):
    """A checkpoint, its fp32 export and its calibration file beside it, as the package ships them."""
    d = tmp_path_factory.mktemp("int8")
    weights = str(d / "m.pt")
    save_model(weights, tiny)
    fp32 = str(d / "m.onnx")
    export_onnx(tiny, fp32, SIZE)
    calib = [np.random.default_rng(k).random((1, 3, SIZE, SIZE), dtype=np.float32) for k in range(3)]
    write_int8_calibration(fp32, int8_calibration_path(weights), calib, weights, source="random")
    return dict(dir=d, weights=weights, fp32=fp32, calib=calib)


@pytest.mark.parametrize("cpu,bits,runtime", [
    (AVX2, 7, "onnxruntime"),            # exact, but int8 does not pay without VNNI
    (AVX2, 8, "onnxruntime"),            # and 8-bit weights saturate there
    (SKYLAKE_SP, 7, "onnxruntime"),
    (CASCADE_LAKE, 7, "onnxruntime-int8"),
    (CASCADE_LAKE, 8, "onnxruntime-int8"),
    (SAPPHIRE_RAPIDS, 7, "onnxruntime-int8"),
    (ARM_DOT, 8, "onnxruntime-int8"),
    (ARM_PLAIN, 7, "onnxruntime"),
    (SAPPHIRE_RAPIDS, None, "onnxruntime"),   # no int8 model at hand
])
def test_runtime_chosen_for_the_cpu(cpu, bits, runtime):
    chosen, reason = choose_runtime(cpu, bits)
    assert chosen == runtime and reason


def test_saturation_rule():
    assert int8_exact(AVX2, 7) and int8_exact(SKYLAKE_SP, 7) and int8_exact(ARM_PLAIN, 8)
    assert not int8_exact(AVX2, 8) and not int8_exact(SKYLAKE_SP, 8)
    assert int8_exact(CASCADE_LAKE, 8) and int8_exact(SAPPHIRE_RAPIDS, 8)
    assert "saturate" in choose_runtime(SKYLAKE_SP, 8)[1]
    assert "no avx512_vnni" in SKYLAKE_SP.describe() and "avx512_vnni" in CASCADE_LAKE.describe()


def test_this_cpu_is_read():
    cpu = detect_cpu()
    assert cpu.arch and cpu.brand and cpu.brand in cpu.describe()
    assert choose_runtime(cpu, 7)[0] in ("onnxruntime", "onnxruntime-int8")


def test_calibration_file_gives_the_same_model_as_the_images(shipped_like, tmp_path):
    a, b = str(tmp_path / "a.onnx"), str(tmp_path / "b.onnx")
    _, kept = quantize_int8(shipped_like["fp32"], a, shipped_like["calib"])
    quantize_int8(shipped_like["fp32"], b, calibration_file=int8_calibration_path(shipped_like["weights"]))
    assert open(a, "rb").read() == open(b, "rb").read()
    assert len(kept) == 3                       # the first and the two head convolutions in float
    assert int8_weight_bits(a) == 7 and int8_weight_bits(shipped_like["fp32"]) is None
    c = str(tmp_path / "c.onnx")
    quantize_int8(shipped_like["fp32"], c, shipped_like["calib"], weight_bits=8)
    assert int8_weight_bits(c) == 8


def test_seven_bit_model_computes_the_reference_integers(shipped_like, tmp_path):
    """The fused int8 kernels of this CPU and the dequantize + float reference agree for 7-bit
    weights: the answers any CPU gives."""
    q = str(tmp_path / "q.onnx")
    quantize_int8(shipped_like["fp32"], q, shipped_like["calib"])
    x = np.random.default_rng(7).random((1, 3, SIZE, SIZE), dtype=np.float32)
    fused = OnnxRunner(q, threads=1).predict(x)
    reference = OnnxRunner(q, threads=1, reference=True).predict(x)
    fp32 = OnnxRunner(shipped_like["fp32"], threads=1).predict(x)
    boxes = (fused - reference)[..., :4]
    assert np.abs(boxes).max() < 0.3                       # pixels at 128x128
    assert np.abs(fused[..., 4] - reference[..., 4]).max() < 0.02
    assert np.abs(fused[..., 4] - fp32[..., 4]).max() < 0.2  # and int8 is still the network


def test_calibration_bound_to_its_weights(shipped_like, tmp_path, tiny):
    other = str(tmp_path / "other.pt")
    save_model(other, tiny, meta=dict(note="other bytes"))
    cal = int8_calibration_path(shipped_like["weights"])
    with pytest.raises(ValueError, match="other weights"):
        read_int8_calibration(cal, other)
    assert read_int8_calibration(cal, shipped_like["weights"])["images"] == 3
    bad = tmp_path / "bad.int8.json"
    bad.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="bad.int8.json: not an int8 calibration"):
        read_int8_calibration(str(bad))
    bad.write_text("{ truncated")
    with pytest.raises(ValueError, match="bad.int8.json: not an int8 calibration"):
        read_int8_calibration(str(bad))


def test_auto_runtime_builds_int8_at_start_up_where_it_pays(shipped_like):
    runner, _ = make_runner(shipped_like["weights"], None, "auto", 1, SIZE, cpu=CASCADE_LAKE)
    assert runner.runtime == "onnxruntime-int8" and "start-up" in runner.runtime_reason
    assert runner.runtime_warning is None
    runner, _ = make_runner(shipped_like["weights"], None, "auto", 1, SIZE, cpu=AVX2)
    assert runner.runtime == "onnxruntime" and "VNNI" in runner.runtime_reason


def test_auto_falls_back_to_fp32_on_a_calibration_for_other_weights(shipped_like, tiny, tmp_path):
    weights = str(tmp_path / "n.pt")
    save_model(weights, tiny, meta=dict(note="retrained"))
    with open(int8_calibration_path(shipped_like["weights"])) as f:
        doc = json.load(f)
    with open(int8_calibration_path(weights), "w") as f:
        json.dump(doc, f)
    runner, _ = make_runner(weights, None, "auto", 1, SIZE, cpu=SAPPHIRE_RAPIDS)
    assert runner.runtime == "onnxruntime" and "refused" in runner.runtime_reason
    with pytest.raises(ValueError, match="other weights"):
        make_runner(weights, None, "onnxruntime-int8", 1, SIZE, cpu=SAPPHIRE_RAPIDS)


def test_eight_bit_model_warned_where_it_saturates(shipped_like, tmp_path):
    q = str(tmp_path / "q8.onnx")
    quantize_int8(shipped_like["fp32"], q, shipped_like["calib"], weight_bits=8)
    runner, _ = make_runner(shipped_like["weights"], None, "onnxruntime-int8", 1, SIZE, int8_path=q, cpu=AVX2)
    assert runner.runtime == "onnxruntime-int8" and "saturate" in runner.runtime_warning
    runner, _ = make_runner(shipped_like["weights"], None, "auto", 1, SIZE, int8_path=q, cpu=AVX2)
    assert runner.runtime == "onnxruntime"


def test_export_cli_int8_needs_ranges(shipped_like, tmp_path, capsys):
    assert export_main(["--weights", shipped_like["weights"], "--write-calibration", str(tmp_path / "c.json")]) == 2
    assert "--write-calibration needs --data" in capsys.readouterr().err
    lone = str(tmp_path / "lone.pt")
    save_model(lone, build_model("yolov3-tiny"))
    assert export_main(["--weights", lone, "--int8", str(tmp_path / "q.onnx"), "--img-size", str(SIZE)]) == 2
    assert "--int8 needs --data" in capsys.readouterr().err
    # With the calibration beside the weights, --int8 needs nothing else.
    out = str(tmp_path / "beside.onnx")
    assert export_main(["--weights", shipped_like["weights"], "--int8", out, "--img-size", str(SIZE)]) == 0
    assert int8_weight_bits(out) == 7 and "7-bit weights, ranges from" in capsys.readouterr().out
