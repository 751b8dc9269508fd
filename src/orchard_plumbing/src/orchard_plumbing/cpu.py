"""The CPU at hand: its model name and the instruction-set features that choose fast paths
(ROS-free). One reading for every package: the figures' ``machine`` (reports, benchmarks,
evaluations), bf16 training, int8 inference.

``detect_cpu()`` reads /proc/cpuinfo once (``model name`` and ``flags`` on x86, ``Features`` on
ARM), with py-cpuinfo for the name where the kernel gives none; ``cpu_name()`` is its model name.
"""
import functools
import platform
from dataclasses import dataclass, field

X86 = ("x86_64", "amd64", "i686", "i386", "x86")
ARM = ("aarch64", "arm64", "armv8l", "armv8")
VNNI_FLAGS = ("avx512_vnni", "avx512vnni", "avx_vnni", "avxvnni", "amx_int8")
SHOWN_FLAGS = ("avx2", "avx512f", "avx512_vnni", "avx_vnni", "avx512_bf16", "amx_int8", "amx_bf16",
               "asimd", "asimddp", "i8mm")


@dataclass(frozen=True)
class CpuFeatures:
    brand: str
    arch: str
    flags: frozenset = field(default_factory=frozenset)

    @property
    def is_x86(self):
        return self.arch.lower() in X86

    @property
    def is_arm(self):
        return self.arch.lower() in ARM

    @property
    def has_vnni(self):
        return any(f in self.flags for f in VNNI_FLAGS)

    def describe(self):
        shown = [f for f in SHOWN_FLAGS if f in self.flags]
        missing = [f for f in ("avx512_vnni", "avx_vnni", "amx_int8") if self.is_x86 and f not in self.flags]
        text = "%s (%s; %s" % (self.brand, self.arch, ", ".join(shown) or "no SIMD flags read")
        return text + ("; no %s)" % " / ".join(missing) if missing and not self.has_vnni else ")")

    @property
    def has_bf16(self):
        """AMX-BF16 or AVX512-BF16: bf16 autocast is then ~2-3x faster than fp32."""
        return "amx_bf16" in self.flags or "avx512_bf16" in self.flags


def parse_cpuinfo(text, arch):
    """CpuFeatures of a /proc/cpuinfo text (its first processor's name and flags)."""
    brand, flags = "", set()
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip().lower()
        if key in ("model name", "hardware", "cpu model") and not brand:
            brand = value.strip()
        elif key in ("flags", "features") and not flags:
            flags = set(value.lower().split())
    return CpuFeatures(brand or "unknown CPU", arch, frozenset(flags))


@functools.lru_cache(maxsize=1)
def detect_cpu():
    """The machine's CpuFeatures (read once)."""
    arch = platform.machine() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            cpu = parse_cpuinfo(f.read(), arch)
    except OSError:
        cpu = CpuFeatures("unknown CPU", arch)
    if cpu.brand == "unknown CPU":
        name = _cpuinfo_brand() or platform.processor()
        if name:
            cpu = CpuFeatures(name, arch, cpu.flags)
    return cpu


def _cpuinfo_brand():
    try:
        import cpuinfo
        return cpuinfo.get_cpu_info().get("brand_raw")
    except Exception:   # py-cpuinfo missing or failing: the name is only a label
        return None


def cpu_name():
    """The CPU's model name, for the figures measured on it."""
    return detect_cpu().brand


