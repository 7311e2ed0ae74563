// The Python module _andp: model files, policies, rollouts, the certificate, the metrics, training of every
// registered method (io/method_registry.hpp: nothing here switches on the model kind) and the LASA loader.
// The package andp (python/andp/__init__.py) re-exports it. Arrays are numpy float64 with samples as rows
// (arrays.hpp); configs are dicts read strictly by the learner's own config readers (unknown keys, wrong
// types and bad values are errors naming the field); reports come back as dicts.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "andp/data/demo_csv.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/data/pose_demos.hpp"
#include "andp/data/prepare.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/eval/metrics.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/io/method_data.hpp"
#include "andp/io/method_registry.hpp"
#include "andp/io/model_io.hpp"
#include "andp/lasa/lasa.hpp"
#include "andp/methods/image_input.hpp"
#include "andp/methods/lpvds/lpvds.hpp"
#include "andp/methods/seds/seds.hpp"
#include "arrays.hpp"
#include "common/config_json.hpp"
#include "common/eigen_json.hpp"
#include "common/run_info.hpp"

namespace andp::python {
namespace {

// A policy with its own workspace (ModelFile::make_policy / make_image_policy). Not thread-safe, like the
// C++ policy: one per thread. The GIL is kept during evaluate, so Python threads cannot race on it.
struct Policy {
  std::unique_ptr<VelocityField> field;
  ImageVelocityField* image = nullptr;  // the same object when the model reads a camera picture
};

Policy make_policy(const ModelFile& file) {
  Policy p;
  if (file.needs_image()) {
    auto image = file.make_image_policy();
    p.image = image.get();
    p.field = std::move(image);
  } else {
    p.field = file.make_policy();
  }
  return p;
}

// A picture for an image policy: a uint8 (H, W) grey picture of any size (network_pixels resizes it), or
// the network's H*W float pixels in training units.
void set_image(ImageVelocityField& policy, const py::handle& image) {
  if (py::isinstance<py::array>(image) &&
      py::reinterpret_borrow<py::array>(image).dtype().is(py::dtype::of<std::uint8_t>())) {
    auto a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(image);
    if (a.ndim() != 2)
      throw py::value_error("image: a uint8 picture must have shape (H, W), got " + shape_text(a));
    policy.set_image(GreyImage{a.data(), static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)),
                               static_cast<int>(a.shape(1))});
    return;
  }
  policy.set_image_pixels(as_vector(image, "image", policy.image_height() * policy.image_width()));
}

// The policy for rollouts and checks: an image model needs `image`.
Policy policy_with_image(const ModelFile& file, const py::handle& image, const char* what) {
  Policy p = make_policy(file);
  if (p.image) {
    if (image.is_none())
      throw py::value_error(std::string(what) + ": this image model needs image= (a uint8 picture or " +
                            std::to_string(p.image->image_height() * p.image->image_width()) + " pixels)");
    set_image(*p.image, image);
  } else if (!image.is_none()) {
    throw py::value_error(std::string(what) + ": image= given, but this " + file.kind() +
                          " model reads no picture");
  }
  return p;
}

Mat to_mat(const py::handle& obj, const char* what, int d = -1) {
  const CArray a = as_array(obj, what, 2);
  return as_columns(a, what, d);
}

// The states a check samples around: `data` ((M, d) states) if given, else the training record's box.
Mat check_data(const ModelFile& file, const py::handle& data) {
  if (!data.is_none()) return to_mat(data, "data", file.state_dim());
  const nlohmann::json& t = file.training;
  if (!t.is_object() || !t.contains("data") || !t.at("data").is_object() ||
      !t.at("data").contains("box_lo") || !t.at("data").contains("box_hi"))
    throw py::value_error("the model records no training data box (training.data.box_lo/box_hi): pass data=");
  Mat box(file.state_dim(), 2);
  box.col(0) = read_json_vector(t.at("data"), "box_lo", file.state_dim());
  box.col(1) = read_json_vector(t.at("data"), "box_hi", file.state_dim());
  if ((box.col(1).array() < box.col(0).array()).any())
    throw py::value_error("training.data: box_hi is below box_lo");
  return box;
}

// The orientation chart a pose model was trained with (training.orientation), if any.
std::optional<PoseConversion> model_pose(const ModelFile& f) {
  if (!f.training.is_object() || !f.training.contains("orientation")) return std::nullopt;
  return pose_conversion_from_json(f.training.at("orientation"), "training.orientation");
}

const PoseConversion& require_pose(const std::optional<PoseConversion>& pc, const char* what) {
  if (!pc) throw py::value_error(std::string(what) + ": not a pose model (trained without orientation=)");
  return *pc;
}

// Demos for a model as andp eval reads them: a pose model's orientation columns through its chart; plain
// models refuse orientation columns.
DemoSet demos_for_model(const ModelFile& f, const DemoSet& demos) {
  const auto pc = model_pose(f);
  if (!pc) {
    refuse_orientation_columns(demos, "this model (trained without orientation=)",
                               "train it with andp.train_demos(..., orientation='logmap')");
    return demos;
  }
  const auto oc = find_orientation_columns(demos.state_names, demos.source);
  if (!oc || oc->kind != pc->columns.kind || oc->first != pc->columns.first)
    throw py::value_error(demos.source +
                          ": the model is a pose policy trained on the orientation columns at "
                          "state column " +
                          std::to_string(pc->columns.first) + "; these demos do not have them there");
  return to_pose_states(demos, *oc, pc->chart);
}

MethodConfig method_config(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("config: expected a dict, got " + j.dump());
  MethodConfig mc;
  for (const auto& item : j.items()) {
    const std::string& k = item.key();
    if (k == "learner")
      mc.learner = read_config<LearnerConfig>(item.value(), "config.learner");
    else if (k == "image")
      mc.image = read_config<ImageLearnerConfig>(item.value(), "config.image");
    else if (k == "trainer")
      mc.trainer = read_config<TrainerConfig>(item.value(), "config.trainer");
    else if (k == "seds")
      mc.seds = read_config<SedsConfig>(item.value(), "config.seds");
    else if (k == "lpvds")
      mc.lpvds = read_config<LpvdsConfig>(item.value(), "config.lpvds");
    else if (k == "dmp")
      mc.dmp = read_config<DmpConfig>(item.value(), "config.dmp");
    else
      throw std::invalid_argument("config: unknown key '" + k +
                                  "' (learner, image, trainer, seds, lpvds or dmp)");
  }
  return mc;
}

// Trains `method` through the registry and records the fit as `andp train` does.
ModelFile fit(const std::string& method_name, const MethodData& data, const MethodConfig& mc,
              nlohmann::json source, std::vector<std::string> state_names, bool verbose) {
  const Method& method = find_method(method_name);
  MethodFit f;
  {
    py::gil_scoped_release release;
    f = method.train(data, mc, verbose ? &std::cerr : nullptr);
  }
  ModelFile file;
  file.model = f.model;
  file.state_names = std::move(state_names);
  const Vec lo = data.x.rowwise().minCoeff(), hi = data.x.rowwise().maxCoeff();
  source["samples"] = data.x.cols();
  source["box_lo"] = nlohmann::json(lo);
  source["box_hi"] = nlohmann::json(hi);
  // Each method reads the parts of the config that concern it; all of them are recorded.
  file.training = {{"method", method.name},
                   {"data", source},
                   {"learner", nlohmann::json(mc.learner)},
                   {"image", nlohmann::json(mc.image)},
                   {"trainer", nlohmann::json(mc.trainer)},
                   {"seds", nlohmann::json(mc.seds)},
                   {"lpvds", nlohmann::json(mc.lpvds)},
                   {"dmp", nlohmann::json(mc.dmp)},
                   {"result", f.training ? summary_json(*f.training) : f.summary}};
  file.provenance = to_json(collect_run_info());
  return file;
}

py::dict demo_dict(const Demonstration& d) {
  py::dict out;
  out["id"] = d.id;
  out["t"] = to_numpy(Vec(d.t));
  out["x"] = to_rows(Mat(d.x));
  out["xdot"] = d.xdot.size() ? py::object(to_rows(Mat(d.xdot))) : py::object(py::none());
  out["images"] = d.images;
  return out;
}

void bind_demos(py::module_& m) {
  py::class_<DemoSet>(m, "Demos", "Demonstrations: a demo CSV's contents (docs/demo_format.md)")
      .def_static(
          "from_arrays",
          [](const py::list& demos, const std::vector<std::string>& state_names) {
            DemoSet set;
            set.state_names = state_names;
            set.source = "arrays";
            int id = 0;
            for (const auto& item : demos) {
              const auto pair = item.cast<py::tuple>();
              if (pair.size() != 2) throw py::value_error("from_arrays: each demo is a (t, x) pair");
              Demonstration d;
              d.id = ++id;
              d.t = as_vector(pair[0], "t");
              d.x = to_mat(pair[1], "x", static_cast<int>(state_names.size()));
              set.demos.push_back(std::move(d));
            }
            validate_demo_set(set);
            return set;
          },
          py::arg("demos"), py::arg("state_names"),
          "Demos from a list of (t (T,), x (T, d)) pairs; ids 1, 2, ... in order")
      .def_property_readonly("state_names", [](const DemoSet& s) { return s.state_names; })
      .def_property_readonly("state_dim", &DemoSet::state_dim)
      .def_property_readonly("source", [](const DemoSet& s) { return s.source; })
      .def_property_readonly("has_image_column", [](const DemoSet& s) { return s.has_image_column; })
      .def_property_readonly("total_samples", &DemoSet::total_samples)
      .def("__len__", [](const DemoSet& s) { return s.demos.size(); })
      .def(
          "demo",
          [](const DemoSet& s, int k) {
            if (k < 0 || k >= static_cast<int>(s.demos.size()))
              throw py::index_error("demo " + std::to_string(k) + ": the set has " +
                                    std::to_string(s.demos.size()) + " demos");
            return demo_dict(s.demos[k]);
          },
          py::arg("index"), "Demo `index` (0-based) as a dict: id, t (T,), x (T, d), xdot (T, d_c) or None")
      .def(
          "save", [](const DemoSet& s, const std::string& path) { save_demo_csv(path, s); }, py::arg("path"));
  m.def("load_demos", &load_demo_csv, py::arg("path"), "Reads and validates a demo CSV");
  m.def(
      "synthetic_demos",
      [](const py::object& config) {
        return make_synthetic_shape(
            read_config<ShapeConfig>(to_json_value(config), "synthetic_demos config"));
      },
      py::arg("config") = py::none(), "LASA-like 2-D demos (andp synth); config: name, demos, samples, ...");
  m.def("synthetic_shape_names", &synthetic_shape_names);
}

void bind_policy(py::module_& m) {
  py::class_<Policy>(m, "Policy", "A policy with its own workspace; one per thread")
      .def_property_readonly("state_dim", [](const Policy& p) { return p.field->state_dim(); })
      .def_property_readonly("controlled_dim", [](const Policy& p) { return p.field->controlled_dim(); })
      .def_property_readonly("needs_image", [](const Policy& p) { return p.image != nullptr; })
      .def(
          "evaluate",
          [](Policy& p, const py::handle& x, const py::handle& out) -> py::object {
            const int d = p.field->state_dim(), dc = p.field->controlled_dim();
            const CArray xa = as_array(x, "x", 1);
            if (xa.shape(0) != d)
              throw py::value_error("x: expected shape (" + std::to_string(d) + ",), got " + shape_text(xa));
            const Eigen::Map<const Vec> xm(xa.data(), d);
            if (out.is_none()) {
              py::array_t<double> o(dc);
              Eigen::Map<Vec> om(o.mutable_data(), dc);
              p.field->evaluate(xm, om);
              return std::move(o);
            }
            MutMap om = as_output(out, "out", dc, 1);
            p.field->evaluate(xm, om.col(0));
            return py::reinterpret_borrow<py::object>(out);
          },
          py::arg("x"), py::arg("out") = py::none(),
          "xdot_c = f(x) for one state x (d,); written into out (d_c,) when given (no allocation)")
      .def(
          "evaluate_batch",
          [](Policy& p, const py::handle& x, const py::handle& out) -> py::object {
            const int d = p.field->state_dim(), dc = p.field->controlled_dim();
            const CArray xa = as_array(x, "x", 2);
            const ConstMap xm = as_columns(xa, "x", d);
            py::object result = out.is_none() ? py::object(py::array_t<double>({xm.cols(), Eigen::Index(dc)}))
                                              : py::reinterpret_borrow<py::object>(out);
            MutMap om = as_output(result, "out", dc, xm.cols());
            for (Eigen::Index k = 0; k < xm.cols(); ++k) p.field->evaluate(xm.col(k), om.col(k));
            return result;
          },
          py::arg("x"), py::arg("out") = py::none(), "f for each row of x (M, d) -> (M, d_c), no copies")
      .def(
          "set_image",
          [](Policy& p, const py::handle& image) {
            if (!p.image) throw py::value_error("set_image: this policy reads no picture");
            set_image(*p.image, image);
          },
          py::arg("image"), "uint8 (H, W) picture of any size, or the network's H*W pixels in [0, 1]")
      .def_property_readonly("image_shape",
                             [](const Policy& p) -> py::object {
                               if (!p.image) return py::none();
                               return py::make_tuple(p.image->image_height(), p.image->image_width());
                             })
      .def(
          "_cpp_seconds_per_call",
          [](Policy& p, const py::handle& x, int calls) {
            const int d = p.field->state_dim(), dc = p.field->controlled_dim();
            const Vec xv = as_vector(x, "x", d);
            Vec out(dc);
            const auto t0 = std::chrono::steady_clock::now();
            for (int k = 0; k < calls; ++k) p.field->evaluate(xv, out);
            const auto t1 = std::chrono::steady_clock::now();
            return std::chrono::duration<double>(t1 - t0).count() / calls;
          },
          py::arg("x"), py::arg("calls"), "The C++ call timed in a C++ loop (for the overhead measurement)");
}

// A pose model's conversions between the demo file's columns (position and quaternion or rotation vector)
// and its states: the library's pose_demos functions, as andp rollout and andp eval use them.
void bind_pose(py::class_<ModelFile>& model) {
  model
      .def_property_readonly(
          "pose",
          [](const ModelFile& f) -> py::object {
            const auto pc = model_pose(f);
            return pc ? from_json_value(to_json(*pc)) : py::object(py::none());
          },
          "The orientation chart of a pose model (training.orientation), or None")
      .def(
          "pose_to_state",
          [](const ModelFile& f, const py::handle& columns) -> py::object {
            const auto pose = model_pose(f);
            const PoseConversion& pc = require_pose(pose, "pose_to_state");
            const CArray a = CArray::ensure(columns);
            if (!a) throw py::value_error("columns: expected a float array");
            if (a.ndim() == 1)
              return to_numpy(pose_state_from_columns(as_vector(columns, "columns"), pc, "columns"));
            const Mat rows = to_mat(columns, "columns");
            Mat out(f.state_dim(), rows.cols());
            for (Eigen::Index j = 0; j < rows.cols(); ++j)
              out.col(j) = pose_state_from_columns(rows.col(j), pc, "columns row " + std::to_string(j));
            return to_rows(std::move(out));
          },
          py::arg("columns"),
          "A pose in the demo file's columns (e.g. x,y,z,qw,qx,qy,qz), (n,) or (M, n), to the model's state")
      .def(
          "state_to_pose",
          [](const ModelFile& f, const py::handle& states) -> py::object {
            const auto pose = model_pose(f);
            const PoseConversion& pc = require_pose(pose, "state_to_pose");
            const CArray a = CArray::ensure(states);
            if (!a) throw py::value_error("states: expected a float array");
            if (a.ndim() == 1)
              return to_numpy(columns_from_pose_state(as_vector(states, "states", f.state_dim()), pc));
            return to_rows(columns_from_pose_states(to_mat(states, "states", f.state_dim()), pc));
          },
          py::arg("states"),
          "The model's states (d,) or (M, d) back to the demo file's columns (a quaternion's sign kept "
          "continuous along a trajectory)")
      .def_property_readonly(
          "pose_columns",
          [](const ModelFile& f) -> py::object {
            const auto pc = model_pose(f);
            if (!pc) return py::none();
            return py::cast(column_names_from_pose_state_names(f.state_names, *pc));
          },
          "The demo file's column names of a pose model's state (None for other models)");
}

// Model.rollout: from the state x0, with a pose model's columns beside the states.
py::dict model_rollout(const ModelFile& f, const py::handle& x0, const py::object& config,
                       const py::handle& image) {
  const RolloutConfig cfg = read_config<RolloutConfig>(to_json_value(config), "rollout config");
  Policy p = policy_with_image(f, image, "rollout");
  const Vec start = as_vector(x0, "x0", f.state_dim());
  Rollout r;
  {
    py::gil_scoped_release release;
    r = rollout(*p.field, start, cfg);
  }
  Mat states =
      r.x.rows() == f.state_dim() ? std::move(r.x) : Mat(r.x.topRows(f.state_dim()));  // a DMP's is lifted
  py::dict out;
  if (const auto pc = model_pose(f)) out["pose"] = to_rows(columns_from_pose_states(states, *pc));
  out["t"] = to_numpy(std::move(r.t));
  out["x"] = to_rows(std::move(states));
  out["stopped_early"] = r.stopped_early;
  return out;
}

// Model.certificate: andp check's certificate of an ANDP, SEDS or LPV-DS model, computed without the GIL.
py::object model_certificate(const ModelFile& f, const py::handle& data, const py::object& config,
                             const py::handle& image) {
  const auto cfg = read_config<StabilityCheckConfig>(to_json_value(config), "certificate config");
  const Mat states = check_data(f, data);
  const auto without_gil = [](const auto& certify_it) {
    Certificate c;
    {
      py::gil_scoped_release release;
      c = certify_it();
    }
    return from_json_value(to_json(c));
  };
  if (const auto seds = f.as<SedsModel>()) {  // stable by construction: the same certificate
    if (!image.is_none()) throw py::value_error("certificate: a SEDS model reads no picture");
    return without_gil([&] { return certify(seds, states, cfg); });
  }
  if (const auto lpvds = f.as<LpvdsModel>()) {  // stable by construction in the metric P
    if (!image.is_none()) throw py::value_error("certificate: an LPV-DS model reads no picture");
    return without_gil([&] { return certify(lpvds, states, cfg); });
  }
  const std::shared_ptr<const AndpModel> model = f.andp();  // names the kind of any other model
  Policy p = policy_with_image(f, image, "certificate");
  return without_gil(
      [&] { return p.image ? certify(*model, *p.field, states, cfg) : certify(model, states, cfg); });
}

// Model.check_stability: the empirical check of any model.
py::object model_check_stability(const ModelFile& f, const py::handle& data, const py::object& config,
                                 const py::handle& image) {
  auto cfg = read_config<StabilityCheckConfig>(to_json_value(config), "check_stability config");
  if (cfg.horizon <= 0) cfg.horizon = 10.0;  // as andp check: no guaranteed time to cover
  const Mat states = check_data(f, data);
  Policy p = policy_with_image(f, image, "check_stability");
  if (dynamic_cast<const LiftedField*>(p.field.get()))
    throw py::value_error("check_stability: a " + f.kind() +
                          " model is time-indexed, with no velocity field over its state to check (its phase "
                          "decides where it goes); model.rollout runs it");
  StabilityCheck e;
  {
    py::gil_scoped_release release;
    e = check_stability(*p.field, states, f.attractor(), cfg);
  }
  nlohmann::json j = to_json(e);
  j["passed"] = e.converged == e.starts && e.monotone == e.starts;
  return from_json_value(j);
}

// Model.evaluate_on_demos: the metrics of andp eval.
py::object model_evaluate_on_demos(const ModelFile& f, const DemoSet& given, const py::object& config,
                                   const py::object& velocity) {
  DemoSet demos = demos_for_model(f, given);
  const auto cfg = read_config<EvaluationConfig>(to_json_value(config), "evaluation config");
  const auto vc = read_config<VelocityConfig>(to_json_value(velocity), "velocity config");
  if (demos.state_dim() != f.state_dim())
    throw py::value_error(demos.source + " has " + std::to_string(demos.state_dim()) +
                          " state columns but the model expects " + std::to_string(f.state_dim()));
  estimate_velocities(demos, f.controlled_dim(), vc);
  auto policy = f.make_policy();
  EvaluationReport r;
  {
    py::gil_scoped_release release;
    r = evaluate_on_demos(*policy, demos, f.attractor(), cfg);
  }
  return from_json_value(to_json(r));
}

void bind_model(py::module_& m) {
  py::class_<ModelFile> model(m, "Model",
                              "A model file: any registered method's trained model and its record");
  bind_pose(model);
  model.def_property_readonly("kind", &ModelFile::kind)
      .def_property_readonly("state_dim", &ModelFile::state_dim)
      .def_property_readonly("controlled_dim", &ModelFile::controlled_dim)
      .def_property_readonly("attractor", [](const ModelFile& f) { return to_numpy(f.attractor()); })
      .def_property_readonly("needs_image", &ModelFile::needs_image)
      .def_property_readonly("state_names", [](const ModelFile& f) { return f.state_names; })
      .def_property_readonly("training", [](const ModelFile& f) { return from_json_value(f.training); })
      .def_property_readonly("provenance", [](const ModelFile& f) { return from_json_value(f.provenance); })
      .def("to_dict", [](const ModelFile& f) { return from_json_value(model_to_json(f)); })
      .def(
          "save", [](const ModelFile& f, const std::string& path) { save_model(path, f); }, py::arg("path"))
      .def("policy", &make_policy, "A fresh policy (own workspace) for a control loop")
      .def("rollout", &model_rollout, py::arg("x0"), py::arg("config") = py::none(),
           py::arg("image") = py::none(),
           "Rollout from the state x0; config: dt, max_steps, integrator (euler, rk4), stop_radius. Returns "
           "t, "
           "x (T, d) and, for a pose model, pose (T, columns): the demo file's columns (quaternion or "
           "rotation "
           "vector). A pose start: x0 = model.pose_to_state(columns)")
      .def(
          "certificate", &model_certificate, py::arg("data") = py::none(), py::arg("config") = py::none(),
          py::arg("image") = py::none(),
          "The stability certificate of an ANDP, SEDS or LPV-DS model (andp check) around data (M, d) or the "
          "training box")
      .def("check_stability", &model_check_stability, py::arg("data") = py::none(),
           py::arg("config") = py::none(), py::arg("image") = py::none(),
           "Empirical stability check of any model (rollouts from random starts)")
      .def("evaluate_on_demos", &model_evaluate_on_demos, py::arg("demos"), py::arg("config") = py::none(),
           py::arg("velocity") = py::none(),
           "The metrics of andp eval: velocity errors at the demo states and rollout errors per demo");
  m.def("load_model", &load_model, py::arg("path"), "Reads and validates a model file");
}

// train_demos' orientation=: the demos become pose states (dc and the attractor with them) through
// prepare_pose_demos, or, without a chart, orientation columns are refused as andp train refuses them.
std::optional<PoseConversion> pose_demos_for_training(DemoSet& demos, int& dc, std::optional<Vec>& target,
                                                      const py::object& orientation, double rotation_scale) {
  if (orientation.is_none()) {
    if (rotation_scale != 1.0)
      throw py::value_error("rotation_scale applies to pose demos: pass orientation=");
    refuse_orientation_columns(demos, "andp.train_demos",
                               "pass orientation='logmap' (or 'euler') to learn on chart coordinates "
                               "relative to the attractor orientation, or rename the columns to fit them as "
                               "plain state");
    return std::nullopt;
  }
  const std::string chart = orientation.cast<std::string>();
  if (chart != "logmap" && chart != "euler")
    throw py::value_error("orientation must be 'logmap' or 'euler', not '" + chart + "'");
  PoseOptions po;
  po.chart = chart == "logmap" ? OrientationChart::kRotationVector : OrientationChart::kEulerXyz;
  po.rotation_scale = rotation_scale;
  po.attractor = target;
  PoseDemos pd = prepare_pose_demos(demos, dc, po);
  demos = std::move(pd.set);
  dc = pd.controlled_dim;
  target = pd.attractor;
  return pd.conversion;
}

// andp.train's data from numpy arrays: x (M, d), xdot (M, d_c), the attractor, and optionally the pixels
// (M, H*W) of an image model or every row's time and demo (both or neither) for a time-indexed method.
MethodData array_method_data(const py::handle& x, const py::handle& xdot, const py::handle& attractor,
                             const py::handle& pixels, const py::handle& t,
                             const std::optional<std::vector<int>>& demo) {
  MethodData data;
  data.x = to_mat(x, "x");
  data.xdot = to_mat(xdot, "xdot");
  data.attractor = as_vector(attractor, "attractor");
  if (!pixels.is_none()) data.pixels = to_mat(pixels, "pixels");
  if (t.is_none() != !demo.has_value())
    throw py::value_error("t and demo go together: every row's time and the demo it belongs to");
  if (!t.is_none()) {
    data.t = as_vector(t, "t", static_cast<int>(data.x.cols()));
    if (demo->size() != static_cast<size_t>(data.x.cols()))
      throw py::value_error("demo: expected " + std::to_string(data.x.cols()) +
                            " entries (one per row of x)");
    data.demo_of_sample = *demo;
  }
  return data;
}

void bind_training(py::module_& m) {
  m.def("methods", [] {
    py::list out;
    for (const Method& method : methods()) {
      py::dict d;
      d["name"] = method.name;
      d["description"] = method.description;
      d["file_aliases"] = method.file_aliases;
      d["trains_on_images"] = method.trains_on_images;
      out.append(d);
    }
    return out;
  });
  m.def(
      "train",
      [](const std::string& method, const py::handle& x, const py::handle& xdot, const py::handle& attractor,
         const py::handle& pixels, const py::object& config, const std::vector<std::string>& state_names,
         bool verbose, const py::handle& t, const std::optional<std::vector<int>>& demo) {
        const MethodConfig mc = method_config(to_json_value(config));
        const MethodData data = array_method_data(x, xdot, attractor, pixels, t, demo);
        return fit(method, data, mc, {{"source", "arrays"}}, state_names, verbose);
      },
      py::arg("method"), py::arg("x"), py::arg("xdot"), py::arg("attractor"), py::arg("pixels") = py::none(),
      py::arg("config") = py::none(), py::arg("state_names") = std::vector<std::string>(),
      py::arg("verbose") = false, py::arg("t") = py::none(), py::arg("demo") = py::none(),
      "Trains a registered method on x (M, d), xdot (M, d_c), attractor (d_c,); for an image model x holds "
      "x_c (M, d_c) and pixels (M, H*W). A time-indexed method (dmp) also needs t (M,) and demo (M,): every "
      "row's time and the demo it belongs to (a demo's rows consecutive). config: {learner, image, trainer, "
      "seds, lpvds, dmp} dicts");
  m.def(
      "train_demos",
      [](const DemoSet& given, const std::string& method, int controlled_dim, const py::handle& attractor,
         const py::object& velocity, const py::object& images, const py::object& config, bool verbose,
         const py::object& orientation, double rotation_scale) {
        const MethodConfig mc = method_config(to_json_value(config));
        const int dc_file = controlled_dim > 0 ? controlled_dim : given.state_dim();
        std::optional<VelocityConfig> vc;
        if (!velocity.is_none()) vc = read_config<VelocityConfig>(to_json_value(velocity), "velocity config");
        std::optional<Vec> target;
        if (!attractor.is_none()) target = as_vector(attractor, "attractor", dc_file);
        // Pose demos as andp train --orientation takes them (the same library call); orientation columns
        // without a chart are refused as the CLI refuses them.
        DemoSet demos = given;
        int dc = dc_file;
        std::optional<PoseConversion> pose =
            pose_demos_for_training(demos, dc, target, orientation, rotation_scale);
        const PreparedData data = prepare(demos, dc, vc, target);
        for (const auto& w : data.warnings)
          PyErr_WarnEx(PyExc_UserWarning, (demos.source + ": " + w).c_str(), 1);
        nlohmann::json source = {{"source", demos.source}, {"demos", demos.demos.size()}};
        std::optional<ImageLoadConfig> ic;
        if (!images.is_none()) {
          ic = read_config<ImageLoadConfig>(to_json_value(images), "images config");
          source["images"] = nlohmann::json(*ic);
        }
        ModelFile file =
            fit(method, method_data_for(data, ic, mc.image), mc, source, demos.state_names, verbose);
        if (pose) file.training["orientation"] = to_json(*pose);
        return file;
      },
      py::arg("demos"), py::arg("method") = "andp", py::arg("controlled_dim") = 0,
      py::arg("attractor") = py::none(), py::arg("velocity") = py::dict(), py::arg("images") = py::none(),
      py::arg("config") = py::none(), py::arg("verbose") = false, py::arg("orientation") = py::none(),
      py::arg("rotation_scale") = 1.0,
      "Trains on demos as andp train does (prepare(): attractor, velocities, trimming). velocity=None keeps "
      "the demos' velocities (LASA); images={...} (width, height, ...) trains an image model on the image "
      "column; orientation='logmap'|'euler' (and rotation_scale, state units per radian) trains a pose model "
      "on "
      "demos with qw,qx,qy,qz or rx,ry,rz columns, as andp train --orientation");
}

// (T, d) arrays, samples as rows, like every array of the package.
void bind_metrics(py::module_& parent) {
  py::module_ m = parent.def_submodule("metrics", "Metrics of the stable-DS literature (eval/metrics.hpp)");
  using F2 = double (*)(const Mat&, const Mat&);
  const auto two = [&m](const char* name, F2 f, const char* doc) {
    m.def(
        name, [f](const py::handle& a, const py::handle& b) { return f(to_mat(a, "a"), to_mat(b, "b")); },
        py::arg("a"), py::arg("b"), doc);
  };
  two("lpvds_rmse", &metrics::lpvds_rmse, "LPV-DS RMSE of v_demo vs v_pred (T, d)");
  two("cosine_error", &metrics::cosine_error, "LPV-DS e-dot");
  two("dtw", &metrics::dtw, "Unnormalised DTW distance");
  two("dtw_per_point", &metrics::dtw_per_point, "DTW / warping-path length");
  two("dtw_open_begin_per_point", &metrics::dtw_open_begin_per_point, "Open-begin DTW per point");
  two("frechet_discrete", &metrics::frechet_discrete, "Discrete Frechet distance");
  two("swept_error_area", &metrics::swept_error_area, "Swept error area of time-aligned curves");
  m.def(
      "seds_error",
      [](const py::handle& a, const py::handle& b, double r, double q) {
        return metrics::seds_error(to_mat(a, "v_demo"), to_mat(b, "v_pred"), r, q);
      },
      py::arg("v_demo"), py::arg("v_pred"), py::arg("r") = 0.6, py::arg("q") = 0.4);
  m.def(
      "rmse_away_from_attractor",
      [](const py::handle& x, const py::handle& a, const py::handle& b, const py::handle& att,
         double radius) {
        return metrics::rmse_away_from_attractor(to_mat(x, "x"), to_mat(a, "v_demo"), to_mat(b, "v_pred"),
                                                 as_vector(att, "attractor"), radius);
      },
      py::arg("x"), py::arg("v_demo"), py::arg("v_pred"), py::arg("attractor"), py::arg("radius") = 1e-3);
  m.def(
      "swept_error_area_resampled",
      [](const py::handle& a, const py::handle& b, int n) {
        return metrics::swept_error_area_resampled(to_mat(a, "a"), to_mat(b, "b"), n);
      },
      py::arg("a"), py::arg("b"), py::arg("n"));
  m.def(
      "resample_by_arc_length",
      [](const py::handle& a, int n) { return to_rows(metrics::resample_by_arc_length(to_mat(a, "a"), n)); },
      py::arg("a"), py::arg("n"));
  m.def(
      "final_distance",
      [](const py::handle& x, const py::handle& att) {
        return metrics::final_distance(to_mat(x, "x"), as_vector(att, "attractor"));
      },
      py::arg("x"), py::arg("attractor"));
  m.def(
      "time_to_converge",
      [](const py::handle& t, const py::handle& x, const py::handle& att, double radius) {
        return metrics::time_to_converge(as_vector(t, "t"), to_mat(x, "x"), as_vector(att, "attractor"),
                                         radius);
      },
      py::arg("t"), py::arg("x"), py::arg("attractor"), py::arg("radius"));
  m.def(
      "max_distance_increase",
      [](const py::handle& x, const py::handle& att) {
        return metrics::max_distance_increase(to_mat(x, "x"), as_vector(att, "attractor"));
      },
      py::arg("x"), py::arg("attractor"));
}

void bind_lasa(py::module_& parent) {
  py::module_ m =
      parent.def_submodule("lasa", "The LASA handwriting data set's loader (the data is not shipped)");
  m.def("shape_names", &lasa::shape_names);
  m.def("single_pattern_names", &lasa::single_pattern_names);
  m.def("violates_quadratic_lyapunov", &lasa::violates_quadratic_lyapunov, py::arg("name"));
  m.def(
      "load_shape",
      [](const std::string& path) {
        lasa::Shape s = lasa::load_shape(path);
        py::dict out;
        out["name"] = s.name;
        out["path"] = s.path;
        out["dt"] = s.dt;
        out["demo_dt"] = s.demo_dt;
        out["demos"] = std::move(s.demos);
        return out;
      },
      py::arg("path"), "One shape's .mat file: name, path, dt, demo_dt, demos (Demos, with the stored vel)");
  m.def(
      "open_folder",
      [](const std::string& dir) {
        const lasa::Folder f = lasa::open_folder(dir);
        py::dict out;
        out["dir"] = f.dir;
        out["names"] = f.names;
        out["missing"] = f.missing;
        return out;
      },
      py::arg("dir"));
  m.def("subsample", &lasa::subsample, py::arg("demos"), py::arg("factor"));
  m.def("save_shape", &lasa::save_shape, py::arg("path"), py::arg("demos"),
        "Writes 2-D demos as a LASA-format MAT file (for tests; the real data is never written)");
  m.def("data_help", &lasa::data_help);
}

}  // namespace
}  // namespace andp::python

PYBIND11_MODULE(_andp, m) {
  using namespace andp::python;
  m.doc() = "Autonomous Neural Dynamic Policies: the C++ learner's Python binding";
  bind_demos(m);
  bind_policy(m);
  bind_model(m);
  bind_training(m);
  bind_metrics(m);
  bind_lasa(m);
}
