"""The CPU at hand and the inference runtime it runs best without losing accuracy (ROS-free).

ONNX Runtime's int8 convolutions multiply uint8 activations by int8 weights. On x86 CPUs without
VNNI (AVX2 or AVX-512 alone: Haswell to Skylake-SP, AMD Zen 1-3) they use ``vpmaddubsw``, which
adds two u8 x s8 products into int16 with saturation: 2 x 255 x 127 = 64770 overflows 32767, and
an 8-bit model loses boxes and gains false ones there (measured: AP50 7 points below fp32 on an
AMD EPYC with AVX2). With 7-bit weights (``reduce_range``: -64..63) the sum stays below 32640 and
every CPU computes the same integers. VNNI (``vpdpbusd``), AMX and ARM's NEON / dot-product
kernels accumulate in int32 and never saturate.

``orchard_plumbing.cpu.detect_cpu()`` reads the features, ``int8_exact(cpu, weight_bits)`` says whether an
int8 model computes its integers exactly here, ``choose_runtime`` picks the default runtime: int8
only where it is exact and pays.
"""
from orchard_plumbing.cpu import CpuFeatures, detect_cpu  # noqa: F401 (re-exported)

# The inference runtimes: auto picks one of the others at start-up (choose_runtime).
RUNTIMES = ("auto", "onnxruntime", "onnxruntime-int8", "torch")


def int8_pays(cpu):
    """Whether ONNX Runtime's int8 kernels beat its fp32 ones by enough to be the default: int32
    dot products (x86 VNNI / AMX: 2x measured on a Sapphire Rapids; ARM's dot product). x86
    without VNNI gains 1.1-1.2x (an AMD EPYC with AVX2, a Skylake-SP), not worth a model that
    differs from fp32."""
    if cpu.is_x86:
        return cpu.has_vnni
    return cpu.is_arm and "asimddp" in cpu.flags


def int8_exact(cpu, weight_bits):
    """Whether an int8 model with ``weight_bits``-bit weights computes exact integers on ``cpu``."""
    if weight_bits <= 7:
        return True
    return not cpu.is_x86 or cpu.has_vnni


def choose_runtime(cpu, int8_weight_bits=None):
    """(runtime, reason): onnxruntime-int8 where an int8 model is at hand (``int8_weight_bits``
    7 or 8, None when none), exact on this CPU and clearly faster than fp32 here; onnxruntime
    (fp32) otherwise."""
    if int8_weight_bits is None:
        return "onnxruntime", "no int8 model or int8 calibration beside the weights"
    if not int8_exact(cpu, int8_weight_bits):
        return "onnxruntime", ("the int8 model has 8-bit weights and this CPU has no VNNI: its int16 "
                               "sums saturate (export --int8 writes 7-bit weights that every CPU runs exactly)")
    if not int8_pays(cpu):
        return "onnxruntime", ("int8 is little faster than fp32 without int32 dot products (%s)"
                               % ("no VNNI / AMX" if cpu.is_x86 else "no ARM dot product"))
    return "onnxruntime-int8", "%d-bit weights: exact here, and int8 dot products" % int8_weight_bits
