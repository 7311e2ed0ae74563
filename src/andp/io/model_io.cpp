#include "andp/io/model_io.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/run_info.hpp"

namespace andp {
namespace {

std::vector<double> to_vector(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// Reads a numeric array field, checking length and finiteness, with errors that name the field.
Vec read_vector(const nlohmann::json& j, const std::string& field, int expected_size) {
  if (!j.contains(field)) throw std::runtime_error("missing field '" + field + "'");
  const auto& a = j.at(field);
  if (!a.is_array()) throw std::runtime_error("field '" + field + "' must be an array of numbers");
  if (expected_size >= 0 && static_cast<int>(a.size()) != expected_size)
    throw std::runtime_error("field '" + field + "': expected " + std::to_string(expected_size) +
                             " numbers, found " + std::to_string(a.size()));
  Vec v(a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    if (!a[k].is_number() || !std::isfinite(a[k].get<double>()))
      throw std::runtime_error("field '" + field + "[" + std::to_string(k) + "]' is not a finite number");
    v[k] = a[k].get<double>();
  }
  return v;
}

int read_int(const nlohmann::json& j, const std::string& field) {
  if (!j.contains(field) || !j.at(field).is_number_integer())
    throw std::runtime_error("field '" + field + "' must be an integer");
  return j.at(field).get<int>();
}

}  // namespace

int ModelFile::state_dim() const {
  if (andp) return andp->config().state_dim;
  if (bc) return bc->state_dim();
  if (seds) return seds->dim();
  if (cnn_bc) return cnn_bc->state_dim();
  throw std::runtime_error("model file holds no model");
}
int ModelFile::controlled_dim() const {
  if (andp) return andp->config().controlled_dim;
  if (bc) return bc->controlled_dim();
  if (seds) return seds->dim();  // SEDS has no non-controlled state
  if (cnn_bc) return cnn_bc->controlled_dim();
  throw std::runtime_error("model file holds no model");
}
Vec ModelFile::attractor() const {
  if (andp) return andp->attractor();
  if (bc) return bc->attractor();
  if (seds) return seds->attractor();
  if (cnn_bc) return cnn_bc->attractor();
  throw std::runtime_error("model file holds no model");
}

bool ModelFile::needs_image() const { return cnn_bc || (andp && andp->network().kind() == "cnn"); }

std::unique_ptr<VelocityField> ModelFile::make_policy() const {
  if (needs_image())
    throw std::runtime_error("model kind '" + kind +
                             "' with a cnn network needs camera images: it cannot run "
                             "as a state-only policy (use make_image_policy and set_image)");
  if (andp) return std::make_unique<AndpStatePolicy>(andp);
  if (bc) return std::make_unique<BcPolicy>(bc);
  if (seds) return std::make_unique<SedsPolicy>(seds);
  throw std::runtime_error("model file holds no model");
}

std::unique_ptr<ImageVelocityField> ModelFile::make_image_policy() const {
  if (!needs_image())
    throw std::runtime_error("model kind '" + kind + "' has no image network: use make_policy");
  if (andp) return std::make_unique<AndpImagePolicy>(andp);
  return std::make_unique<CnnBcPolicy>(cnn_bc);
}

nlohmann::json model_to_json(const ModelFile& m) {
  nlohmann::json j;
  j["format"] = kModelFormat;
  j["version"] = kModelFormatVersion;
  j["kind"] = m.kind;
  j["state_dim"] = m.state_dim();
  j["controlled_dim"] = m.controlled_dim();
  j["state_names"] = m.state_names;
  if (m.kind == "andp") {
    const auto& a = *m.andp;
    j["andp"] = {{"num_systems", a.config().num_systems},
                 {"eps", a.config().eps},
                 {"learned_metric", a.config().learned_metric},
                 {"attractor", to_vector(a.attractor())}};
    j["network"] = a.network().to_json();
    j["num_params"] = a.num_params();
    j["params"] = to_vector(a.params());
  } else if (m.kind == "bc") {
    const auto& b = *m.bc;
    j["bc"] = {{"output_scale", to_vector(b.output_scale())}, {"attractor", to_vector(b.attractor())}};
    j["network"] = b.network().to_json();
    j["num_params"] = b.num_params();
    j["params"] = to_vector(b.params());
  } else if (m.kind == "seds") {
    if (!m.seds) throw std::runtime_error("model kind 'seds' but no SEDS model set");
    j["seds"] = m.seds->to_json();
  } else if (m.kind == "cnn_bc") {
    const auto& b = *m.cnn_bc;
    j["cnn_bc"] = {{"output_scale", to_vector(b.output_scale())}, {"attractor", to_vector(b.attractor())}};
    j["network"] = b.network().to_json();
    j["num_params"] = b.num_params();
    j["params"] = to_vector(b.params());
  } else {
    throw std::runtime_error("model kind '" + m.kind + "' cannot be saved");
  }
  j["training"] = m.training.is_null() ? nlohmann::json::object() : m.training;
  j["provenance"] = m.provenance.is_null() ? to_json(collect_run_info()) : m.provenance;
  return j;
}

ModelFile model_from_json(const nlohmann::json& j, const std::string& source) {
  try {
    if (!j.is_object() || j.value("format", "") != kModelFormat)
      throw std::runtime_error("not an ANDP model file (field 'format' must be \"" +
                               std::string(kModelFormat) + "\")");
    const int version = read_int(j, "version");
    if (version != kModelFormatVersion)
      throw std::runtime_error("unsupported version " + std::to_string(version) +
                               " (this build reads version " + std::to_string(kModelFormatVersion) + ")");
    ModelFile m;
    m.kind = j.at("kind").get<std::string>();
    const int d = read_int(j, "state_dim"), dc = read_int(j, "controlled_dim");
    if (d < 1 || dc < 1 || dc > d)
      throw std::runtime_error("fields 'state_dim'/'controlled_dim' are inconsistent");
    if (j.contains("state_names")) m.state_names = j.at("state_names").get<std::vector<std::string>>();
    if (!m.state_names.empty() && static_cast<int>(m.state_names.size()) != d)
      throw std::runtime_error("field 'state_names' has " + std::to_string(m.state_names.size()) +
                               " entries, state_dim is " + std::to_string(d));
    if (m.kind == "seds") {
      // A SEDS model is a GMM-based DS, no network: its parameters are the "seds" object.
      if (d != dc)
        throw std::runtime_error(
            "a seds model controls its whole state: state_dim must equal controlled_dim");
      if (!j.contains("seds")) throw std::runtime_error("missing field 'seds'");
      m.seds = std::make_shared<SedsModel>(SedsModel::from_json(j.at("seds")));
      if (m.seds->dim() != d)
        throw std::runtime_error("field 'seds.dim' is " + std::to_string(m.seds->dim()) +
                                 " but state_dim is " + std::to_string(d));
      if (j.contains("training")) m.training = j.at("training");
      if (j.contains("provenance")) m.provenance = j.at("provenance");
      return m;
    }
    if (!j.contains("network")) throw std::runtime_error("missing field 'network'");
    auto network = weight_network_from_json(j.at("network"));
    const int num_params = read_int(j, "num_params");
    const Vec params = read_vector(j, "params", num_params);
    if (m.kind == "andp") {
      const auto& a = j.at("andp");
      AndpConfig cfg;
      cfg.state_dim = d;
      cfg.controlled_dim = dc;
      cfg.num_systems = read_int(a, "num_systems");
      cfg.eps = a.at("eps").get<double>();
      if (!(cfg.eps > 0) || !std::isfinite(cfg.eps)) throw std::runtime_error("field 'andp.eps' must be > 0");
      if (a.contains("learned_metric")) {  // absent in files written before the metric existed: R = I
        if (!a.at("learned_metric").is_boolean())
          throw std::runtime_error("field 'andp.learned_metric' must be true or false");
        cfg.learned_metric = a.at("learned_metric").get<bool>();
      }
      const Vec attractor = read_vector(a, "attractor", dc);
      m.andp = std::make_shared<AndpModel>(cfg, std::move(network), attractor);
      if (m.andp->num_params() != num_params)
        throw std::runtime_error("field 'num_params' is " + std::to_string(num_params) +
                                 " but the architecture has " + std::to_string(m.andp->num_params()));
      m.andp->set_params(params);
    } else if (m.kind == "bc") {
      const auto& b = j.at("bc");
      const auto* mlp = dynamic_cast<const Mlp*>(network.get());
      if (!mlp) throw std::runtime_error("a bc model needs an mlp network");
      m.bc = std::make_shared<BcModel>(d, dc, *mlp, read_vector(b, "output_scale", dc),
                                       read_vector(b, "attractor", dc));
      if (m.bc->num_params() != num_params)
        throw std::runtime_error("field 'num_params' does not match the network");
      m.bc->set_params(params);
    } else if (m.kind == "cnn_bc") {
      if (!j.contains("cnn_bc")) throw std::runtime_error("missing field 'cnn_bc'");
      const auto& b = j.at("cnn_bc");
      const auto* cnn = dynamic_cast<const Cnn*>(network.get());
      if (!cnn) throw std::runtime_error("field 'network': a cnn_bc model needs a cnn network");
      if (d != dc || cnn->config().controlled_dim != dc)
        throw std::runtime_error(
            "fields 'state_dim'/'controlled_dim' must both equal the cnn's controlled_dim");
      m.cnn_bc = std::make_shared<CnnBcModel>(*cnn, read_vector(b, "output_scale", dc),
                                              read_vector(b, "attractor", dc));
      if (m.cnn_bc->num_params() != num_params)
        throw std::runtime_error("field 'num_params' does not match the network");
      m.cnn_bc->set_params(params);
    } else {
      throw std::runtime_error("unknown model kind '" + m.kind + "' (expected andp, bc, seds or cnn_bc)");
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
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open model file");
  std::stringstream ss;
  ss << in.rdbuf();
  if (ss.str().empty()) throw std::runtime_error(path + ": model file is empty");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(path + ": not valid JSON (truncated or corrupt?): " + e.what());
  }
  return model_from_json(j, path);
}

}  // namespace andp
