#include "support/saved_models.hpp"

#include <filesystem>
#include <stdexcept>

#include "andp/data/demo_csv.hpp"
#include "common/eigen_json.hpp"
#include "common/run_info.hpp"

namespace andp::bench {
namespace {

void check_stem(const std::string& name) {
  bool ok = !name.empty() && name.front() != '.';
  for (const char c : name)
    ok = ok && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                c == '_' || c == '-');
  if (!ok) throw std::invalid_argument("--save-models: '" + name + "' is not a plain file name");
}

}  // namespace

ModelFile driver_model_file(std::shared_ptr<Model> model, const Mat& x, std::vector<std::string> state_names,
                            nlohmann::json training) {
  if (!training.is_object()) throw std::invalid_argument("driver_model_file: training must be an object");
  if (x.cols() == 0) throw std::invalid_argument("driver_model_file: no training states");
  ModelFile file;
  file.model = std::move(model);
  file.state_names = std::move(state_names);
  const Vec lo = x.rowwise().minCoeff(), hi = x.rowwise().maxCoeff();
  nlohmann::json& data = training["data"];
  if (data.is_null()) data = nlohmann::json::object();
  data["samples"] = x.cols();
  data["box_lo"] = nlohmann::json(lo);
  data["box_hi"] = nlohmann::json(hi);
  file.training = std::move(training);
  file.provenance = to_json(collect_run_info());
  return file;
}

nlohmann::json method_training(const std::string& method, const MethodConfig& mc, nlohmann::json result,
                               const nlohmann::json& velocity) {
  nlohmann::json j = nlohmann::json::object();
  if (method == "seds") {
    j["seds"] = nlohmann::json(mc.seds);
  } else if (method == "lpvds") {
    j["lpvds"] = nlohmann::json(mc.lpvds);
  } else if (method == "dmp") {
    j["dmp"] = nlohmann::json(mc.dmp);
  } else {
    j["learner"] = nlohmann::json(mc.learner);
    j["trainer"] = nlohmann::json(mc.trainer);
  }
  if (!velocity.is_null()) j["velocity"] = velocity;
  j["result"] = std::move(result);
  return j;
}

void save_driver_model(const DriverOptions& o, const std::string& name, const ModelFile& file) {
  if (!saving_models(o)) return;
  check_stem(name);
  std::filesystem::create_directories(o.save_models_dir);
  save_model(o.save_models_dir + "/" + name + ".json", file);
}

void save_trained_model(const DriverOptions& o, const std::string& name, const Trained& t,
                        const Recipe& recipe, uint64_t seed, const Mat& x,
                        const std::vector<std::string>& state_names, nlohmann::json data,
                        const nlohmann::json& velocity) {
  if (!saving_models(o)) return;
  nlohmann::json training = method_training(t.method, method_config(recipe, seed), t.fit, velocity);
  training["data"] = std::move(data);
  save_driver_model(o, name, driver_model_file(t.model, x, state_names, std::move(training)));
}

void save_driver_demos(const DriverOptions& o, const std::string& name, const DemoSet& demos) {
  if (!saving_models(o)) return;
  check_stem(name);
  std::filesystem::create_directories(o.save_models_dir);
  DemoSet copy = demos;
  copy.source = o.save_models_dir + "/" + name + ".csv";
  save_demo_csv(copy.source, copy);
}

}  // namespace andp::bench
