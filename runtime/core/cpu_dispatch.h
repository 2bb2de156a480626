// Hot kernels compiled twice: for the x86-64 baseline and for x86-64-v3 (AVX2,
// BMI, POPCNT), picked once at load time by the CPU (an ifunc). Both clones run
// the same IEEE operations in the same order (the build never contracts mul and
// add into FMA), so results are bit-identical on every CPU; only speed differs.
// The clones are picked by an ifunc, which needs ELF and glibc; elsewhere the
// kernels are compiled once, for the build's target.
#pragma once

#include <cstdint>  // defines __GLIBC__ where glibc is the C library

#if defined(__x86_64__) && defined(__linux__) && defined(__GLIBC__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(EXG_NO_CPU_DISPATCH)
#define EXG_HOT_KERNEL __attribute__((target_clones("default", "arch=x86-64-v3")))
#else
#define EXG_HOT_KERNEL
#endif
