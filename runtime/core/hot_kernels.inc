// Compiles the kernels of EXG_KERNEL_FILE twice, as namespaces kernel_base
// (x86-64 baseline) and kernel_hot (EXG_TARGET_BEGIN_HOT; the baseline again
// without CPU dispatch), for the includer to pick from hot_kernel_level():
//   #define EXG_KERNEL_FILE "generate/patch/search_fast_kernels.inc"
//   #include "core/hot_kernels.inc"
// Include it inside the includer's own (anonymous) namespace.
#ifndef EXG_KERNEL_FILE
#error "define EXG_KERNEL_FILE before including core/hot_kernels.inc"
#endif
namespace kernel_base {
#include EXG_KERNEL_FILE
}  // namespace kernel_base
#ifdef EXG_CPU_DISPATCH
EXG_TARGET_BEGIN_HOT
namespace kernel_hot {
#include EXG_KERNEL_FILE
}  // namespace kernel_hot
EXG_TARGET_END
#else
namespace kernel_hot = kernel_base;
#endif
#undef EXG_KERNEL_FILE
