// state_method_data (io/method_data.hpp), in the learner itself: a state model's data needs no pictures, so
// no OpenCV (method_data_for, beside it, is in andp_images).
#include <stdexcept>
#include <string>

#include "andp/io/method_data.hpp"

namespace andp {

MethodData state_method_data(const PreparedData& data) {
  Eigen::Index samples = 0;
  for (const auto& demo : data.demos.demos) samples += demo.samples();
  if (samples != data.x.cols())
    throw std::logic_error("state_method_data: the demos hold " + std::to_string(samples) + " samples, x " +
                           std::to_string(data.x.cols()));
  MethodData md{data.x, data.xdot, data.attractor, Mat(), Vec(samples), data.demo_of_sample};
  Eigen::Index column = 0;
  for (const auto& demo : data.demos.demos) {
    md.t.segment(column, demo.samples()) = demo.t;
    column += demo.samples();
  }
  return md;
}

}  // namespace andp
