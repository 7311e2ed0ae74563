#include <csignal>
#include <iostream>
#include <memory>

#include "andp/core/cnn.hpp"
#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/data/prepare.hpp"
#include "andp/io/method_data.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "commands.hpp"
#include "common/eigen_json.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"
#include "demo_columns.hpp"
#include "train_options.hpp"

namespace andp::cli {
namespace {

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

// The method --kind names.
const Method& train_method(const std::string& kind) {
  try {
    return find_method(kind);
  } catch (const std::invalid_argument&) {
    throw std::runtime_error("--kind must be " + method_names_text() + ", not '" + excerpt(kind) + "'");
  }
}

// The demos as the learner reads them, and the model they train.
struct TrainInput {
  DemoSet set;                         // pose demos: with the orientation as chart rows
  int dc_file = 0;                     // controlled columns of the demo file
  int dc = 0;                          // the learner's controlled rows (a quaternion's 4 columns are 3 rows)
  std::optional<PoseConversion> pose;  // set for pose demos
  std::optional<Vec> attractor;        // given, or R*'s for pose demos; else the mean demo end point
  bool image_model = false;            // an `image` column trains an image model unless --ignore-images
};

// Loads --demos and, for pose demos, turns the orientation into chart rows; orientation columns are never
// read as Euclidean coordinates.
TrainInput load_train_demos(const TrainOptions& o) {
  TrainInput in;
  in.set = load_demo_csv(o.demos);
  in.dc_file = o.controlled_dim > 0 ? o.controlled_dim : in.set.state_dim();
  if (in.dc_file > in.set.state_dim())
    throw std::runtime_error("--controlled-dim " + std::to_string(in.dc_file) + " exceeds the " +
                             std::to_string(in.set.state_dim()) + " state columns of " + o.demos);
  in.dc = in.dc_file;
  if (o.orientation.empty()) {
    refuse_given(o.pose_only, "applies to pose demos: it needs --orientation logmap|euler");
    refuse_orientation_columns(
        in.set, "andp train",
        "pass --orientation logmap (or euler) to learn on chart coordinates relative to "
        "the attractor orientation, or rename the columns to fit them as plain state");
    if (!o.attractor.empty()) in.attractor = parse_vector(o.attractor, "--attractor", in.dc_file);
  } else {
    in.pose.emplace();
    in.dc = convert_pose_demos(o, in.set, in.dc_file, *in.pose, in.attractor);
  }
  return in;
}

// Whether `set` trains an image model; refuses the options that the model and the method do not read.
bool trains_image_model(const TrainOptions& o, const DemoSet& set, const Method& method) {
  if (o.ignore_images && !set.has_image_column)
    throw std::runtime_error("--ignore-images: " + o.demos + " has no column named 'image'");
  const bool image_model = set.has_image_column && !o.ignore_images;
  if (image_model && !method.trains_on_images)
    throw std::runtime_error("--kind " + method.name + " cannot train on images, but " + o.demos +
                             " has an image column: pass --ignore-images to fit " + method.name +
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
  if (method.name != "andp") refuse_given(o.andp_only, "applies to --kind andp only");
  return image_model;
}

// Builds the image network once so that a size it cannot take is refused, naming the options, before the
// pictures are read.
void check_image_network(const CnnConfig& cc) {
  try {
    const Cnn probe(cc);
  } catch (const std::exception& e) {
    throw std::runtime_error("--image-width " + std::to_string(cc.width) + " --image-height " +
                             std::to_string(cc.height) + " --cnn-kernel " + std::to_string(cc.kernel) +
                             " --cnn-pool " + std::to_string(cc.pool) +
                             " --cnn-channels/--cnn-hidden: " + e.what());
  }
}

// Fills the learners' and the trainer's configurations from the options that set them.
void configure_fit(TrainOptions& o, const Method& method, const TrainInput& in) {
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
  if (in.image_model) {
    // The learner sets these two; set here, the start-up line and the record show the network as trained.
    o.image.cnn.controlled_dim = in.dc;
    o.image.cnn.outputs = method.name == "bc" ? in.dc : o.image.num_systems;
    check_image_network(o.image.cnn);
  }
  // Verbosity sets only what is printed (print_every is not a training setting): -q, the default and -v
  // train the same model, bit for bit.
  if (o.verbose) o.trainer.print_every = 1;
  o.velocity.trim_motionless = !o.no_trim;
}

// The options as the model file records them and the start-up line prints them.
nlohmann::json options_record(const TrainOptions& o, const Method& method, const TrainInput& in) {
  nlohmann::json options = {{"demos", o.demos},
                            {"out", o.out},
                            {"kind", method.name},
                            {"model", in.image_model ? "image" : "state"},
                            {"controlled_dim", in.dc},  // the learner's (a quaternion's 4 columns are 3 rows)
                            {"controlled_columns", in.dc_file},
                            {"attractor", o.attractor.empty() ? "mean demo end point" : o.attractor},
                            {"ignore_images", o.ignore_images},
                            {"orientation", o.orientation.empty() ? "none" : o.orientation},
                            {"rotation_scale", o.rotation_scale},
                            {"velocity", o.velocity}};
  if (in.image_model) options["images"] = o.images;
  return options;
}

// The method's training data, and on the log what a user should know of it: the columns not read, the
// orientation chart, the data's size, the prepare() warnings (those always, on std::cerr).
MethodData training_data(const TrainOptions& o, const TrainInput& in, std::ostream* log) {
  // The attractor (default: the mean recorded end point) is taken before trimming; see prepare().
  const PreparedData data = prepare(in.set, in.dc, o.velocity, in.attractor);
  const int d = in.set.state_dim();
  std::vector<UnusedColumn> unused =
      unused_image_columns(in.set, in.image_model, "ignored: --ignore-images fits a state model");
  if (in.image_model)
    for (int k = in.dc; k < d; ++k)
      unused.push_back(
          {in.set.state_names[k], "not controlled: an image model sees the picture and x_c only"});
  report_unused_columns(o.demos, unused);
  if (in.pose && log) {
    const Eigen::IOFormat row(Eigen::FullPrecision, Eigen::DontAlignCols, ", ", "; ", "", "", "[", "]");
    *log << "[data] " << o.demos << ": orientation " << in.pose->columns.kind_name() << " -> chart "
         << to_string(in.pose->chart.chart) << " x " << in.pose->chart.rotation_scale << " (state rows "
         << in.pose->columns.first << ".." << in.pose->columns.first + 2
         << "), R* = " << in.pose->chart.R_star.format(row) << "\n";
  }
  std::optional<ImageLoadConfig> images;
  if (in.image_model) images = o.images;
  MethodData md = method_data_for(data, images, o.image);
  if (log)
    *log << "[data] " << o.demos << ": " << in.set.demos.size() << " demos, " << md.x.cols()
         << " samples, d=" << d << ", d_c=" << in.dc
         << (in.image_model ? ", images " + std::to_string(o.image.cnn.width) + "x" +
                                  std::to_string(o.image.cnn.height) + " (network input)"
                            : std::string())
         << "\n";
  for (const auto& w : data.warnings) std::cerr << "[data] warning: " << o.demos << ": " << w << "\n";
  return md;
}

// Fits `method`, Ctrl-C asking it to stop (on_interrupt); `interrupted` says whether it did.
MethodFit fit_interruptibly(const Method& method, const MethodData& md, const TrainOptions& o,
                            std::ostream* log, bool& interrupted) {
  MethodConfig mc;
  mc.learner = o.learner;
  mc.image = o.image;
  mc.trainer = o.trainer;
  mc.seds.seed = o.trainer.seed;
  mc.lpvds.seed = o.trainer.seed;
  clear_stop_request();
  const auto previous = std::signal(SIGINT, on_interrupt);
  MethodFit fit = method.train(md, mc, log);
  std::signal(SIGINT, previous);
  interrupted = stop_requested();
  return fit;
}

// The model file: the fitted model, and how it was trained, on what data, by which build.
ModelFile model_file(const TrainOptions& o, const Method& method, const TrainInput& in, const MethodData& md,
                     const MethodFit& fit, const nlohmann::json& options) {
  ModelFile file;
  file.model = fit.model;
  file.state_names = in.set.state_names;
  if (in.image_model) file.state_names.resize(in.dc);  // the image model's state is x_c
  const Vec lo = md.x.rowwise().minCoeff(), hi = md.x.rowwise().maxCoeff();
  nlohmann::json source = {{"source", o.demos},
                           {"demos", in.set.demos.size()},
                           {"samples", md.x.cols()},
                           {"box_lo", nlohmann::json(lo)},
                           {"box_hi", nlohmann::json(hi)}};
  if (in.image_model) source["images"] = o.images;
  file.training = {{"method", method.name},
                   {"options", options},
                   {"trainer", nlohmann::json(o.trainer)},
                   {"velocity", nlohmann::json(o.velocity)},
                   {"data", source},
                   {"result", fit.training ? summary_json(*fit.training) : fit.summary}};
  if (in.image_model)
    file.training["image"] = o.image;
  else
    file.training["learner"] = o.learner;
  if (in.pose) file.training["orientation"] = to_json(*in.pose);
  file.provenance = to_json(collect_run_info());
  return file;
}

// The closing line on std::cout; returns the exit status.
int report_written(const TrainOptions& o, const MethodFit& fit, bool interrupted) {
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

int run_train(TrainOptions& o) {
  require_distinct_output(o.out, "--out", {o.demos});
  const Method& method = train_method(o.kind);
  TrainInput in = load_train_demos(o);
  in.image_model = trains_image_model(o, in.set, method);
  configure_fit(o, method, in);
  std::ostream* log = o.quiet ? nullptr : &std::cerr;
  const nlohmann::json options = options_record(o, method, in);
  if (log) *log << "[options] " << describe_json(options) << "\n";

  const MethodData md = training_data(o, in, log);
  bool interrupted = false;
  const MethodFit fit = fit_interruptibly(method, md, o, log, interrupted);
  save_model(o.out, model_file(o, method, in, md, fit, options));
  if (fit.training) write_file_atomic(loss_curve_path(o.out), loss_curve_csv(*fit.training));
  return report_written(o, fit, interrupted);
}

}  // namespace

void register_train(CLI::App& app, Commands& commands) {
  auto o = std::make_shared<TrainOptions>();
  auto* cmd =
      app.add_subcommand("train", "Train an ANDP, or the BC or SEDS baseline (--kind), from a demo CSV");
  CLI::Option* old_kind = add_train_options(*cmd, o);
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
