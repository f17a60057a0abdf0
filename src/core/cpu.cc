#include "clutterpick/core/cpu.h"

namespace clutterpick::core {

bool CpuHasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

bool CpuHasAvx2Fma() {
  static const bool has = CpuHasAvx2() && __builtin_cpu_supports("fma");
  return has;
}

bool CpuHasAvx512() {
  static const bool has = CpuHasAvx2Fma() && __builtin_cpu_supports("avx512f");
  return has;
}

}  // namespace clutterpick::core
