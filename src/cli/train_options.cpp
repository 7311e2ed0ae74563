#include "train_options.hpp"

#include "andp/core/limits.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/learn/objective.hpp"
#include "option_checks.hpp"

namespace andp::cli {
namespace {

// The option counts' upper bound: far above any sensible run, below int overflow.
constexpr int kMaxCount = 10'000'000;

// The demo file, the model file and the method. Returns the hidden --model option.
CLI::Option* add_file_and_method_options(CLI::App& cmd, TrainOptions& o) {
  cmd.add_option("--demos", o.demos, "Demonstration CSV (docs/demo_format.md)")->required();
  cmd.add_option("-o,--out", o.out, "Model file to write (JSON)")->required();
  std::string model_help;
  for (const auto& m : methods())
    model_help += (model_help.empty() ? "" : "; ") + m.name + ": " + m.description;
  cmd.add_option("--kind", o.kind, model_help)->capture_default_str();
  // -m/--model names a model file in every other command; here it used to be the kind.
  return cmd.add_option("--model", o.kind)->group("");
}

// The state model: its controlled part, attractor, systems and network.
void add_model_options(CLI::App& cmd, TrainOptions& o) {
  cmd.add_option("--controlled-dim", o.controlled_dim,
                 "Number of leading state columns that are controlled (default: all)")
      ->check(CLI::Range(1, kMaxStateDim));
  cmd.add_option("--attractor", o.attractor,
                 "Attractor x* as comma-separated values of the controlled columns (default: mean demo end "
                 "point; pose demos: its orientation is R*)");
  cmd.add_option("--systems", o.learner.num_systems, "Number N of linear systems")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSystems));
  o.state_only.push_back(cmd.add_option("--hidden", o.hidden, "Hidden layer sizes, e.g. --hidden 32 32")
                             ->delimiter(',')
                             ->check(CLI::Range(1, kMaxLayerWidth)));
  cmd.add_option("--eps-fraction", o.learner.eps_fraction,
                 "Floor of the symmetric parts, fraction of the data's rate")
      ->capture_default_str()
      ->check(positive_finite());
  o.andp_only.push_back(
      cmd.add_option("--metric", o.metric,
                     "Lyapunov function of the ANDP: learned (V = e^T P e, P learned with the systems) or "
                     "euclidean (V = |e|^2, the paper's; it cannot follow a demo whose distance to x* grows)")
          ->capture_default_str()
          ->check(CLI::IsMember({"learned", "euclidean"})));
  o.andp_only.push_back(
      cmd.add_option(
             "--corrective-copies", o.learner.corrective_copies,
             "Copies of the data displaced off the demos, their velocity pulled back onto them (0 = off)")
          ->capture_default_str()
          ->check(CLI::Range(0, 16)));
  o.state_only.push_back(cmd.add_option("--activation", o.activation, "relu, tanh, elu or softplus")
                             ->capture_default_str()
                             ->check(CLI::IsMember({"relu", "tanh", "elu", "softplus"})));
  cmd.add_option("--loss-weighting", o.learner.loss_weighting, "inverse_variance or uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"inverse_variance", "uniform"}));
}

// The optimiser, its budget and stopping, the validation split and the seed.
void add_trainer_options(CLI::App& cmd, TrainOptions& o) {
  cmd.add_option("--optimizer", o.trainer.optimizer, "adam, lbfgs or adam+lbfgs")
      ->capture_default_str()
      ->check(CLI::IsMember({"adam", "lbfgs", "adam+lbfgs"}));
  cmd.add_option("--epochs", o.trainer.epochs, "Adam epochs")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd.add_option("--batch", o.trainer.batch_size, "Mini-batch size")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd.add_option("--batch-parts", o.trainer.batch_parts,
                 "Split every batch into this many parts, one per core (the model depends on it, not on the "
                 "cores)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxBatchParts));
  cmd.add_option("--precision", o.precision,
                 "The networks' arithmetic in training: float64 (the reference) or float32 (faster)")
      ->capture_default_str()
      ->check(CLI::IsMember({"float64", "float32"}));
  cmd.add_option("--lr", o.trainer.learning_rate, "Adam learning rate")
      ->capture_default_str()
      ->check(positive_finite());
  cmd.add_option("--weight-decay", o.trainer.weight_decay, "Decoupled weight decay")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd.add_option("--lbfgs-evals", o.trainer.lbfgs_max_evals, "L-BFGS evaluations")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd.add_option("--validation", o.trainer.validation_fraction, "Validation fraction, in [0, 0.9]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  cmd.add_option("--patience", o.trainer.patience, "Early-stopping patience in epochs (0 = off)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd.add_option("--max-seconds", o.trainer.max_seconds, "Wall-clock budget (0 = none)")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd.add_option("--seed", o.trainer.seed, "Seed of the split, shuffling and initialisation")
      ->capture_default_str();
}

// How the demo velocities are estimated from the positions.
void add_velocity_options(CLI::App& cmd, TrainOptions& o) {
  cmd.add_option("--smoothing", o.velocity.smoothing_window,
                 "Moving-average window before differencing (odd)")
      ->capture_default_str()
      ->check(odd_positive());
  cmd.add_flag("--no-trim", o.no_trim, "Keep motionless head/tail samples");
}

// Image models: a demo file with an `image` column (one picture per sample).
void add_image_options(CLI::App& cmd, const std::shared_ptr<TrainOptions>& o) {
  const std::string image_group = "Image models (an 'image' column)";
  cmd.add_flag("--ignore-images", o->ignore_images, "Fit a state model despite an image column")
      ->group(image_group);
  auto image_option = [&](CLI::Option* opt) { o->image_only.push_back(opt->group(image_group)); };
  image_option(cmd.add_option("--image-width", o->image.cnn.width,
                              "Network input width [pixels]: every picture is area-averaged to it")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd.add_option("--image-height", o->image.cnn.height, "Network input height [pixels]")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd.add_option("--image-file-width", o->images.width,
                              "Width every image file must have (0: the first picture's)")
                   ->capture_default_str()
                   ->check(CLI::Range(0, 4096)));
  image_option(cmd.add_option("--image-file-height", o->images.height,
                              "Height every image file must have (0: the first picture's)")
                   ->capture_default_str()
                   ->check(CLI::Range(0, 4096)));
  image_option(cmd.add_option("--image-dir", o->images.base_dir,
                              "Folder the image paths are relative to (default: the demo file's)"));
  image_option(cmd.add_flag("--grey-only", "Refuse colour pictures instead of converting them to grey")
                   ->each([o](const std::string&) { o->images.accept_colour = false; }));
  image_option(
      cmd.add_option("--cnn-channels", o->image.cnn.channels, "Channels of each conv layer, e.g. 5,10")
          ->capture_default_str()
          ->delimiter(',')
          ->check(CLI::Range(1, 1024)));
  image_option(cmd.add_option("--cnn-kernel", o->image.cnn.kernel, "Square conv kernel size")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 64)));
  image_option(cmd.add_option("--cnn-pool", o->image.cnn.pool, "Max-pool window and stride")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd.add_option("--cnn-hidden", o->image.cnn.fc_hidden,
                              "Fully connected head after the conv layers, e.g. 512,256,128,64")
                   ->capture_default_str()
                   ->delimiter(',')
                   ->check(CLI::Range(1, kMaxLayerWidth)));
  image_option(
      cmd.add_option("--xc-scaling", o->image.xc_scaling, "Network's x_c input: isotropic or per_dimension")
          ->capture_default_str()
          ->check(CLI::IsMember({"isotropic", "per_dimension"})));
  image_option(cmd.add_option("--xc-noise", o->image.network_xc_noise,
                              "Std of the noise on the network's copy of x_c (0 = off)")
                   ->capture_default_str()
                   ->check(non_negative_finite()));
}

// Pose demos: position columns and an orientation (rx,ry,rz or qw,qx,qy,qz; docs/demo_format.md).
void add_pose_options(CLI::App& cmd, TrainOptions& o) {
  const std::string pose_group = "Pose demos (orientation columns)";
  cmd.add_option(
         "--orientation", o.orientation,
         "Orientation chart relative to the attractor orientation R*: logmap (rotation vector) or euler "
         "(XYZ angles)")
      ->group(pose_group)
      ->check(CLI::IsMember({"logmap", "euler"}));
  o.pose_only.push_back(
      cmd.add_option("--rotation-scale", o.rotation_scale, "State units per radian of the orientation rows")
          ->group(pose_group)
          ->capture_default_str()
          ->check(positive_finite()));
}

// What is printed while training (never what is trained).
void add_verbosity_options(CLI::App& cmd, TrainOptions& o) {
  auto* quiet = cmd.add_flag("-q,--quiet", o.quiet, "No progress output (the model is the same)");
  cmd.add_flag("-v,--verbose", o.verbose, "A progress line every Adam epoch (the model is the same)")
      ->excludes(quiet);
}

}  // namespace

CLI::Option* add_train_options(CLI::App& cmd, const std::shared_ptr<TrainOptions>& o) {
  CLI::Option* old_kind = add_file_and_method_options(cmd, *o);
  add_model_options(cmd, *o);
  add_trainer_options(cmd, *o);
  add_velocity_options(cmd, *o);
  add_image_options(cmd, o);
  add_pose_options(cmd, *o);
  add_verbosity_options(cmd, *o);
  return old_kind;
}

}  // namespace andp::cli
