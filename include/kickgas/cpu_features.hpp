#pragma once
// Whether this processor runs a kernel chosen at run time (BulkNormalStream, DriftKickDisks:
// each has the same Portable / Avx2 / Avx512 kernels, giving the same numbers).

namespace kickgas {

template <class Kernel>
bool cpu_runs(Kernel kernel) {
#if defined(__x86_64__)
  if (kernel == Kernel::Avx2) return __builtin_cpu_supports("avx2");
  if (kernel == Kernel::Avx512) return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq");
  return kernel == Kernel::Portable;
#else
  return kernel == Kernel::Portable;
#endif
}

}  // namespace kickgas
