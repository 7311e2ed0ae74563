#pragma once
// Eigen splits the inner dimension of a matrix product into blocks sized from the L1 cache it detects at run
// time, and where the blocks end decides the order in which each output's sum is rounded: the same seed
// would train other bits on a CPU with another L1 (48 KiB on this project's AMD machines, 32 KiB on most
// Intel ones; a 1693-wide layer is blocked at 320 or 253). Every Mlp workspace (so every network: a Cnn's
// holds its head's) and every SEDS fit fixes the sizes to these values, so products block alike everywhere.
#include <cstddef>

namespace andp {

inline constexpr std::ptrdiff_t kGemmL1Bytes = 32 * 1024;
inline constexpr std::ptrdiff_t kGemmL2Bytes = 1024 * 1024;
inline constexpr std::ptrdiff_t kGemmL3Bytes = 32 * 1024 * 1024;

// Sets Eigen's cache sizes (process-wide) to the values above; cheap, idempotent. Done once at program
// start as well (gemm_blocking.cpp), so products outside any network block alike too.
void fix_gemm_blocking();

}  // namespace andp
