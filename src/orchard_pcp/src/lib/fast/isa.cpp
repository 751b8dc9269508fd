// The run-time choice of the fast stages' kernels (isa.h).
#include "orchard_pcp/isa.h"

#include <atomic>
#include <cstdlib>

#include "kernels.h"

namespace orchard_pcp {
namespace {

bool cpuHasAvx2() {
#if defined(ORCHARD_PCP_HAVE_AVX2)
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

const stages::fast::Kernels& tableOf(Isa isa) {
#if defined(ORCHARD_PCP_HAVE_AVX2)
  if (isa == Isa::kAvx2) return stages::fast::avx2Kernels();
#endif
  (void)isa;
  return stages::fast::portableKernels();
}

struct Choice {
  Isa isa;
  std::string why;
};

const Choice& firstChoice() {
  static const Choice choice = [] {
    Choice c;
    c.isa = chooseIsa(std::getenv("ORCHARD_PCP_ISA"), isaAvailable(Isa::kAvx2) ? Isa::kAvx2 : Isa::kBaseline, c.why);
    return c;
  }();
  return choice;
}

std::atomic<const stages::fast::Kernels*>& active() {
  static std::atomic<const stages::fast::Kernels*> table{&tableOf(firstChoice().isa)};
  return table;
}

}  // namespace

const char* isaName(Isa isa) { return isa == Isa::kAvx2 ? "avx2" : "baseline"; }

bool parseIsa(const std::string& name, Isa& isa) {
  if (name == "baseline") {
    isa = Isa::kBaseline;
    return true;
  }
  if (name == "avx2") {
    isa = Isa::kAvx2;
    return true;
  }
  return false;
}

bool isaAvailable(Isa isa) {
  static const bool avx2 = cpuHasAvx2();
  return isa == Isa::kBaseline || avx2;
}

std::vector<Isa> availableIsas() {
  std::vector<Isa> out{Isa::kBaseline};
  if (isaAvailable(Isa::kAvx2)) out.push_back(Isa::kAvx2);
  return out;
}

Isa chooseIsa(const char* env_value, Isa best, std::string& why) {
  const std::string best_why = std::string(isaName(best)) + " (the best this CPU and build support)";
  if (env_value == nullptr || *env_value == '\0') {
    why = best_why;
    return best;
  }
  const std::string asked = env_value;
  Isa isa;
  if (!parseIsa(asked, isa)) {
    why = best_why + "; ORCHARD_PCP_ISA=" + asked + " ignored: not baseline or avx2";
    return best;
  }
  if (isa == Isa::kAvx2 && best != Isa::kAvx2) {
    why = "baseline (ORCHARD_PCP_ISA=avx2, but this CPU or build has no AVX2 + FMA)";
    return Isa::kBaseline;
  }
  why = std::string(isaName(isa)) + " (ORCHARD_PCP_ISA=" + asked + ")";
  return isa;
}

Isa activeIsa() {
  return active().load(std::memory_order_acquire) == &stages::fast::portableKernels() ? Isa::kBaseline : Isa::kAvx2;
}

const std::string& isaChoice() { return firstChoice().why; }

bool useIsa(Isa isa) {
  if (!isaAvailable(isa)) return false;
  active().store(&tableOf(isa), std::memory_order_release);
  return true;
}

namespace stages {
namespace fast {

const Kernels& kernels() { return *active().load(std::memory_order_acquire); }

}  // namespace fast
}  // namespace stages
}  // namespace orchard_pcp
