#pragma once
// Training-image augmentation for the image policies: random small rigid moves of the picture.
//
// Why: the hand camera only ever sees the sign from the demonstrated poses. A perturbed start or a push
// turns the hand by a few degrees, which moves the sign by several pixels in the 64x64 view -- inputs the
// CNN never saw, on which it chose the wrong task (measured in the multi-task driver). Shifting and turning
// the training pictures (same x_c, same velocity label) teaches the trunk that the sign's identity, not its
// place in the picture, is what matters; where the hand is comes from x_c.
//
// Each copy of an image is warped by one similarity transform about the image centre: a rotation uniform
// in [-max_rotation_deg, max_rotation_deg] and a translation uniform in [-max_shift, max_shift] pixels per
// axis, bilinear, the border replicated (the view beyond the frame is the scene around the sign, not black).
// Deterministic for a seed.
//
// Defined in the target andp_images (installed andp::images), which links OpenCV; the learner andp does not.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "andp/core/grey_image.hpp"
#include "common/config_json.hpp"

namespace andp {

struct ImageAugmentationConfig {
  int copies = 0;                 // augmented copies per training sample (0 = off)
  double max_shift = 4.0;         // pixels of the image being warped
  double max_rotation_deg = 3.0;  // degrees
  uint64_t seed = 1;
};
ANDP_CONFIG_JSON(ImageAugmentationConfig, copies, max_shift, max_rotation_deg, seed)

// Throws std::invalid_argument on copies < 0, a negative or non-finite shift or rotation.
void validate(const ImageAugmentationConfig& config);

// One random warp of `src` drawn from `rng` into `dst`, a picture of the same size (resized; rows
// contiguous). Throws std::invalid_argument on an empty picture.
void random_rigid_warp(const GreyImage& src, const ImageAugmentationConfig& config, std::mt19937_64& rng,
                       GreyPicture& dst);

}  // namespace andp
