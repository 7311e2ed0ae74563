#pragma once
// The options of `andp train`: what a user sets (TrainOptions) and the CLI11 declarations that fill it.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/learn/image_learner.hpp"
#include "andp/learn/learner.hpp"

namespace andp::cli {

struct TrainOptions {
  std::string demos, out, kind = "andp", attractor, activation = "relu", precision = "float64";
  int controlled_dim = 0;
  std::vector<int> hidden;
  LearnerConfig learner;
  TrainerConfig trainer;
  VelocityConfig velocity;
  bool no_trim = false, quiet = false, verbose = false;
  // Image models (a demo file with an `image` column).
  bool ignore_images = false;
  ImageLearnerConfig image;  // cnn size and layers, x_c scaling and noise; N, eps, weighting from above
  ImageLoadConfig images = default_image_load();
  // Pose demos: "logmap" or "euler" (empty: no orientation chart).
  std::string orientation;
  double rotation_scale = 1.0;
  // Options that only one kind of model reads: given for the other, they are refused.
  std::vector<CLI::Option*> image_only, state_only, pose_only, andp_only;
  std::string metric = "learned";  // --metric: "learned" or "euclidean"

  static ImageLoadConfig default_image_load() {
    ImageLoadConfig c;
    c.width = c.height = 0;  // every picture the size of the first (the network resizes them)
    return c;
  }
};

// Adds the options of `andp train` to `cmd`, in the order --help lists them, filling `*o`. Returns the
// hidden --model option: the command refuses it, naming --kind.
CLI::Option* add_train_options(CLI::App& cmd, const std::shared_ptr<TrainOptions>& o);

}  // namespace andp::cli
