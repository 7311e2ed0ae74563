#pragma once
// Reading JSON with errors that name the file: every model, results, shard, thresholds, recipe and data-set
// file of the project is parsed through here, with a nesting-depth limit so that a hostile file (an array
// nested a million deep) is refused while parsing instead of overflowing the stack later, in dump() or in
// the caller's recursive reads. No file the project writes nests deeper than about ten levels.
#include <istream>
#include <string>

#include <nlohmann/json.hpp>

namespace andp {

inline constexpr int kMaxJsonDepth = 64;

// Parses `in` (or `text`). Throws nlohmann::json::parse_error on malformed JSON, and std::runtime_error
// "JSON nested deeper than 64 levels" on a document deeper than kMaxJsonDepth.
nlohmann::json parse_json(std::istream& in);
nlohmann::json parse_json(const std::string& text);

// The parsed content of `path`. Throws std::runtime_error "<path>: cannot open<hint>" when the file cannot be
// read, "<path>: not valid JSON: <parser message>" when it does not parse and "<path>: JSON nested deeper
// than 64 levels" when it is too deep. `hint` (e.g. " (not a data set folder?)") is appended to the first
// message only.
nlohmann::json read_json_file(const std::string& path, const std::string& hint = "");

}  // namespace andp
