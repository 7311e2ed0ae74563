#include <csignal>
#include <iostream>
#include <memory>

#include "andp/core/cnn.hpp"
#include "andp/core/limits.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/method_data.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "andp/learn/learner.hpp"
#include "commands.hpp"
#include "common/eigen_json.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"
#include "demo_columns.hpp"
#include "option_checks.hpp"

namespace andp::cli {
namespace {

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

// Ctrl-C during training: the trainer stops at its next epoch or evaluation and the best model so far is
// saved (stop_reason "interrupted"); a second Ctrl-C ends the program at once.
extern "C" void on_interrupt(int) {
  request_stop();
  std::signal(SIGINT, SIG_DFL);
}

// "<out>.loss.csv" beside the model ("model.json" -> "model.loss.csv").
std::string loss_curve_path(const std::string& model_path) {
  const std::string stem = model_path.size() > 5 && model_path.compare(model_path.size() - 5, 5, ".json") == 0
                               ? model_path.substr(0, model_path.size() - 5)
                               : model_path;
  return stem + ".loss.csv";
}

// Refuses the first option of `options` that was given: `why` says what reads it instead.
void refuse_given(const std::vector<CLI::Option*>& options, const std::string& why) {
  for (const CLI::Option* opt : options)
    if (opt->count() > 0) throw std::runtime_error(opt->get_name() + " " + why);
}

// Pose demos: the orientation block becomes chart rows relative to R* (prepare_pose_demos, as Python's
// train_demos). R* is the orientation in --attractor if given, else the chordal mean of the demos' recorded
// final orientations. Returns the controlled dimension of the result.
int convert_pose_demos(const TrainOptions& o, DemoSet& set, int dc_file, PoseConversion& pc,
                       std::optional<Vec>& attractor) {
  const auto oc = find_orientation_columns(set.state_names, o.demos);
  if (oc && oc->first + oc->count() > dc_file)
    throw std::runtime_error(
        "--controlled-dim " + std::to_string(dc_file) + " leaves the orientation column '" +
        oc->names().back() + "' of " + o.demos + " out of the controlled part: it is state column " +
        std::to_string(oc->first + oc->count()) + ", and the orientation must be controlled");
  PoseOptions options;
  options.chart = o.orientation == "logmap" ? OrientationChart::kRotationVector : OrientationChart::kEulerXyz;
  options.rotation_scale = o.rotation_scale;
  if (!o.attractor.empty()) options.attractor = parse_vector(o.attractor, "--attractor", dc_file);
  PoseDemos pose;
  try {
    pose = prepare_pose_demos(set, dc_file, options);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("--orientation " + o.orientation + ": " + e.what());
  }
  set = std::move(pose.set);
  pc = pose.conversion;
  attractor = pose.attractor;
  return pose.controlled_dim;
}

int run_train(TrainOptions& o) {
  require_distinct_output(o.out, "--out", {o.demos});
  const Method* method = nullptr;
  try {
    method = &find_method(o.kind);
  } catch (const std::invalid_argument&) {
    throw std::runtime_error("--kind must be " + method_names_text() + ", not '" + excerpt(o.kind) + "'");
  }
  DemoSet set = load_demo_csv(o.demos);
  const int dc_file = o.controlled_dim > 0 ? o.controlled_dim : set.state_dim();
  if (dc_file > set.state_dim())
    throw std::runtime_error("--controlled-dim " + std::to_string(dc_file) + " exceeds the " +
                             std::to_string(set.state_dim()) + " state columns of " + o.demos);

  // Orientation columns are never read as Euclidean coordinates.
  std::optional<PoseConversion> pose;
  std::optional<Vec> attractor;
  int dc = dc_file;
  if (o.orientation.empty()) {
    refuse_given(o.pose_only, "applies to pose demos: it needs --orientation logmap|euler");
    refuse_orientation_columns(
        set, "andp train",
        "pass --orientation logmap (or euler) to learn on chart coordinates relative to "
        "the attractor orientation, or rename the columns to fit them as plain state");
    if (!o.attractor.empty()) attractor = parse_vector(o.attractor, "--attractor", dc_file);
  } else {
    pose.emplace();
    dc = convert_pose_demos(o, set, dc_file, *pose, attractor);
  }
  const int d = set.state_dim();

  // An `image` column trains an image model unless --ignore-images.
  if (o.ignore_images && !set.has_image_column)
    throw std::runtime_error("--ignore-images: " + o.demos + " has no column named 'image'");
  const bool image_model = set.has_image_column && !o.ignore_images;
  if (image_model && !method->trains_on_images)
    throw std::runtime_error("--kind " + method->name + " cannot train on images, but " + o.demos +
                             " has an image column: pass --ignore-images to fit " + method->name +
                             " on its state columns");
  if (image_model)
    refuse_given(o.state_only,
                 "sets the state model's network, but " + o.demos +
                     " has an image column, which trains an image model (its head: --cnn-hidden; "
                     "--ignore-images fits a state model)");
  else
    refuse_given(o.image_only, "applies to an image model, but " +
                                   (set.has_image_column ? std::string("--ignore-images fits a state model")
                                                         : o.demos + " has no column named 'image'"));

  if (method->name != "andp") refuse_given(o.andp_only, "applies to --kind andp only");
  // The Lyapunov metric and the corrective copies: one recipe for state and image ANDPs.
  o.learner.learned_metric = o.metric == "learned";
  o.image.learned_metric = o.learner.learned_metric;
  o.image.corrective_copies = o.learner.corrective_copies;
  if (!o.hidden.empty()) o.learner.hidden = o.hidden;
  o.learner.activation = activation_from_string(o.activation);
  o.trainer.precision = nlohmann::json(o.precision).get<Precision>();
  o.image.num_systems = o.learner.num_systems;
  o.image.eps_fraction = o.learner.eps_fraction;
  o.image.loss_weighting = o.learner.loss_weighting;
  o.image.seed = o.trainer.seed;
  if (image_model) {
    // The learner sets these two; set here, the start-up line and the record show the network as trained.
    o.image.cnn.controlled_dim = dc;
    o.image.cnn.outputs = method->name == "bc" ? dc : o.image.num_systems;
    const CnnConfig& cc = o.image.cnn;
    try {
      const Cnn probe(cc);
    } catch (const std::exception& e) {
      throw std::runtime_error("--image-width " + std::to_string(cc.width) + " --image-height " +
                               std::to_string(cc.height) + " --cnn-kernel " + std::to_string(cc.kernel) +
                               " --cnn-pool " + std::to_string(cc.pool) +
                               " --cnn-channels/--cnn-hidden: " + e.what());
    }
  }
  // Verbosity sets only what is printed (print_every is not a training setting): -q, the default and -v
  // train the same model, bit for bit.
  if (o.verbose) o.trainer.print_every = 1;
  o.velocity.trim_motionless = !o.no_trim;
  std::ostream* log = o.quiet ? nullptr : &std::cerr;

  nlohmann::json options = {{"demos", o.demos},
                            {"out", o.out},
                            {"kind", method->name},
                            {"model", image_model ? "image" : "state"},
                            {"controlled_dim", dc},  // the learner's (a quaternion's 4 columns are 3 rows)
                            {"controlled_columns", dc_file},
                            {"attractor", o.attractor.empty() ? "mean demo end point" : o.attractor},
                            {"ignore_images", o.ignore_images},
                            {"orientation", o.orientation.empty() ? "none" : o.orientation},
                            {"rotation_scale", o.rotation_scale},
                            {"velocity", o.velocity}};
  if (image_model) options["images"] = o.images;
  if (log) *log << "[options] " << describe_json(options) << "\n";

  // The attractor (default: the mean recorded end point) is taken before trimming; see prepare().
  const PreparedData data = prepare(set, dc, o.velocity, attractor);
  std::vector<UnusedColumn> unused =
      unused_image_columns(set, image_model, "ignored: --ignore-images fits a state model");
  if (image_model)
    for (int k = dc; k < d; ++k)
      unused.push_back({set.state_names[k], "not controlled: an image model sees the picture and x_c only"});
  report_unused_columns(o.demos, unused);
  if (pose && log) {
    const Eigen::IOFormat row(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
    *log << "[data] " << o.demos << ": orientation " << pose->columns.kind_name() << " -> chart "
         << to_string(pose->chart.chart) << " x " << pose->chart.rotation_scale << " (state rows "
         << pose->columns.first << ".." << pose->columns.first + 2
         << "), R* = " << pose->chart.R_star.format(row) << "\n";
  }
  std::optional<ImageLoadConfig> images;
  if (image_model) images = o.images;
  const MethodData md = method_data_for(data, images, o.image);
  if (log)
    *log << "[data] " << o.demos << ": " << set.demos.size() << " demos, " << md.x.cols()
         << " samples, d=" << d << ", d_c=" << dc
         << (image_model ? ", images " + std::to_string(o.image.cnn.width) + "x" +
                               std::to_string(o.image.cnn.height) + " (network input)"
                         : std::string())
         << "\n";
  for (const auto& w : data.warnings) std::cerr << "[data] warning: " << o.demos << ": " << w << "\n";

  MethodConfig mc;
  mc.learner = o.learner;
  mc.image = o.image;
  mc.trainer = o.trainer;
  mc.seds.seed = o.trainer.seed;
  mc.lpvds.seed = o.trainer.seed;
  clear_stop_request();
  const auto previous = std::signal(SIGINT, on_interrupt);
  const MethodFit fit = method->train(md, mc, log);
  std::signal(SIGINT, previous);
  const bool interrupted = stop_requested();
  ModelFile file;
  file.model = fit.model;
  file.state_names = set.state_names;
  if (image_model) file.state_names.resize(dc);  // the image model's state is x_c
  const Vec lo = md.x.rowwise().minCoeff(), hi = md.x.rowwise().maxCoeff();
  nlohmann::json source = {{"source", o.demos},
                           {"demos", set.demos.size()},
                           {"samples", md.x.cols()},
                           {"box_lo", nlohmann::json(lo)},
                           {"box_hi", nlohmann::json(hi)}};
  if (image_model) source["images"] = o.images;
  file.training = {{"method", method->name},
                   {"options", options},
                   {"trainer", nlohmann::json(o.trainer)},
                   {"velocity", nlohmann::json(o.velocity)},
                   {"data", source},
                   {"result", fit.training ? summary_json(*fit.training) : fit.summary}};
  if (image_model)
    file.training["image"] = o.image;
  else
    file.training["learner"] = o.learner;
  if (pose) file.training["orientation"] = to_json(*pose);
  file.provenance = to_json(collect_run_info());
  save_model(o.out, file);
  if (fit.training) write_file_atomic(loss_curve_path(o.out), loss_curve_csv(*fit.training));
  if (interrupted) {
    std::cout << "interrupted: wrote the best model so far to " << o.out << "\n";
    return 130;  // the shell's code for a SIGINT
  }
  std::cout << "wrote " << o.out << " (" << o.kind;
  if (fit.training)
    std::cout << ", train loss " << fit.training->train_loss << ", validation loss "
              << fit.training->validation_loss;
  else
    std::cout << ", fit " << fit.summary.dump();
  std::cout << ", " << fit.seconds << " s)\n";
  return 0;
}

}  // namespace

void register_train(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<TrainOptions>();
  auto* cmd =
      app.add_subcommand("train", "Train an ANDP, or the BC or SEDS baseline (--kind), from a demo CSV");
  cmd->add_option("--demos", o->demos, "Demonstration CSV (docs/demo_format.md)")->required();
  cmd->add_option("-o,--out", o->out, "Model file to write (JSON)")->required();
  std::string model_help;
  for (const auto& m : methods())
    model_help += (model_help.empty() ? "" : "; ") + m.name + ": " + m.description;
  cmd->add_option("--kind", o->kind, model_help)->capture_default_str();
  // -m/--model names a model file in every other command; here it used to be the kind.
  auto* old_kind = cmd->add_option("--model", o->kind)->group("");
  cmd->add_option("--controlled-dim", o->controlled_dim,
                  "Number of leading state columns that are controlled (default: all)")
      ->check(CLI::Range(1, kMaxStateDim));
  cmd->add_option("--attractor", o->attractor,
                  "Attractor x* as comma-separated values of the controlled columns (default: mean demo end "
                  "point; pose demos: its orientation is R*)");
  cmd->add_option("--systems", o->learner.num_systems, "Number N of linear systems")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxSystems));
  o->state_only.push_back(cmd->add_option("--hidden", o->hidden, "Hidden layer sizes, e.g. --hidden 32 32")
                              ->delimiter(',')
                              ->check(CLI::Range(1, kMaxLayerWidth)));
  cmd->add_option("--eps-fraction", o->learner.eps_fraction,
                  "Floor of the symmetric parts, fraction of the data's rate")
      ->capture_default_str()
      ->check(positive_finite());
  o->andp_only.push_back(
      cmd->add_option(
             "--metric", o->metric,
             "Lyapunov function of the ANDP: learned (V = e^T P e, P learned with the systems) or "
             "euclidean (V = |e|^2, the paper's; it cannot follow a demo whose distance to x* grows)")
          ->capture_default_str()
          ->check(CLI::IsMember({"learned", "euclidean"})));
  o->andp_only.push_back(
      cmd->add_option(
             "--corrective-copies", o->learner.corrective_copies,
             "Copies of the data displaced off the demos, their velocity pulled back onto them (0 = off)")
          ->capture_default_str()
          ->check(CLI::Range(0, 16)));
  o->state_only.push_back(cmd->add_option("--activation", o->activation, "relu, tanh, elu or softplus")
                              ->capture_default_str()
                              ->check(CLI::IsMember({"relu", "tanh", "elu", "softplus"})));
  cmd->add_option("--loss-weighting", o->learner.loss_weighting, "inverse_variance or uniform")
      ->capture_default_str()
      ->check(CLI::IsMember({"inverse_variance", "uniform"}));
  cmd->add_option("--optimizer", o->trainer.optimizer, "adam, lbfgs or adam+lbfgs")
      ->capture_default_str()
      ->check(CLI::IsMember({"adam", "lbfgs", "adam+lbfgs"}));
  constexpr int kMaxCount = 10'000'000;
  cmd->add_option("--epochs", o->trainer.epochs, "Adam epochs")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd->add_option("--batch", o->trainer.batch_size, "Mini-batch size")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd->add_option("--batch-parts", o->trainer.batch_parts,
                  "Split every batch into this many parts, one per core (the model depends on it, not on the "
                  "cores)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxBatchParts));
  cmd->add_option("--precision", o->precision,
                  "The networks' arithmetic in training: float64 (the reference) or float32 (faster)")
      ->capture_default_str()
      ->check(CLI::IsMember({"float64", "float32"}));
  cmd->add_option("--lr", o->trainer.learning_rate, "Adam learning rate")
      ->capture_default_str()
      ->check(positive_finite());
  cmd->add_option("--weight-decay", o->trainer.weight_decay, "Decoupled weight decay")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd->add_option("--lbfgs-evals", o->trainer.lbfgs_max_evals, "L-BFGS evaluations")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxCount));
  cmd->add_option("--validation", o->trainer.validation_fraction, "Validation fraction, in [0, 0.9]")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  cmd->add_option("--patience", o->trainer.patience, "Early-stopping patience in epochs (0 = off)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxCount));
  cmd->add_option("--max-seconds", o->trainer.max_seconds, "Wall-clock budget (0 = none)")
      ->capture_default_str()
      ->check(non_negative_finite());
  cmd->add_option("--seed", o->trainer.seed, "Seed of the split, shuffling and initialisation")
      ->capture_default_str();
  cmd->add_option("--smoothing", o->velocity.smoothing_window,
                  "Moving-average window before differencing (odd)")
      ->capture_default_str()
      ->check(odd_positive());
  cmd->add_flag("--no-trim", o->no_trim, "Keep motionless head/tail samples");
  // Image models: a demo file with an `image` column (one picture per sample).
  const std::string image_group = "Image models (an 'image' column)";
  cmd->add_flag("--ignore-images", o->ignore_images, "Fit a state model despite an image column")
      ->group(image_group);
  auto image_option = [&](CLI::Option* opt) { o->image_only.push_back(opt->group(image_group)); };
  image_option(cmd->add_option("--image-width", o->image.cnn.width,
                               "Network input width [pixels]: every picture is area-averaged to it")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd->add_option("--image-height", o->image.cnn.height, "Network input height [pixels]")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd->add_option("--image-file-width", o->images.width,
                               "Width every image file must have (0: the first picture's)")
                   ->capture_default_str()
                   ->check(CLI::Range(0, 4096)));
  image_option(cmd->add_option("--image-file-height", o->images.height,
                               "Height every image file must have (0: the first picture's)")
                   ->capture_default_str()
                   ->check(CLI::Range(0, 4096)));
  image_option(cmd->add_option("--image-dir", o->images.base_dir,
                               "Folder the image paths are relative to (default: the demo file's)"));
  image_option(cmd->add_flag("--grey-only", "Refuse colour pictures instead of converting them to grey")
                   ->each([o](const std::string&) { o->images.accept_colour = false; }));
  image_option(
      cmd->add_option("--cnn-channels", o->image.cnn.channels, "Channels of each conv layer, e.g. 5,10")
          ->capture_default_str()
          ->delimiter(',')
          ->check(CLI::Range(1, 1024)));
  image_option(cmd->add_option("--cnn-kernel", o->image.cnn.kernel, "Square conv kernel size")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 64)));
  image_option(cmd->add_option("--cnn-pool", o->image.cnn.pool, "Max-pool window and stride")
                   ->capture_default_str()
                   ->check(CLI::Range(1, 1024)));
  image_option(cmd->add_option("--cnn-hidden", o->image.cnn.fc_hidden,
                               "Fully connected head after the conv layers, e.g. 512,256,128,64")
                   ->capture_default_str()
                   ->delimiter(',')
                   ->check(CLI::Range(1, kMaxLayerWidth)));
  image_option(
      cmd->add_option("--xc-scaling", o->image.xc_scaling, "Network's x_c input: isotropic or per_dimension")
          ->capture_default_str()
          ->check(CLI::IsMember({"isotropic", "per_dimension"})));
  image_option(cmd->add_option("--xc-noise", o->image.network_xc_noise,
                               "Std of the noise on the network's copy of x_c (0 = off)")
                   ->capture_default_str()
                   ->check(non_negative_finite()));
  // Pose demos: position columns and an orientation (rx,ry,rz or qw,qx,qy,qz; docs/demo_format.md).
  const std::string pose_group = "Pose demos (orientation columns)";
  cmd->add_option(
         "--orientation", o->orientation,
         "Orientation chart relative to the attractor orientation R*: logmap (rotation vector) or euler "
         "(XYZ angles)")
      ->group(pose_group)
      ->check(CLI::IsMember({"logmap", "euler"}));
  o->pose_only.push_back(
      cmd->add_option("--rotation-scale", o->rotation_scale, "State units per radian of the orientation rows")
          ->group(pose_group)
          ->capture_default_str()
          ->check(positive_finite()));
  auto* quiet = cmd->add_flag("-q,--quiet", o->quiet, "No progress output (the model is the same)");
  cmd->add_flag("-v,--verbose", o->verbose, "A progress line every Adam epoch (the model is the same)")
      ->excludes(quiet);
  cmd->callback([o, old_kind, &commands] {
    if (old_kind->count() > 0)
      throw CLI::ValidationError("--model",
                                 "the method is now chosen with --kind (andp, bc, seds); -m/--model "
                                 "names a model file in the other commands");
    o->learner.seed = o->trainer.seed;
    commands.selected = [o] { return run_train(*o); };
  });
}

}  // namespace andp::cli
