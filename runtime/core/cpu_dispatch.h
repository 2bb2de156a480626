// Hot kernels compiled twice, for the x86-64 baseline and for an AVX2-class
// CPU (AVX2, FMA, BMI1/2, POPCNT), and picked at run time from a CPU check.
// No loader-time resolver (ifunc / target_clones): those run during dynamic
// relocation, before a sanitizer runtime (TSan, MSan) is up, and crash a host's
// sanitizer build before main. Both forms run the same IEEE operations in the
// same order (the build never contracts mul and add into FMA), so results are
// bit-identical on every CPU; only speed differs.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(EXG_NO_CPU_DISPATCH)
#define EXG_CPU_DISPATCH 1
#endif

// A region of code (every function in it, template instantiations and lambdas
// included) compiled for a wider target: GCC's push_options / target pragmas,
// or clang's attribute pragma, which the fuzz build uses.
#if defined(__clang__)
#define EXG_TARGET_BEGIN_AVX2 _Pragma("clang attribute push (__attribute__((target(\"avx2,fma\"))), apply_to = function)")
#define EXG_TARGET_BEGIN_AVX512 \
  _Pragma("clang attribute push (__attribute__((target(\"avx512f,fma\"))), apply_to = function)")
#define EXG_TARGET_BEGIN_HOT \
  _Pragma("clang attribute push (__attribute__((target(\"avx2,fma,bmi,bmi2,popcnt\"))), apply_to = function)")
#define EXG_TARGET_END _Pragma("clang attribute pop")
#else
#define EXG_TARGET_BEGIN_AVX2 _Pragma("GCC push_options") _Pragma("GCC target(\"avx2,fma\")")
#define EXG_TARGET_BEGIN_AVX512 _Pragma("GCC push_options") _Pragma("GCC target(\"avx512f,fma\")")
#define EXG_TARGET_BEGIN_HOT _Pragma("GCC push_options") _Pragma("GCC target(\"avx2,fma,bmi,bmi2,popcnt\")")
#define EXG_TARGET_END _Pragma("GCC pop_options")
#endif

#include <atomic>

namespace exg {

// A family of kernel forms (0 = baseline, higher = wider), picked from the
// CPU's level on first use. Tests lower it to run every form on one CPU.
class KernelLevel {
 public:
  explicit constexpr KernelLevel(int (*cpu_level)()) : cpu_level_(cpu_level) {}
  int get() {
    int level = level_.load(std::memory_order_relaxed);
    if (level < 0) {  // every thread computes the same value: relaxed is enough
      level = cpu_level_();
      level_.store(level, std::memory_order_relaxed);
    }
    return level;
  }
  // Capped by the CPU's level; -1 restores it.
  void set(int level) {
    const int cpu = cpu_level_();
    level_.store(level < 0 ? cpu : (level < cpu ? level : cpu), std::memory_order_relaxed);
  }

 private:
  int (*cpu_level_)();
  std::atomic<int> level_{-1};
};

// The form hot kernels use: 1 = the AVX2-class form (EXG_TARGET_BEGIN_HOT),
// 0 = baseline. The CPU's own level unless a test lowered it.
int hot_kernel_level();
// Tests run both forms on one CPU: level is capped by what the CPU has; -1
// restores the CPU's level.
void set_hot_kernel_level(int level);

}  // namespace exg
