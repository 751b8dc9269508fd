"""The CPU's name and features, read once for every package's fast paths and figures."""
from orchard_plumbing.cpu import CpuFeatures, cpu_name, detect_cpu, parse_cpuinfo

X86_TEXT = """processor\t: 0
vendor_id\t: GenuineIntel
model name\t: Intel(R) Xeon(R) Platinum 8480+
flags\t\t: fpu sse sse2 avx avx2 fma avx512f avx512bw avx512_vnni avx512_bf16 amx_bf16 amx_int8

processor\t: 1
model name\t: ignored second processor
flags\t\t: fpu
"""
ARM_TEXT = """processor\t: 0
BogoMIPS\t: 50.00
Features\t: fp asimd evtstrm aes pmull sha1 sha2 crc32 atomics fphp asimdhp asimddp
CPU implementer\t: 0x41
CPU part\t: 0xd0c
"""


def test_x86_name_and_flags_of_the_first_processor():
    cpu = parse_cpuinfo(X86_TEXT, "x86_64")
    assert cpu.brand == "Intel(R) Xeon(R) Platinum 8480+"
    assert cpu.is_x86 and cpu.has_vnni and cpu.has_bf16 and "fpu" in cpu.flags
    assert cpu.describe().startswith("Intel(R) Xeon(R) Platinum 8480+ (x86_64; avx2, avx512f, avx512_vnni")
    assert "no " not in cpu.describe()


def test_arm_features_without_a_model_name():
    cpu = parse_cpuinfo(ARM_TEXT, "aarch64")
    assert cpu.brand == "unknown CPU" and cpu.is_arm and not cpu.is_x86
    assert "asimddp" in cpu.flags and not cpu.has_vnni and not cpu.has_bf16


def test_x86_without_vnni_says_what_it_lacks():
    cpu = CpuFeatures("AMD EPYC", "x86_64", frozenset({"avx2"}))
    assert cpu.describe() == "AMD EPYC (x86_64; avx2; no avx512_vnni / avx_vnni / amx_int8)"


def test_empty_text_is_an_unknown_cpu():
    cpu = parse_cpuinfo("", "riscv64")
    assert cpu.brand == "unknown CPU" and not cpu.flags and "no SIMD flags read" in cpu.describe()


def test_this_machine():
    cpu = detect_cpu()
    assert cpu is detect_cpu()                # read once
    assert cpu_name() == cpu.brand and cpu.brand and cpu.arch
