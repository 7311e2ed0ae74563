#pragma once
// The data of one fit (MethodData: what every method's train reads) and method_data_for, which makes it from
// prepared demonstrations for a state model or an image model: the one place that decides what an image
// model trains on (the CLI's `andp train` and the Python `train_demos` call it). method_data_for is defined
// in the target andp_images (installed andp::images): it loads pictures with OpenCV; state_method_data, in
// the learner, makes a state model's data.
#include <optional>
#include <vector>

#include "andp/data/image_dataset.hpp"
#include "andp/data/prepare.hpp"
#include "andp/learn/image_learner.hpp"

namespace andp {

// The prepared data of one fit.
struct MethodData {
  Mat x;          // d x M states; for image data the d_c x M positions x_c
  Mat xdot;       // d_c x M velocities of the first d_c state entries
  Vec attractor;  // d_c
  Mat pixels;     // image data only: (H*W) x M network pixels (methods/image_input.hpp); empty otherwise
  // The time and the demo of every column, for time-indexed methods (dmp); empty where the caller has no
  // demos (such a method then refuses the data).
  Vec t;
  std::vector<int> demo_of_sample;
};

// The state model's data of prepared demos: x, xdot, attractor and every column's time and demo.
MethodData state_method_data(const PreparedData& data);

// images == std::nullopt: a state model's data, x = data.x (all d state rows), xdot, attractor as prepared.
// Otherwise an image model's: the demos' `image` column loaded with *images (load_images, aligned with the
// trimmed samples) and converted to the network's size image.cnn.height x image.cnn.width (network_pixels),
// and x = the controlled rows x_c only (the network sees [pixels; x_c]; x_nc is not an input).
// Throws what load_images throws (no image column, a missing or malformed picture, named with the file).
MethodData method_data_for(const PreparedData& data, const std::optional<ImageLoadConfig>& images,
                           const ImageLearnerConfig& image);

}  // namespace andp
