#include "sim/scene.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/input_file.hpp"

namespace andp::sim {
namespace {

std::mutex g_log_mutex;
LogCallback g_log_callback = [](const std::string& msg) { std::cerr << "MuJoCo warning: " << msg << "\n"; };

// MuJoCo is C, built with unwind tables (Debian's default on x86-64 and arm64), so the exception propagates
// through its frames; returning instead would let MuJoCo carry on with a broken state.
void throw_mujoco_error(const char* msg) { throw std::runtime_error(std::string("MuJoCo error: ") + msg); }

void log_mujoco_warning(const char* msg) {
  std::lock_guard<std::mutex> lock(g_log_mutex);
  if (g_log_callback) g_log_callback(msg);
}

std::string attribute(const std::string& text, const std::string& element, const std::string& attr) {
  const std::regex re("<" + element + "\\b[^>]*\\b" + attr + "\\s*=\\s*\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(text, m, re) ? m[1].str() : std::string();
}

// MuJoCo's own messages for a missing texture or include name the element but not the file: check the files
// first. Paths resolve against the main file's folder (+ texturedir/meshdir), as MuJoCo resolves them.
// Includes are always followed: MuJoCo 2.2 loops forever (and grows memory) on a file that includes itself.
void check_referenced_files(const std::filesystem::path& main_file, bool check_assets) {
  namespace fs = std::filesystem;
  constexpr size_t kMaxIncludedFiles = 1000;
  const fs::path base = main_file.parent_path();
  std::vector<fs::path> files{main_file};
  std::vector<size_t> included_by{0};  // index of the file whose <include> named files[i]
  std::vector<std::string> texts;
  for (size_t i = 0; i < files.size(); ++i) {
    texts.push_back(read_text(files[i], i == 0 ? "scene file" : "included file"));
    const std::regex include_re("<include\\b[^>]*\\bfile\\s*=\\s*\"([^\"]*)\"");
    for (auto it = std::sregex_iterator(texts[i].begin(), texts[i].end(), include_re);
         it != std::sregex_iterator(); ++it) {
      const fs::path inc = base / (*it)[1].str();
      if (!fs::exists(inc))
        throw std::runtime_error("scene '" + main_file.string() + "': included file '" + (*it)[1].str() +
                                 "' (referenced in '" + files[i].string() + "', resolved as '" +
                                 inc.string() + "') does not exist");
      std::error_code ec;
      const fs::path canonical = fs::weakly_canonical(inc, ec);
      std::string chain = inc.string();
      for (size_t k = i;; k = included_by[k]) {
        chain = files[k].string() + " -> " + chain;
        if (fs::weakly_canonical(files[k], ec) == canonical)
          throw std::runtime_error("scene '" + main_file.string() + "': include cycle: " + chain);
        if (k == 0) break;
      }
      if (files.size() >= kMaxIncludedFiles)
        throw std::runtime_error("scene '" + main_file.string() + "': more than " +
                                 std::to_string(kMaxIncludedFiles) + " included files");
      files.push_back(inc);
      included_by.push_back(i);
    }
  }
  if (!check_assets) return;
  std::string texturedir, meshdir, assetdir;
  for (const auto& t : texts) {
    if (auto v = attribute(t, "compiler", "texturedir"); !v.empty()) texturedir = v;
    if (auto v = attribute(t, "compiler", "meshdir"); !v.empty()) meshdir = v;
    if (auto v = attribute(t, "compiler", "assetdir"); !v.empty()) assetdir = v;
  }
  if (texturedir.empty()) texturedir = assetdir;
  if (meshdir.empty()) meshdir = assetdir;
  for (size_t i = 0; i < files.size(); ++i) {
    for (const auto& [element, dir] : {std::pair<std::string, std::string>{"texture", texturedir},
                                       std::pair<std::string, std::string>{"mesh", meshdir},
                                       std::pair<std::string, std::string>{"hfield", assetdir}}) {
      const std::regex re("<" + element + "\\b[^>]*\\bfile\\s*=\\s*\"([^\"]*)\"");
      for (auto it = std::sregex_iterator(texts[i].begin(), texts[i].end(), re); it != std::sregex_iterator();
           ++it) {
        const fs::path f = base / dir / (*it)[1].str();
        if (!fs::exists(f))
          throw std::runtime_error("scene '" + main_file.string() + "': " + element + " file '" +
                                   (*it)[1].str() + "' (referenced in '" + files[i].string() +
                                   "', resolved as '" + f.string() + "') does not exist");
      }
    }
  }
}

const char* type_name(mjtObj type) {
  switch (type) {
    case mjOBJ_BODY:
      return "body";
    case mjOBJ_SITE:
      return "site";
    case mjOBJ_CAMERA:
      return "camera";
    case mjOBJ_JOINT:
      return "joint";
    case mjOBJ_GEOM:
      return "geom";
    case mjOBJ_MATERIAL:
      return "material";
    case mjOBJ_ACTUATOR:
      return "actuator";
    case mjOBJ_TEXTURE:
      return "texture";
    default:
      return "object";
  }
}

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = log_mujoco_warning;
  });
}

void set_mujoco_log_callback(LogCallback callback) {
  install_mujoco_handlers();
  std::lock_guard<std::mutex> lock(g_log_mutex);
  g_log_callback = std::move(callback);
}

Scene::Scene(const std::string& xml_path) : Scene(SceneConfig{xml_path, true}) {}

Scene::Scene(const SceneConfig& config) : config_(config) {
  install_mujoco_handlers();
  if (config_.xml_path.empty()) throw std::runtime_error("Scene: empty scene file path");
  check_referenced_files(config_.xml_path, config_.check_asset_files);
  char error[1024] = "";
  mjModel* m = nullptr;
  try {
    m = mj_loadXML(config_.xml_path.c_str(), nullptr, error, sizeof(error));
  } catch (const std::exception& e) {
    throw std::runtime_error("failed to load scene '" + config_.xml_path + "': " + e.what());
  }
  if (!m) throw std::runtime_error("failed to load scene '" + config_.xml_path + "': " + error);
  model_.reset(m);
  data_ = make_data();
  mj_forward(model_.get(), data_.get());
}

Scene::Scene(const XmlText& xml) : config_{xml.label, false} {
  install_mujoco_handlers();
  if (xml.text.empty()) throw std::runtime_error("scene '" + xml.label + "': empty MJCF text");
  // mjVFS holds 2000 file names inline (~2 MB): heap, not stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "generated_scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.text.size())) != 0)
    throw std::runtime_error("scene '" + xml.label + "': cannot allocate the in-memory file");
  std::memcpy(vfs->filedata[vfs->nfile - 1], xml.text.data(), xml.text.size());
  char error[1024] = "";
  mjModel* m = nullptr;
  try {
    m = mj_loadXML(name, vfs.get(), error, sizeof(error));
  } catch (const std::exception& e) {
    mj_deleteVFS(vfs.get());
    throw std::runtime_error("failed to load scene generated from '" + xml.label + "': " + e.what());
  }
  mj_deleteVFS(vfs.get());
  if (!m) throw std::runtime_error("failed to load scene generated from '" + xml.label + "': " + error);
  model_.reset(m);
  data_ = make_data();
  mj_forward(model_.get(), data_.get());
}

DataPtr Scene::make_data() const {
  mjData* d = mj_makeData(model_.get());
  if (!d) throw std::runtime_error("scene '" + config_.xml_path + "': mj_makeData failed (out of memory?)");
  return DataPtr(d);
}

int Scene::id(mjtObj type, const std::string& name) const {
  const int i = mj_name2id(model_.get(), type, name.c_str());
  if (i < 0)
    throw std::runtime_error("scene '" + config_.xml_path + "' has no " + type_name(type) + " named '" +
                             name + "'");
  return i;
}

std::string read_text(const std::filesystem::path& path, const std::string& what) {
  return read_input_file(path.string(), what);
}

}  // namespace andp::sim
