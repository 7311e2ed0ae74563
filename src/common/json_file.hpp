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

// The parsed content of `path`. Throws std::runtime_error "<path>: <problem><hint>" when the file cannot be
// read (missing, not a regular file, above kMaxInputFileBytes), "<path>: not valid JSON: <parser message>"
// when it does not parse and "<path>: JSON nested deeper than 64 levels" when it is too deep. `hint` (e.g. "
// (not a data set folder?)") is appended to the first message only.
nlohmann::json read_json_file(const std::string& path, const std::string& hint = "");

// What an error message quotes of a value a file or option gave: the text (or JSON) itself when short, its
// first `max_chars` characters and its length otherwise, so that a 5 MB field does not make a 5 MB message.
std::string excerpt(const std::string& text, std::size_t max_chars = 80);
std::string json_excerpt(const nlohmann::json& value, std::size_t max_chars = 80);
// A number as error messages quote it: 6 significant digits.
std::string number_excerpt(double value);

// The integer `value` holds, which must lie in [lo, hi]. Throws std::runtime_error "field '<field>' must be
// an integer in [lo, hi], got <value>" for anything else: a fraction (32.5), a string, a number beyond the
// range (2^32 + 2 would otherwise wrap to 2 in an int).
long long read_json_integer(const nlohmann::json& value, const std::string& field, long long lo,
                            long long hi);

}  // namespace andp
