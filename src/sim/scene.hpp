#pragma once
// Loading a MuJoCo scene and owning its mjModel / mjData (RAII), with name lookups that fail loudly.
//
// MuJoCo's default error handler prints "Press Enter" and calls exit(1), and warnings go to MUJOCO_LOG.TXT in
// the working folder. Constructing a Scene (or calling install_mujoco_handlers()) replaces both process-wide:
// errors throw std::runtime_error carrying MuJoCo's message, warnings go to the log callback.
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include <mujoco/mujoco.h>

#include "common/config_json.hpp"

namespace andp::sim {

// The whole file as text; throws std::runtime_error "<what> '<path>': <problem>" if it is missing, not a
// regular file or too large (common/input_file.hpp).
std::string read_text(const std::filesystem::path& path, const std::string& what);

using LogCallback = std::function<void(const std::string& message)>;

// Installs the throwing error handler and the warning handler (idempotent, thread-safe).
void install_mujoco_handlers();
// Where MuJoCo warnings go (default: stderr, prefixed "MuJoCo warning: "). Pass nullptr to drop warnings.
void set_mujoco_log_callback(LogCallback callback);

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

struct SceneConfig {
  std::string xml_path;           // MJCF file; relative paths inside resolve against its folder
  bool check_asset_files = true;  // check texture/mesh/include files exist before MuJoCo parses (names them)
};
ANDP_CONFIG_JSON(SceneConfig, xml_path, check_asset_files)

// A scene given as MJCF text rather than a file (a generated scene). It must be self-contained (no
// <include>, no asset files): it is parsed from an in-memory virtual file system. `label` names it in
// error messages (say, the template file it was generated from).
struct XmlText {
  std::string text;
  std::string label;
};

// One loaded scene: the model and one mjData for it. Not copyable (owns C resources), movable.
class Scene {
 public:
  explicit Scene(const std::string& xml_path);
  explicit Scene(const SceneConfig& config);
  explicit Scene(const XmlText& xml);

  mjModel* model() { return model_.get(); }
  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }
  const std::string& path() const { return config_.xml_path; }
  const SceneConfig& config() const { return config_; }

  // A further mjData for the same model (one per thread).
  DataPtr make_data() const;

  // Id of a named object; throws std::runtime_error naming the object kind, the name and the scene file.
  int id(mjtObj type, const std::string& name) const;
  int body_id(const std::string& name) const { return id(mjOBJ_BODY, name); }
  int site_id(const std::string& name) const { return id(mjOBJ_SITE, name); }
  int camera_id(const std::string& name) const { return id(mjOBJ_CAMERA, name); }
  int joint_id(const std::string& name) const { return id(mjOBJ_JOINT, name); }
  int geom_id(const std::string& name) const { return id(mjOBJ_GEOM, name); }
  int material_id(const std::string& name) const { return id(mjOBJ_MATERIAL, name); }
  int actuator_id(const std::string& name) const { return id(mjOBJ_ACTUATOR, name); }

 private:
  SceneConfig config_;
  ModelPtr model_;
  DataPtr data_;
};

}  // namespace andp::sim
