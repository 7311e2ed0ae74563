#include "sim/texture_files.hpp"

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <sys/stat.h>

#include "common/input_file.hpp"

namespace andp::sim {

namespace {

std::string folder_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

bool is_absolute(const std::string& p) { return !p.empty() && p[0] == '/'; }

std::string join(const std::string& dir, const std::string& file) {
  if (is_absolute(file) || dir.empty()) return file;
  return dir.back() == '/' ? dir + file : dir + "/" + file;
}

bool is_regular_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string read_text(const std::string& path, const std::string& referenced_from) {
  std::string text;
  try {
    text = read_input_file(path, "model XML");
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(e.what() +
                             (referenced_from.empty() ? "" : " (included from '" + referenced_from + "')"));
  }
  static const std::regex comment("<!--[\\s\\S]*?-->");
  return std::regex_replace(text, comment, "");
}

// Attribute `name` of a tag body such as ` name="x" file='y.png'`; empty when absent.
std::string attribute(const std::string& tag_body, const std::string& name) {
  const std::regex re("(^|\\s)" + name + "\\s*=\\s*(\"([^\"]*)\"|'([^']*)')");
  std::smatch m;
  if (!std::regex_search(tag_body, m, re)) return {};
  return m[3].matched ? m[3].str() : m[4].str();
}

std::vector<std::string> tag_bodies(const std::string& text, const std::string& tag) {
  const std::regex re("<\\s*" + tag + "\\b([^>]*)>");
  std::vector<std::string> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it) {
    out.push_back((*it)[1].str());
  }
  return out;
}

}  // namespace

std::vector<TextureFileRef> referenced_texture_files(const std::string& xml_path) {
  const std::string model_dir = folder_of(xml_path);
  // Read the main file and its includes (include paths are relative to the main file's folder too).
  std::vector<std::pair<std::string, std::string>> files;  // path, text
  std::set<std::string> seen;
  std::vector<std::pair<std::string, std::string>> todo = {{xml_path, ""}};
  while (!todo.empty()) {
    const auto [path, from] = todo.back();
    todo.pop_back();
    if (!seen.insert(path).second) continue;
    files.emplace_back(path, read_text(path, from));
    for (const auto& body : tag_bodies(files.back().second, "include")) {
      const std::string inc = attribute(body, "file");
      if (!inc.empty()) todo.emplace_back(join(model_dir, inc), path);
    }
  }
  std::string texturedir;
  for (const auto& [path, text] : files) {
    for (const auto& body : tag_bodies(text, "compiler")) {
      std::string dir = attribute(body, "texturedir");
      if (dir.empty()) dir = attribute(body, "assetdir");
      if (!dir.empty() && texturedir.empty()) texturedir = dir;
    }
  }
  const std::string tex_dir = join(model_dir, texturedir);
  static const char* const kAttributes[] = {"file",     "fileright", "fileleft", "fileup",
                                            "filedown", "filefront", "fileback"};
  std::vector<TextureFileRef> refs;
  for (const auto& [path, text] : files) {
    for (const auto& body : tag_bodies(text, "texture")) {
      for (const char* attr : kAttributes) {
        const std::string file = attribute(body, attr);
        if (!file.empty()) refs.push_back({join(tex_dir, file), path, attr});
      }
    }
  }
  return refs;
}

void check_texture_files(const std::string& xml_path) {
  for (const auto& ref : referenced_texture_files(xml_path)) {
    if (!is_regular_file(ref.path)) {
      throw std::runtime_error("texture file '" + ref.path + "' not found (referenced by <texture " +
                               ref.attribute + "=..> in '" + ref.xml_file + "')");
    }
  }
}

}  // namespace andp::sim
