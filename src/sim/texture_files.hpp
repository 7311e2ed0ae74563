#pragma once
// MuJoCo 2.2's texture-load error does not say which file is missing. These helpers list the texture files a
// model XML refers to (following <include file=..>) and resolve them the way MuJoCo does: relative to the
// MAIN XML's folder, through <compiler texturedir=..> (or assetdir) when set; absolute paths as they are.
// Call check_texture_files(path) before mj_loadXML to get an error that names the file.
//
// This is a light scan (comments stripped, attributes read with regular expressions), not a full XML parser:
// it finds <texture file|fileright|fileleft|fileup|filedown|filefront|fileback="..."> attributes.
#include <string>
#include <vector>

namespace andp::sim {

struct TextureFileRef {
  std::string path;       // resolved path, as MuJoCo will open it
  std::string xml_file;   // the XML file whose <texture> names it
  std::string attribute;  // e.g. "file"
};

// Throws std::runtime_error naming the XML file when it (or an included file) cannot be read.
std::vector<TextureFileRef> referenced_texture_files(const std::string& xml_path);

// Throws std::runtime_error naming the missing texture file and the XML that refers to it.
void check_texture_files(const std::string& xml_path);

}  // namespace andp::sim
