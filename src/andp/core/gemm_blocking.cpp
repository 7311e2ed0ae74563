#include "andp/core/gemm_blocking.hpp"

#include <Eigen/Core>

namespace andp {

void fix_gemm_blocking() { Eigen::setCpuCacheSizes(kGemmL1Bytes, kGemmL2Bytes, kGemmL3Bytes); }

namespace {
// At program (or Python module) start, before any product: a product made before the first network
// workspace (SEDS's, the data preparation's) must block alike in every process too, or a job's bits would
// depend on which jobs ran before it in the same process (a sharded run would differ from a single one).
// This file is linked wherever a network is (Mlp and SEDS call fix_gemm_blocking).
[[maybe_unused]] const bool kFixedAtStart = (fix_gemm_blocking(), true);
}  // namespace

}  // namespace andp
