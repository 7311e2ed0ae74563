// state_method_data (io/method_data.hpp), in the learner itself: a state model's data needs no pictures, so
// no OpenCV (method_data_for, beside it, is in andp_images).
#include <stdexcept>
#include <string>
#include <utility>

#include "andp/io/method_data.hpp"
#include "andp/learn/learner.hpp"

namespace andp {

MethodData state_method_data(const PreparedData& data) {
  SampleTimes times = sample_times(data.demos);  // demo indices as PreparedData::demo_of_sample numbers them
  if (times.t.size() != data.x.cols())
    throw std::logic_error("state_method_data: the demos hold " + std::to_string(times.t.size()) +
                           " samples, x " + std::to_string(data.x.cols()));
  return {data.x, data.xdot, data.attractor, Mat(), std::move(times.t), std::move(times.demo_of_sample)};
}

}  // namespace andp
