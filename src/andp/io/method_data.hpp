#pragma once
// The data of one fit from prepared demonstrations, for a state model or an image model: the one place
// that decides what an image model trains on (the CLI's `andp train` and the Python `train_demos` call it).
// Defined in the target andp_images (installed andp::images): it loads pictures with OpenCV.
#include <optional>

#include "andp/data/image_dataset.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/image_learner.hpp"

namespace andp {

// images == std::nullopt: a state model's data, x = data.x (all d state rows), xdot, attractor as prepared.
// Otherwise an image model's: the demos' `image` column loaded with *images (load_images, aligned with the
// trimmed samples) and converted to the network's size image.cnn.height x image.cnn.width (network_pixels),
// and x = the controlled rows x_c only (the network sees [pixels; x_c]; x_nc is not an input).
// Throws what load_images throws (no image column, a missing or malformed picture, named with the file).
MethodData method_data_for(const PreparedData& data, const std::optional<ImageLoadConfig>& images,
                           const ImageLearnerConfig& image);

}  // namespace andp
