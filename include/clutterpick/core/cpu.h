#pragma once

namespace clutterpick::core {

// Whether this processor runs the instruction sets of the hand-written kernels: AVX2 (the grasp
// search), and AVX2 with FMA (the network's pass). Asked of the processor once.
bool CpuHasAvx2();
bool CpuHasAvx2Fma();

}  // namespace clutterpick::core
