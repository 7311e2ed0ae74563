// Deterministic training across machines. Eigen blocks a product's inner dimension by the L1 cache size it
// detects, so without andp::fix_gemm_blocking the same seed trains other bits on a CPU with another L1. Here:
// the hazard is real in this build, training does not depend on the cache sizes Eigen was told before, and
// in the results build (GCC 12.2, -march=x86-64-v3, Release) a trained model and a paper-size CNN gradient
// have the exact bits recorded below (on a 2-core AMD EPYC VM, L1d 48 KiB, AVX-512): a CI machine with
// another CPU checks them again. A deliberate change of the learner changes them: record the new values.
#include "andp/core/gemm_blocking.hpp"

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "andp/core/cnn.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/learn/learner.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {
namespace {

// FNV-1a over the bytes of the doubles: equal hashes mean equal bits.
std::string bits_hash(const double* v, std::ptrdiff_t n) {
  std::uint64_t h = 14695981039346656037ull;
  const auto* bytes = reinterpret_cast<const unsigned char*>(v);
  for (std::ptrdiff_t i = 0; i < n * static_cast<std::ptrdiff_t>(sizeof(double)); ++i)
    h = (h ^ bytes[i]) * 1099511628211ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Mat random_matrix(int rows, int cols, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat m(rows, cols);
  for (int c = 0; c < cols; ++c)
    for (int r = 0; r < rows; ++r) m(r, c) = u(rng);
  return m;
}

TrainingData sine_data(Vec* attractor, SampleTimes* times) {
  ShapeConfig sc;
  sc.name = "sine";
  sc.samples = 200;
  DemoSet set = make_synthetic_shape(sc);
  *attractor = mean_final_point(set, 2);
  estimate_velocities(set, 2, VelocityConfig{});
  *times = sample_times(set);
  return stack(set, 2);
}

// An ANDP whose second layer is 300 wide: its products have an inner dimension that Eigen blocks.
Learned<AndpModel> train_wide_andp() {
  Vec attractor;
  SampleTimes times;
  const TrainingData td = sine_data(&attractor, &times);
  LearnerConfig lc;
  lc.hidden = {300, 16};
  TrainerConfig tc;
  tc.epochs = 5;
  tc.lbfgs_max_evals = 10;
  tc.checkpoint_every = 0;
  return train_andp(td.x, td.xdot, attractor, lc, tc, nullptr, times);
}

void set_cache_sizes(std::ptrdiff_t l1) { Eigen::setCpuCacheSizes(l1, 8 * l1, 64 * l1); }

TEST(GemmBlocking, ProductBitsDependOnTheCacheSizesEigenIsGiven) {
  // The precondition of the fix: an inner dimension of 1693 (the paper CNN's head) blocked for an 8 KiB and
  // for a 64 KiB L1 rounds differently. If this ever stops holding, the fix is moot, not wrong.
  const Mat a = random_matrix(64, 1693, 1), b = random_matrix(1693, 64, 2);
  set_cache_sizes(8 * 1024);
  const Mat small_l1 = a * b;
  set_cache_sizes(64 * 1024);
  const Mat large_l1 = a * b;
  fix_gemm_blocking();
  EXPECT_NE(bits_hash(small_l1.data(), small_l1.size()), bits_hash(large_l1.data(), large_l1.size()));
  EXPECT_LT((small_l1 - large_l1).cwiseAbs().maxCoeff(), 1e-10);  // rounding only
}

TEST(GemmBlocking, TrainingIgnoresTheDetectedCacheSizes) {
  set_cache_sizes(8 * 1024);  // as if the CPU had a tiny L1 ...
  const auto a = train_wide_andp();
  set_cache_sizes(64 * 1024);  // ... or a large one
  const auto b = train_wide_andp();
  EXPECT_EQ(bits_hash(a.model->params().data(), a.model->params().size()),
            bits_hash(b.model->params().data(), b.model->params().size()));
  // SEDS too: its EM and likelihood sums run over all 800 samples, outside any network.
  Vec attractor;
  SampleTimes times;
  const TrainingData td = sine_data(&attractor, &times);
  SedsConfig sc;
  sc.max_evals = 50;
  set_cache_sizes(8 * 1024);
  const SedsModel sa = SedsModel::fit(td.x, td.xdot, attractor, sc, nullptr);
  set_cache_sizes(64 * 1024);
  const SedsModel sb = SedsModel::fit(td.x, td.xdot, attractor, sc, nullptr);
  EXPECT_EQ(sa.to_json().dump(), sb.to_json().dump());
  std::ptrdiff_t l1 = 0, l2 = 0, l3 = 0;
  Eigen::internal::manage_caching_sizes(Eigen::GetAction, &l1, &l2, &l3);
  EXPECT_EQ(l1, kGemmL1Bytes);
  EXPECT_EQ(l2, kGemmL2Bytes);
  EXPECT_EQ(l3, kGemmL3Bytes);
}

// The results build, whose bits the committed results/ come from.
bool is_results_build() {
  const std::string build = ANDP_BUILD_DESCRIPTION;
  return build.rfind("GNU 12.2.0, Release,", 0) == 0 && build.find("arch=x86-64-v3") != std::string::npos &&
         build.find("-fsanitize") == std::string::npos;
}

TEST(GemmBlocking, ResultsBuildTrainsTheRecordedBits) {
  if (!is_results_build())
    GTEST_SKIP() << "the recorded bits are those of GCC 12.2.0, Release, arch=x86-64-v3; this is "
                 << ANDP_BUILD_DESCRIPTION;
  const auto m = train_wide_andp();
  EXPECT_EQ(bits_hash(m.model->params().data(), m.model->params().size()), "af9e6f42916539fc")
      << "the ANDP trained with the seed 1 has other bits than on the machine that recorded this value";

  // One forward and backward pass of the paper-size CNN (1693-wide head input) on a batch of 8.
  const Cnn cnn(CnnConfig{});
  Vec params(cnn.num_params());
  std::mt19937_64 rng(7);
  cnn.init_params(params.data(), rng);
  Mat in = random_matrix(cnn.input_dim(), 8, 3);
  in.topRows(64 * 64) = (in.topRows(64 * 64).array() + 1.0) * 127.5;
  auto ws = cnn.make_workspace(8);
  Mat out(cnn.output_dim(), 8);
  cnn.forward(params.data(), in, *ws, out);
  Vec grad = Vec::Zero(cnn.num_params());
  cnn.backward(params.data(), random_matrix(cnn.output_dim(), 8, 4), *ws, grad.data());
  EXPECT_EQ(bits_hash(out.data(), out.size()), "213f32d4c33430d2");
  EXPECT_EQ(bits_hash(grad.data(), grad.size()), "1d0dcc6b6acdd986");
}

}  // namespace
}  // namespace andp
