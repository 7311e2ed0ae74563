// Image ANDP and the plain-CNN baseline on a reduced synthetic multi-task problem: three demonstrations that
// start at the same point and differ only by the "sign" image shown (a linear DS each: straight in,
// spiralling anticlockwise, spiralling clockwise). The trained image ANDP must pass its certificate, converge
// from every start with every sign, and identify each sign's task by DTW.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "andp/allocation_counter.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/io/model_io.hpp"
#include "andp/learn/image_learner.hpp"
#include "andp/methods/andp/image_policy.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "scratch_dir.hpp"

namespace andp {
namespace {

constexpr int kSize = 14;

// Sign k: a bar pattern (vertical, horizontal, diagonal) in [0, 1] grey.
Vec sign_image(int k) {
  Vec img = Vec::Constant(kSize * kSize, 0.2);
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      const bool on = k == 0 ? (c >= 5 && c <= 8) : k == 1 ? (r >= 5 && r <= 8) : std::abs(r - c) <= 1;
      if (on) img[r * kSize + c] = 0.9;
    }
  return img;
}

Mat rotation(double a) {
  Mat r(2, 2);
  r << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return r;
}

struct Problem {
  std::vector<Mat> demos;  // 2 x T
  Mat xc, xdot, pixels;
  Vec attractor = Vec::Zero(2);
};

Problem make_problem() {
  Problem p;
  const double angles[3] = {0.0, 1.0, -1.0};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  const int steps = 250;
  const double dt = 0.01;
  std::vector<Vec> xs, vs, ims;
  for (int k = 0; k < 3; ++k) {
    const Mat a = 2.0 * rotation(angles[k]);
    Mat demo(2, steps);
    Vec x(2);
    x << 1.0, 0.0;
    for (int s = 0; s < steps; ++s) {
      demo.col(s) = x;
      const Vec v = a * (p.attractor - x);
      if (s % 2 == 0) {
        xs.push_back(x);
        vs.push_back(v);
        Vec im = sign_image(k);
        for (int i = 0; i < im.size(); ++i) im[i] += noise(rng);  // camera noise
        ims.push_back(im);
      }
      x += dt * v;
    }
    p.demos.push_back(demo);
  }
  const int m = static_cast<int>(xs.size());
  p.xc.resize(2, m);
  p.xdot.resize(2, m);
  p.pixels.resize(kSize * kSize, m);
  for (int s = 0; s < m; ++s) {
    p.xc.col(s) = xs[s];
    p.xdot.col(s) = vs[s];
    p.pixels.col(s) = ims[s];
  }
  return p;
}

ImageLearnerConfig small_learner() {
  ImageLearnerConfig lc;
  lc.cnn = small_cnn_config(2, 4);
  lc.cnn.fc_hidden = {32};
  lc.num_systems = 4;
  lc.seed = 2;
  return lc;
}

TrainerConfig small_trainer() {
  TrainerConfig tc;
  tc.optimizer = "adam";
  tc.epochs = 400;
  tc.batch_size = 32;
  tc.learning_rate = 5e-3;
  tc.weight_decay = 1e-4;
  tc.validation_fraction = 0;
  tc.patience = 0;
  tc.checkpoint_every = 0;
  return tc;
}

// Trained once for all tests of this file.
const Learned<AndpModel>& trained_andp() {
  static const Learned<AndpModel> learned = [] {
    const Problem p = make_problem();
    return train_image_andp(p.xc, p.pixels, p.xdot, p.attractor, small_learner(), small_trainer(), nullptr);
  }();
  return learned;
}

TEST(ImageAndp, HeadSplitMatchesTheFullNetwork) {
  const auto& model = *trained_andp().model;
  AndpImagePolicy policy(trained_andp().model);
  AndpWorkspace ws(model, 1);
  Vec x(2), v(2);
  x << 0.3, -0.4;
  for (int k = 0; k < 3; ++k) {
    const Vec img = sign_image(k);
    policy.set_image_pixels(img);
    policy.evaluate(x, v);
    const Mat in = image_network_input(img, x);
    model.forward(x, in, ws);
    EXPECT_LT((v - ws.velocity.col(0)).norm(), 1e-12 * (1 + v.norm()));
  }
}

TEST(ImageAndp, PassesCertificateConvergesAndIdentifiesEveryTask) {
  const auto& learned = trained_andp();
  const Problem p = make_problem();
  const MatrixCertificate mc = certify_matrices(*learned.model);
  ASSERT_TRUE(mc.positive_definite);
  EXPECT_GT(mc.mu, 0.0);
  AndpImagePolicy policy(learned.model);
  Mat box(2, p.xc.cols());
  box = p.xc;
  for (int k = 0; k < 3; ++k) {
    FixedImageField field(policy, sign_image(k));
    StabilityCheckConfig sc;
    sc.starts = 60;
    sc.dt = 0.5 * mc.euler_step_bound;
    sc.horizon = 20.0 / mc.mu;
    sc.max_steps = 20000;
    sc.seed = 5 + k;
    const StabilityCheck check = check_stability(field, box, p.attractor, sc);
    EXPECT_EQ(check.converged, sc.starts) << "sign " << k;
    EXPECT_EQ(check.monotone, sc.starts) << "sign " << k;
    // Identification: the rollout from the common start is closest (DTW/N) to that sign's demo.
    RolloutConfig rc;
    rc.dt = 0.01;
    rc.max_steps = 400;
    const Rollout r = rollout(field, p.demos[k].col(0), rc);
    std::vector<double> d;
    for (const auto& demo : p.demos) d.push_back(metrics::dtw_per_point(r.x, demo));
    EXPECT_EQ(std::min_element(d.begin(), d.end()) - d.begin(), k)
        << "sign " << k << ": DTW/N " << d[0] << " " << d[1] << " " << d[2];
    EXPECT_LT(d[k], 0.05) << "sign " << k;
    EXPECT_LT((r.x.col(r.x.cols() - 1) - p.attractor).norm(), 0.02) << "sign " << k;
  }
}

TEST(ImageAndp, CertifyRunsTheRolloutsOnTheGivenImagePolicy) {
  // certify(model, policy, ...) -- what `andp check --image` and the multi-task driver call -- gives the
  // matrix part of the model and rollouts of the field with that picture fixed.
  const auto& learned = trained_andp();
  const Problem p = make_problem();
  AndpImagePolicy policy(learned.model);
  FixedImageField field(policy, sign_image(1));
  StabilityCheckConfig sc;
  sc.starts = 40;
  const Certificate c = certify(*learned.model, field, p.xc, sc);
  EXPECT_TRUE(c.passed) << to_text(c);
  EXPECT_EQ(c.empirical.starts, 40);
  EXPECT_EQ(c.matrices.lambda_min_sym, certify_matrices(*learned.model).lambda_min_sym);
  // A field of another dimension is refused.
  Mat xc3 = Mat::Zero(3, 4);
  class ThreeD final : public VelocityField {
   public:
    int state_dim() const override { return 3; }
    int controlled_dim() const override { return 3; }
    void evaluate(const ConstVecRef&, VecRef v) override { v.setZero(); }
    Vec attractor() const override { return Vec::Zero(3); }
  } three;
  EXPECT_THROW(certify(*learned.model, three, xc3, sc), std::invalid_argument);
}

TEST(ImageAndp, EvaluateAndSetImageDoNotAllocate) {
  ANDP_SKIP_UNLESS_COUNTING_ALLOCATIONS();
  AndpImagePolicy policy(trained_andp().model);
  const Vec img = sign_image(1);
  Vec x(2), v(2);
  x << 0.5, 0.5;
  const GreyPicture grey{kSize, kSize, std::vector<std::uint8_t>(kSize * kSize, 100)};
  // A camera picture of another size is area-averaged to the network's: the scratch is sized once.
  const GreyPicture big{2 * kSize, 2 * kSize, std::vector<std::uint8_t>(4 * kSize * kSize, 100)};
  policy.set_image(big.view());
  policy.set_image(grey.view());
  policy.evaluate(x, v);  // warm up
  const auto allocs = test::count_allocations([&] {
    for (int k = 0; k < 50; ++k) {
      policy.set_image_pixels(img);
      policy.set_image(grey.view());
      policy.evaluate(x, v);
      policy.set_image(big.view());
      policy.evaluate(x, v);
    }
  });
  EXPECT_EQ(allocs, 0u);
}

TEST(ImageAndp, BadInputThrows) {
  AndpImagePolicy policy(trained_andp().model);
  Vec x(2), v(2);
  x.setZero();
  EXPECT_THROW(policy.evaluate(x, v), std::logic_error);  // no image yet
  EXPECT_THROW(policy.set_image_pixels(Vec::Zero(5)), std::invalid_argument);
  Vec nan_img = sign_image(0);
  nan_img[3] = std::nan("");
  EXPECT_THROW(policy.set_image_pixels(nan_img), std::invalid_argument);
  EXPECT_THROW(policy.set_image(GreyImage{}), std::invalid_argument);
  const std::vector<std::uint8_t> bytes(kSize * kSize, 3);
  EXPECT_THROW(policy.set_image(GreyImage{bytes.data(), kSize, kSize, kSize - 1}), std::invalid_argument);
  policy.set_image_pixels(sign_image(0));
  EXPECT_THROW(policy.evaluate(Vec::Zero(3), v), std::invalid_argument);
  const Problem p = make_problem();
  EXPECT_THROW(train_image_andp(p.xc, p.pixels.topRows(10), p.xdot, p.attractor, small_learner(),
                                small_trainer(), nullptr),
               std::invalid_argument);
  Mat bad = p.xdot;
  bad(0, 3) = std::nan("");
  EXPECT_THROW(train_image_andp(p.xc, p.pixels, bad, p.attractor, small_learner(), small_trainer(), nullptr),
               std::invalid_argument);
  // A state ANDP is not an image policy.
  MlpConfig mc;
  mc.layers = {2, 4, 3};
  AndpConfig ac;
  ac.num_systems = 3;
  auto state_model = std::make_shared<AndpModel>(ac, std::make_unique<Mlp>(mc), Vec::Zero(2));
  EXPECT_THROW(AndpImagePolicy{state_model}, std::invalid_argument);
}

// One sign, one demo whose distance to the attractor grows for a while: p(s) = (1 - s, 0.4 sin(3 pi s)),
// s = 1 - exp(-2 t). Around s = 0.75 the path moves away from x* (e . de/ds > 0), which no ANDP with
// V = |x - x*|^2 can follow; under a metric that weighs the second axis less, the demo is monotone.
Problem make_bump_problem() {
  Problem p;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 0.02);
  const double pi = 3.14159265358979323846, dt = 0.02;
  const int steps = 200;
  Mat demo(2, steps);
  p.xc.resize(2, steps);
  p.xdot.resize(2, steps);
  p.pixels.resize(kSize * kSize, steps);
  for (int k = 0; k < steps; ++k) {
    const double s = 1.0 - std::exp(-2.0 * k * dt), sdot = 2.0 * (1.0 - s);
    demo.col(k) << 1.0 - s, 0.4 * std::sin(3 * pi * s);
    p.xc.col(k) = demo.col(k);
    p.xdot.col(k) << -sdot, 0.4 * 3 * pi * std::cos(3 * pi * s) * sdot;
    Vec im = sign_image(0);
    for (int i = 0; i < im.size(); ++i) im[i] += noise(rng);
    p.pixels.col(k) = im;
  }
  p.demos.push_back(demo);
  return p;
}

TEST(ImageAndp, LearnedMetricFollowsADemoWhoseDistanceToTheAttractorGrows) {
  const Problem p = make_bump_problem();
  const Vec e = p.xc.col(40) - p.attractor;  // s = 0.8: the demo moves away from x*
  ASSERT_GT(e.dot(p.xdot.col(40)), 0.0);
  double loss[2], dtw[2];
  for (const bool metric : {false, true}) {
    ImageLearnerConfig lc = small_learner();
    lc.learned_metric = metric;
    lc.corrective_copies = 0;  // the metric alone
    const auto learned = train_image_andp(p.xc, p.pixels, p.xdot, p.attractor, lc, small_trainer(), nullptr);
    EXPECT_EQ(learned.model->config().learned_metric, metric);
    ASSERT_TRUE(certify_matrices(*learned.model).positive_definite);
    AndpImagePolicy policy(learned.model);
    FixedImageField field(policy, sign_image(0));
    RolloutConfig rc;
    rc.dt = 0.01;
    rc.max_steps = 600;
    const Rollout r = rollout(field, p.demos[0].col(0), rc);
    loss[metric] = learned.result.train_loss;
    dtw[metric] = metrics::dtw_per_point(r.x, p.demos[0]);
  }
  // Measured: training loss 0.087 (Euclidean) vs 0.0005, DTW/N 0.0135 vs 0.0030.
  EXPECT_LT(loss[1], 0.2 * loss[0]) << loss[0] << " " << loss[1];
  EXPECT_LT(dtw[1], 0.5 * dtw[0]) << dtw[0] << " " << dtw[1];
}

TEST(ImageAndp, CorrectiveCopiesAreTheDisplacedSamplesWithTheirOwnPictures) {
  // corrective_copies = 2 trains exactly on add_corrective_samples' positions and velocities, each copy
  // with the picture of the sample it displaces.
  const Problem p = make_problem();
  ImageLearnerConfig lc = small_learner();
  lc.corrective_copies = 2;
  TrainerConfig tc = small_trainer();
  tc.epochs = 3;
  const auto with_copies = train_image_andp(p.xc, p.pixels, p.xdot, p.attractor, lc, tc, nullptr);
  const CorrectiveSamples data =
      add_corrective_samples(p.xc, p.xdot, p.attractor, 2, lc.corrective_noise, lc.corrective_gain, lc.seed);
  Mat pixels(p.pixels.rows(), 3 * p.pixels.cols());
  pixels << p.pixels, p.pixels, p.pixels;
  ImageLearnerConfig plain = lc;
  plain.corrective_copies = 0;
  const auto by_hand = train_image_andp(data.x, pixels, data.xdot, p.attractor, plain, tc, nullptr);
  EXPECT_EQ(with_copies.result.params, by_hand.result.params);
  lc.corrective_copies = 0;
  const auto without = train_image_andp(p.xc, p.pixels, p.xdot, p.attractor, lc, tc, nullptr);
  EXPECT_NE(with_copies.result.params, without.result.params);
}

TEST(ImageBc, TrainsAndFitsTheDemoVelocities) {
  const Problem p = make_problem();
  ImageLearnerConfig lc = small_learner();
  const auto learned = train_image_bc(p.xc, p.pixels, p.xdot, p.attractor, lc, small_trainer(), nullptr);
  EXPECT_LT(learned.result.train_loss, 0.2);  // dimensionless: 1 = an error as large as the velocities
  EXPECT_TRUE(learned.model->needs_image());
  BcImagePolicy policy(learned.model);
  Vec v(2);
  double err = 0, ref = 0;
  for (int s = 0; s < p.xc.cols(); s += 7) {
    policy.set_image_pixels(p.pixels.col(s));
    policy.evaluate(p.xc.col(s), v);
    err += (v - p.xdot.col(s)).squaredNorm();
    ref += p.xdot.col(s).squaredNorm();
  }
  EXPECT_LT(err / ref, 0.2);
}

TEST(ImageModelFiles, RoundTripAndStatePolicyRefusesCnn) {
  const Problem p = make_problem();
  const andp::test::ScratchDir scratch("andp_image_model");
  const std::string dir = scratch.path().string();
  ModelFile a;
  a.model = trained_andp().model;
  save_model(dir + "/andp.json", a);
  TrainerConfig tc = small_trainer();
  tc.epochs = 5;
  ModelFile b;
  b.model = train_image_bc(p.xc, p.pixels, p.xdot, p.attractor, small_learner(), tc, nullptr).model;
  save_model(dir + "/bc.json", b);
  for (const auto* m : {&a, &b}) {
    const ModelFile loaded = load_model(dir + (m == &a ? "/andp.json" : "/bc.json"));
    EXPECT_TRUE(loaded.needs_image());
    try {
      loaded.make_policy();
      ADD_FAILURE() << "make_policy accepted a cnn model";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("camera images"), std::string::npos) << e.what();
    }
    auto original = m->make_image_policy();
    auto copy = loaded.make_image_policy();
    Vec v1(2), v2(2), x(2);
    x << 0.2, 0.7;
    original->set_image_pixels(sign_image(2));
    copy->set_image_pixels(sign_image(2));
    original->evaluate(x, v1);
    copy->evaluate(x, v2);
    EXPECT_EQ(v1, v2);  // bit-exact round trip
  }
  // The image baseline is written as a bc model with a cnn network; files of the former kind "cnn_bc" (its
  // fields under "cnn_bc") still load, to the same policy.
  std::ifstream in(dir + "/bc.json");
  nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("kind"), "bc");
  EXPECT_EQ(j.at("network").at("kind"), "cnn");
  nlohmann::json legacy = j;
  legacy["kind"] = "cnn_bc";
  legacy["cnn_bc"] = legacy.at("bc");
  legacy.erase("bc");
  const ModelFile old = model_from_json(legacy, "legacy.json");
  EXPECT_EQ(old.kind(), "bc");
  auto from_old = old.make_image_policy();
  auto from_new = b.make_image_policy();
  Vec v1(2), v2(2), x(2);
  x << -0.3, 0.4;
  from_old->set_image_pixels(sign_image(1));
  from_new->set_image_pixels(sign_image(1));
  from_old->evaluate(x, v1);
  from_new->evaluate(x, v2);
  EXPECT_EQ(v1, v2);
  // Corrupt file: wrong parameter count names the field.
  j["num_params"] = 3;
  try {
    model_from_json(j, "bc.json");
    ADD_FAILURE() << "accepted a wrong num_params";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("params"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace andp
