#pragma once

namespace clutterpick::core {

// Whether this processor runs the instruction sets of the hand-written kernels: AVX2 (the grasp
// search), and AVX2 with FMA or AVX-512 (the network's pass). Asked of the processor once.
bool CpuHasAvx2();
bool CpuHasAvx2Fma();
bool CpuHasAvx512();

}  // namespace clutterpick::core
