// The instruction set the fast stages (src/lib/fast/: voxel hash kNN, MLS, RANSAC count) run their
// inner loops on. Each loop exists as portable C++ (`baseline`, every CPU: the drone's ARM
// computer included) and, on x86-64 builds with ORCHARD_PCP_SIMD on, as AVX2 + FMA intrinsics
// (`avx2`). Both do the same IEEE operations in the same order (the portable one calls std::fma
// where AVX2 fuses), so they give the same bits; test_pcp_core checks it.
//
// The choice is made once, at first use: the best this CPU supports, or the environment's
// ORCHARD_PCP_ISA (`baseline` forces the portable path; `avx2` asks for AVX2 where the CPU and
// the build have it). useIsa switches later (tests, bench_pcp).
#pragma once

#include <string>
#include <vector>

namespace orchard_pcp {

enum class Isa { kBaseline, kAvx2 };

// "baseline" or "avx2".
const char* isaName(Isa isa);
// "baseline" / "avx2" -> isa; false for any other text.
bool parseIsa(const std::string& name, Isa& isa);
// Built into this library and supported by this CPU (baseline: always).
bool isaAvailable(Isa isa);
// Every available one, baseline first.
std::vector<Isa> availableIsas();

// What ORCHARD_PCP_ISA (nullptr: unset) selects when `best` is the best available, and why, in
// words for the log ("avx2 (the best this CPU supports)", "baseline (ORCHARD_PCP_ISA=baseline)").
Isa chooseIsa(const char* env_value, Isa best, std::string& why);

// The one the fast stages run now, and the reason of the choice made at first use.
Isa activeIsa();
const std::string& isaChoice();
// Switches the fast stages to `isa`; false (nothing changes) when it is not available. Not meant
// to race with a running pipeline: for tests and benchmarks.
bool useIsa(Isa isa);

}  // namespace orchard_pcp
