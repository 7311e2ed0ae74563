#pragma once
// Reading a JSON file with errors that name it: every tool, driver and data-set reader of the project reads
// its JSON inputs through this one function.
#include <string>

#include <nlohmann/json.hpp>

namespace andp {

// The parsed content of `path`. Throws std::runtime_error "<path>: cannot open<hint>" when the file cannot be
// read and "<path>: not valid JSON: <parser message>" when it does not parse. `hint` (e.g. " (not a data
// set folder?)") is appended to the first message only.
nlohmann::json read_json_file(const std::string& path, const std::string& hint = "");

}  // namespace andp
