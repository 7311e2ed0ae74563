// Contract tests over every registered method (the crocoddyl pattern): whatever methods() holds trains on a
// small set of demos through the registry, writes and reads its model file bit for bit, evaluates its policy
// without allocating, and, where its type claims stability (ANDP, SEDS, LPV-DS), passes its certificate. A
// method added to the registry is tested here without a line of this file changing (a new stable type needs
// its certificate added to the last test).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "andp/allocation_counter.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "andp/methods/andp/andp_model.hpp"

namespace andp {
namespace {

// Three demos of a curved 2-D motion into x* = (0.5, -1): x~(t) = e^{-t} Rot(theta t) x~0 with theta = 1.5,
// 200 samples each at 0.02 s, exact velocities, every sample's time and demo.
MethodData demos() {
  const double starts[3][2] = {{-6, 5}, {-7, 3}, {-5, 6}};
  const int n = 200;
  const double dt = 0.02, theta = 1.5;
  MethodData d;
  d.attractor = (Vec(2) << 0.5, -1.0).finished();
  d.x.resize(2, 3 * n);
  d.xdot.resize(2, 3 * n);
  d.t.resize(3 * n);
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < n; ++i) {
      const double t = i * dt, c = std::cos(theta * t), s = std::sin(theta * t), e = std::exp(-t);
      const Vec x0 = (Vec(2) << starts[k][0], starts[k][1]).finished();
      const Vec xt = e * (Vec(2) << c * x0[0] - s * x0[1], s * x0[0] + c * x0[1]).finished();
      const Mat a = (Mat(2, 2) << -1.0, -theta, theta, -1.0).finished();  // d/dt x~ = A x~
      d.x.col(k * n + i) = xt + d.attractor;
      d.xdot.col(k * n + i) = a * xt;
      d.t[k * n + i] = t;
      d.demo_of_sample.push_back(k);
    }
  return d;
}

// Small budgets: the contract is about interfaces, not accuracy.
MethodConfig quick_config() {
  MethodConfig c;
  c.trainer.epochs = 10;
  c.trainer.lbfgs_max_evals = 20;
  c.seds.components = 3;
  c.seds.max_evals = 100;
  c.lpvds.max_components = 3;
  c.lpvds.replicates = 2;
  c.lpvds.joint_max_evals = 20;
  return c;
}

std::vector<std::string> state_method_names() {
  std::vector<std::string> names;
  for (const Method& m : methods()) names.push_back(m.name);
  return names;
}

class MethodContract : public ::testing::TestWithParam<std::string> {
 protected:
  static ModelFile train(const std::string& name) {
    const MethodFit fit = find_method(name).train(demos(), quick_config(), nullptr);
    ModelFile f;
    f.model = fit.model;
    return f;
  }
};

TEST_P(MethodContract, TrainsOnStateDemosThroughTheRegistry) {
  const ModelFile f = train(GetParam());
  ASSERT_TRUE(f.model);
  EXPECT_EQ(f.kind(), GetParam());
  EXPECT_FALSE(f.needs_image());
  EXPECT_EQ(f.controlled_dim(), 2);
  EXPECT_TRUE(f.attractor().isApprox(demos().attractor, 1e-12)) << f.attractor().transpose();
}

TEST_P(MethodContract, ModelFileRoundTripIsBitForBit) {
  ModelFile f = train(GetParam());
  // Stamped once: a file without provenance is stamped when written, and a second may pass in between.
  f.provenance = model_to_json(f).at("provenance");
  // The process id keeps two runs of the suite at once (ctest -j, a second build) off each other's file.
  const std::string path =
      ::testing::TempDir() + "contract_" + GetParam() + "_" + std::to_string(::getpid()) + ".json";
  save_model(path, f);
  const ModelFile back = load_model(path);
  std::remove(path.c_str());
  EXPECT_EQ(back.kind(), f.kind());
  EXPECT_EQ(model_to_json(back).dump(), model_to_json(f).dump());
  auto p = f.make_policy(), q = back.make_policy();
  ASSERT_EQ(p->state_dim(), q->state_dim());
  Vec x(p->state_dim()), a(p->controlled_dim()), b(q->controlled_dim());
  for (int i = 0; i < 50; ++i) {
    x = Vec::Random(p->state_dim()) * 8.0;
    p->evaluate(x, a);
    q->evaluate(x, b);
    EXPECT_EQ(a, b) << "at " << x.transpose();
  }
}

TEST_P(MethodContract, PolicyEvaluationDoesNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  const ModelFile f = train(GetParam());
  auto p = f.make_policy();
  Vec x = Vec::Constant(p->state_dim(), 1.5), v(p->controlled_dim());
  p->evaluate(x, v);  // any lazy set-up happens here
  const std::size_t n = test::count_allocations([&] {
    for (int i = 0; i < 100; ++i) p->evaluate(x, v);
  });
  EXPECT_EQ(n, 0u);
  EXPECT_TRUE(v.allFinite());
}

INSTANTIATE_TEST_SUITE_P(Registry, MethodContract, ::testing::ValuesIn(state_method_names()),
                         [](const auto& info) { return info.param; });

// Not per method: a method whose type claims no stability (BC, a DMP) has nothing to certify, and a skipped
// test would assert nothing. The count guards the type checks themselves.
TEST(MethodContractAll, EveryMethodWhoseTypeClaimsStabilityPassesItsCertificate) {
  StabilityCheckConfig cfg;
  cfg.starts = 100;
  int certified = 0;
  for (const Method& method : methods()) {
    const MethodFit fit = method.train(demos(), quick_config(), nullptr);
    ModelFile f;
    f.model = fit.model;
    std::optional<Certificate> c;
    if (const auto m = f.as<AndpModel>()) c = certify(m, demos().x, cfg);
    if (const auto m = f.as<SedsModel>()) c = certify(m, demos().x, cfg);
    if (const auto m = f.as<LpvdsModel>()) c = certify(m, demos().x, cfg);
    if (!c) continue;
    ++certified;
    EXPECT_TRUE(c->passed) << method.name << ": " << to_text(*c);
  }
  EXPECT_GE(certified, 3);  // andp, seds and lpvds today
}

}  // namespace
}  // namespace andp
