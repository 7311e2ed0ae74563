#include "andp/io/model_io.hpp"

#include <stdexcept>

#include "andp/core/limits.hpp"
#include "andp/io/method_registry.hpp"
#include "common/input_file.hpp"
#include "common/json_file.hpp"
#include "common/run_info.hpp"

namespace andp {
namespace {

const Model& require(const std::shared_ptr<Model>& model) {
  if (!model) throw std::runtime_error("model file holds no model");
  return *model;
}

}  // namespace

std::string ModelFile::kind() const { return require(model).kind(); }
int ModelFile::state_dim() const { return require(model).state_dim(); }
int ModelFile::controlled_dim() const { return require(model).controlled_dim(); }
Vec ModelFile::attractor() const { return require(model).attractor(); }
bool ModelFile::needs_image() const { return require(model).needs_image(); }
std::unique_ptr<VelocityField> ModelFile::make_policy() const { return require(model).make_policy(); }
std::unique_ptr<ImageVelocityField> ModelFile::make_image_policy() const {
  return require(model).make_image_policy();
}

std::shared_ptr<AndpModel> ModelFile::andp() const {
  auto a = as<AndpModel>();
  if (!a) throw std::runtime_error("model kind '" + kind() + "' is not an ANDP");
  return a;
}

nlohmann::json model_to_json(const ModelFile& m) {
  nlohmann::json j;
  j["format"] = kModelFormat;
  j["version"] = kModelFormatVersion;
  j["kind"] = m.kind();
  j["state_dim"] = m.state_dim();
  j["controlled_dim"] = m.controlled_dim();
  j["state_names"] = m.state_names;
  m.model->write_fields(j);
  j["training"] = m.training.is_null() ? nlohmann::json::object() : m.training;
  j["provenance"] = m.provenance.is_null() ? to_json(collect_run_info()) : m.provenance;
  return j;
}

ModelFile model_from_json(const nlohmann::json& j, const std::string& source) {
  try {
    if (!j.is_object() || j.value("format", "") != kModelFormat)
      throw std::runtime_error("not an ANDP model file (field 'format' must be \"" +
                               std::string(kModelFormat) + "\")");
    const int version = read_json_int(j, "version", 0);
    if (version != kModelFormatVersion)
      throw std::runtime_error("unsupported version " + std::to_string(version) +
                               " (this build reads version " + std::to_string(kModelFormatVersion) + ")");
    ModelFile m;
    if (!j.contains("kind") || !j.at("kind").is_string())
      throw std::runtime_error("field 'kind' must be a string");
    const std::string kind = j.at("kind").get<std::string>();
    const int d = read_json_int(j, "state_dim", 1, kMaxStateDim);
    const int dc = read_json_int(j, "controlled_dim", 1, d);
    if (j.contains("state_names")) {
      const auto& names = j.at("state_names");
      if (!names.is_array() || names.size() > static_cast<size_t>(d))
        throw std::runtime_error("field 'state_names' must be an array of at most state_dim strings");
      m.state_names = names.get<std::vector<std::string>>();
    }
    if (!m.state_names.empty() && static_cast<int>(m.state_names.size()) != d)
      throw std::runtime_error("field 'state_names' has " + std::to_string(m.state_names.size()) +
                               " entries, state_dim is " + std::to_string(d));
    const Method* method = nullptr;
    try {
      method = &find_method(kind);
    } catch (const std::invalid_argument&) {
      throw std::runtime_error("unknown model kind '" + excerpt(kind) + "' (expected " + method_names_text() +
                               ")");
    }
    m.model = method->from_fields(j, d, dc);
    // A state model must be usable as a state policy (e.g. an ANDP whose network reads less than the
    // state): refused here, naming the file, instead of failing later in the control loop.
    if (!m.model->needs_image()) {
      try {
        m.model->make_policy();
      } catch (const std::invalid_argument& e) {
        throw std::runtime_error(std::string("the model cannot be evaluated as a state policy: ") + e.what());
      }
    }
    if (j.contains("training")) m.training = j.at("training");
    if (j.contains("provenance")) m.provenance = j.at("provenance");
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(source + ": malformed model file: " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error(source + ": " + e.what());
  }
}

void save_model(const std::string& path, const ModelFile& model) {
  write_file_atomic(path, model_to_json(model).dump(1) + "\n");
}

ModelFile load_model(const std::string& path) {
  const std::string text = read_input_file(path, "model file");
  if (text.empty()) throw std::runtime_error(path + ": model file is empty");
  nlohmann::json j;
  try {
    j = parse_json(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not valid JSON (truncated or corrupt?): " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  return model_from_json(j, path);
}

}  // namespace andp
