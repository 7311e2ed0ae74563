// libFuzzer target: the model file reader (parse_json + model_from_json, as load_model does). Any input must
// be refused with an exception or give a model that is usable as read: it writes back a file that reads back,
// and its policy evaluates (at the attractor and beside it) without an exception. A crash, a sanitizer
// report, a hang (libFuzzer's -timeout) or an oversized allocation (-rss_limit_mb) is a bug.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include "andp/io/model_io.hpp"
#include "common/json_file.hpp"

namespace {

[[noreturn]] void fail(const char* what, const std::exception& e) {
  std::fprintf(stderr, "%s: %s\n", what, e.what());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  andp::ModelFile m;
  try {
    const nlohmann::json j = andp::parse_json(std::string(reinterpret_cast<const char*>(data), size));
    m = andp::model_from_json(j, "fuzz.json");
  } catch (const std::bad_alloc&) {
    std::abort();  // sizes must be checked before anything is allocated
  } catch (const std::exception&) {
    return 0;
  }
  try {
    andp::model_from_json(andp::model_to_json(m), "rewritten.json");
  } catch (const std::exception& e) {
    fail("a model that was read does not read back after writing", e);
  }
  if (m.needs_image()) return 0;  // an image policy needs a picture of the network's size: not fuzzed here
  try {
    auto policy = m.make_policy();
    andp::Vec x = andp::Vec::Zero(m.state_dim());
    const andp::Vec attractor = m.attractor();
    if (attractor.size() == m.controlled_dim()) x.head(m.controlled_dim()) = attractor;
    andp::Vec v(m.controlled_dim());
    policy->evaluate(x, v);
    x.array() += 1.0;
    policy->evaluate(x, v);
  } catch (const std::bad_alloc&) {
    std::abort();
  } catch (const std::exception& e) {
    fail("a model that was read cannot be evaluated", e);
  }
  return 0;
}
