#pragma once
// The thresholds file of the CI regression check (benchmarks/regression_thresholds.json, read by
// check_regression): an object of drivers ("_"-prefixed keys are comments), each a non-empty object of
// metrics, each bound an object of "min" and/or "max" finite numbers and nothing else.
#include <string>

#include <nlohmann/json.hpp>

namespace andp {

// A thresholds file that checks nothing must not pass: throws std::runtime_error "<source>: <entry>:
// <problem>" for anything but the form above, including `{}`, `null`, only comments, an empty driver and a
// misspelled bound ({"minimum": 1}).
void validate_thresholds(const nlohmann::json& thresholds, const std::string& source);

// parse_json (nesting-depth limit) then validate_thresholds. Throws nlohmann::json::parse_error on malformed
// JSON and std::runtime_error otherwise.
nlohmann::json parse_thresholds(const std::string& text, const std::string& source);

}  // namespace andp
