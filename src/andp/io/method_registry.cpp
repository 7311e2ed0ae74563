#include "andp/io/method_registry.hpp"

#include <stdexcept>

#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/bc/bc_model.hpp"

namespace andp {
namespace {

nlohmann::json trainer_summary(const TrainResult& r) {
  return {{"train_loss", r.train_loss}, {"validation_loss", r.validation_loss}, {"stop", r.stop_reason}};
}

template <typename Model>
MethodFit from_learned(Learned<Model> learned) {
  MethodFit fit;
  fit.summary = trainer_summary(learned.result);
  fit.seconds = learned.result.seconds;
  fit.model = std::move(learned.model);
  fit.training = std::move(learned.result);
  return fit;
}

MethodFit train_andp_method(const MethodData& d, const MethodConfig& c, std::ostream* log) {
  if (d.pixels.size() == 0)
    return from_learned(
        train_andp(d.x, d.xdot, d.attractor, c.learner, c.trainer, log, {d.t, d.demo_of_sample}));
  return from_learned(train_image_andp(d.x, d.pixels, d.xdot, d.attractor, c.image, c.trainer, log));
}

MethodFit train_bc_method(const MethodData& d, const MethodConfig& c, std::ostream* log) {
  if (d.pixels.size() == 0)
    return from_learned(train_bc(d.x, d.xdot, d.attractor, c.learner, c.trainer, log));
  return from_learned(train_image_bc(d.x, d.pixels, d.xdot, d.attractor, c.image, c.trainer, log));
}

MethodFit train_seds_method(const MethodData& d, const MethodConfig& c, std::ostream*) {
  if (d.pixels.size() != 0) throw std::invalid_argument("seds: cannot train on images");
  SedsResult r;
  MethodFit fit;
  fit.model = std::make_shared<SedsModel>(SedsModel::fit(d.x, d.xdot, d.attractor, c.seds, &r));
  fit.summary = {{"train_mse", r.final_mse},
                 {"feasible", r.feasible},
                 {"components", r.components},
                 {"stop", r.stop_reason},
                 {"evaluations", r.evaluations}};
  fit.seconds = r.seconds;
  return fit;
}

MethodFit train_lpvds_method(const MethodData& d, const MethodConfig& c, std::ostream*) {
  if (d.pixels.size() != 0) throw std::invalid_argument("lpvds: cannot train on images");
  LpvdsResult r;
  MethodFit fit;
  fit.model = std::make_shared<LpvdsModel>(LpvdsModel::fit(d.x, d.xdot, d.attractor, c.lpvds, &r));
  fit.summary = {{"train_mse", r.final_mse},
                 {"components", r.components},
                 {"bic", r.bic},
                 {"pqlf_objective", r.pqlf_objective},
                 {"qlf_objective", r.qlf_objective},
                 {"pqlf_stop", r.pqlf_stop_reason},
                 {"joint_objectives", r.joint_objectives},
                 {"joint_stop", r.joint_stop_reason},
                 {"duality_gap", r.duality_gap},
                 {"max_lyapunov_eigenvalue", r.max_lyapunov_eigenvalue}};
  fit.seconds = r.seconds;
  return fit;
}

MethodFit train_dmp_method(const MethodData& d, const MethodConfig& c, std::ostream*) {
  if (d.pixels.size() != 0) throw std::invalid_argument("dmp: cannot train on images");
  if (d.t.size() == 0)
    throw std::invalid_argument("dmp: a time-indexed method needs the demos' sample times (MethodData::t)");
  DmpResult r;
  MethodFit fit;
  fit.model =
      std::make_shared<DmpModel>(DmpModel::fit(d.x, d.xdot, d.t, d.demo_of_sample, d.attractor, c.dmp, &r));
  fit.summary = {{"demos", r.demos}, {"tau", r.tau}, {"forcing_r2", r.forcing_r2}};
  fit.seconds = r.seconds;
  return fit;
}

template <typename T>
std::shared_ptr<Model> read_fields(const nlohmann::json& file, int state_dim, int controlled_dim) {
  return T::from_fields(file, state_dim, controlled_dim);
}

}  // namespace

const std::vector<Method>& methods() {
  // One entry per method folder under src/andp/methods/.
  static const std::vector<Method> registry = {
      {"andp", "stable ANDP (state MLP or image CNN)", {}, true, read_fields<AndpModel>, train_andp_method},
      {"bc",
       "behaviour-cloning baseline (state MLP or image CNN)",
       {"cnn_bc"},
       true,
       read_fields<BcModel>,
       train_bc_method},
      {"seds", "SEDS (stable GMM dynamical system)", {}, false, read_fields<SedsModel>, train_seds_method},
      {"lpvds",
       "LPV-DS (GMM-mixed linear systems with a learned quadratic Lyapunov function, EM-GMM + P-QLF)",
       {},
       false,
       read_fields<LpvdsModel>,
       train_lpvds_method},
      {"dmp",
       "discrete DMP (Ijspeert et al. 2013; time-indexed, not a velocity field over the state)",
       {},
       false,
       read_fields<DmpModel>,
       train_dmp_method},
  };
  return registry;
}

const Method& find_method(const std::string& name) {
  for (const auto& m : methods()) {
    if (m.name == name) return m;
    for (const auto& alias : m.file_aliases)
      if (alias == name) return m;
  }
  throw std::invalid_argument("unknown method '" + name + "' (expected " + method_names_text() + ")");
}

std::string method_names_text(const std::string& last_separator) {
  std::string out;
  const auto& all = methods();
  for (size_t k = 0; k < all.size(); ++k)
    out += (k == 0 ? "" : k + 1 == all.size() ? last_separator : ", ") + all[k].name;
  return out;
}

}  // namespace andp
