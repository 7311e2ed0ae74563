#include "andp/data/prepare.hpp"

#include <algorithm>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace andp {
namespace {

std::string number(double v) {
  std::ostringstream os;
  os << std::setprecision(3) << v;
  return os.str();
}

void check_scale_and_ends(const DemoSet& demos, int dc, const Vec& attractor,
                          std::vector<std::string>* warnings) {
  if (demos.demos.empty()) return;  // the steps below name this
  Vec lo = Vec::Constant(dc, std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& demo : demos.demos) {
    if (demo.x.rows() < dc || demo.x.cols() == 0) return;  // the steps below name this
    lo = lo.cwiseMin(demo.x.topRows(dc).rowwise().minCoeff());
    hi = hi.cwiseMax(demo.x.topRows(dc).rowwise().maxCoeff());
  }
  const double range = (hi - lo).maxCoeff(), extent = (hi - lo).norm();
  const std::string source = demos.source.empty() ? "the demos" : demos.source;
  if (range < kMinDataExtent || range > kMaxDataExtent)
    throw std::invalid_argument(source + ": the controlled coordinates span " + number(range) +
                                " (largest range of one coordinate); the learners are tested on spans from " +
                                number(kMinDataExtent) + " to " + number(kMaxDataExtent) +
                                ": rescale the data (e.g. other units) before training");
  // The demos' ends against their coordinate-wise median (one stray demo cannot move it, as it moves the
  // mean), and the attractor against the same.
  const int n = static_cast<int>(demos.demos.size());
  Vec median(dc);
  std::vector<double> column(n);
  for (int k = 0; k < dc; ++k) {
    for (int i = 0; i < n; ++i) column[i] = demos.demos[i].x(k, demos.demos[i].x.cols() - 1);
    std::nth_element(column.begin(), column.begin() + n / 2, column.end());
    median[k] = column[n / 2];
  }
  const auto share = [&](double off) {
    return number(off) + ", " + number(100 * off / extent) + " % of the data's extent " + number(extent) +
           " (more than " + number(100 * kEndPointSpread) + " %)";
  };
  for (const auto& demo : demos.demos) {
    const double off = (demo.x.col(demo.x.cols() - 1).head(dc) - median).norm();
    if (off > kEndPointSpread * extent)
      warnings->push_back("demo " + std::to_string(demo.id) + " ends " + share(off) +
                          " from where the demos end (their median end point): the demos may not share one "
                          "goal (check that demo, or give the attractor)");
  }
  const double attractor_off = (attractor - median).norm();
  if (attractor_off > kEndPointSpread * extent)
    warnings->push_back("the attractor is " + share(attractor_off) +
                        " from where the demos end (their median end point)");
}

}  // namespace

PreparedData prepare(DemoSet demos, int controlled_dim, const std::optional<VelocityConfig>& velocity,
                     const std::optional<Vec>& attractor) {
  PreparedData p;
  if (attractor) {
    if (attractor->size() != controlled_dim)
      throw std::invalid_argument("prepare: the attractor has " + std::to_string(attractor->size()) +
                                  " entries, the controlled part " + std::to_string(controlled_dim));
    p.attractor = *attractor;
  } else {
    p.attractor = mean_final_point(demos, controlled_dim);  // before trimming: the recorded ends
  }
  check_scale_and_ends(demos, controlled_dim, p.attractor, &p.warnings);
  if (velocity) estimate_velocities(demos, controlled_dim, *velocity);
  TrainingData stacked = stack(demos, controlled_dim);
  p.x = std::move(stacked.x);
  p.xdot = std::move(stacked.xdot);
  p.demo_of_sample = std::move(stacked.demo_of_sample);
  p.demos = std::move(demos);
  return p;
}

}  // namespace andp
