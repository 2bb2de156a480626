#include "core/cpu_dispatch.h"

namespace exg {
namespace {

int cpu_hot_level() {
#ifdef EXG_CPU_DISPATCH
  __builtin_cpu_init();  // a plain call, safe at any time (unlike a resolver)
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
      __builtin_cpu_supports("bmi2") && __builtin_cpu_supports("popcnt"))
    return 1;
#endif
  return 0;
}

KernelLevel g_hot_level(cpu_hot_level);

}  // namespace

int hot_kernel_level() { return g_hot_level.get(); }
void set_hot_kernel_level(int level) { g_hot_level.set(level); }

}  // namespace exg
