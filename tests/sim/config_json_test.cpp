// Configs one way, on the simulation side: every config of src/sim and src/tools survives a JSON round trip
// with every field changed (Eigen vectors and joint arrays included), and the strict reader names the source
// and the field of an unknown key, a wrong type, a wrong length or an unknown enum name.
#include "common/config_json.hpp"

#include <gtest/gtest.h>

#include "sim/demonstrators.hpp"
#include "sim/egl_context.hpp"
#include "sim/offscreen_renderer.hpp"
#include "sim/panda_sim.hpp"
#include "sim/perturbation.hpp"
#include "sim/pouring.hpp"
#include "sim/run_log.hpp"
#include "sim/scene.hpp"
#include "sim/sign_board.hpp"
#include "sim/task_space_controller.hpp"
#include "sim/video_writer.hpp"
#include "tools/multitask_dataset.hpp"

namespace andp::sim {
namespace {

using nlohmann::json;
using tools::MultitaskRecorderConfig;

// Every leaf changed to another valid value of its type; arrays keep their length (fixed-size vectors and
// joint arrays must), enums go to their other name.
json perturbed(const json& j, const std::string& key = "") {
  if (j.is_object()) {
    json out = json::object();
    for (const auto& item : j.items()) out[item.key()] = perturbed(item.value(), item.key());
    return out;
  }
  if (j.is_array()) {
    json out = json::array();
    for (const auto& e : j) out.push_back(perturbed(e));
    return out;
  }
  if (key == "mode") return j == "position" ? "twist" : "position";
  if (j.is_boolean()) return !j.get<bool>();
  if (j.is_number_unsigned()) return j.get<std::uint64_t>() + 3;
  if (j.is_number_integer()) return j.get<long>() + 3;
  if (j.is_number_float()) return j.get<double>() * 1.5 + 0.25;
  if (j.is_string()) return j.get<std::string>() + "_other";
  return j;
}

// The config the tests start from: the defaults, with one element in lists that are empty by default (so
// that their elements are changed and checked too).
template <class T>
T test_base() {
  return T{};
}
template <>
PerturbationConfig test_base<PerturbationConfig>() {
  PerturbationConfig c;
  c.pushes = paper_pushes();
  return c;
}

template <class T>
class SimConfigJson : public ::testing::Test {};
using Configs = ::testing::Types<PandaSimConfig, SceneConfig, TaskSpaceControllerConfig, PouringSceneConfig,
                                 PouringExpertConfig, PouringEpisodeConfig, PerturbationConfig,
                                 DemonstratorConfig, RunLogConfig, OffscreenRendererConfig, EglContextConfig,
                                 SignBoardConfig, VideoWriterConfig, MultitaskRecorderConfig>;
TYPED_TEST_SUITE(SimConfigJson, Configs);

TYPED_TEST(SimConfigJson, RoundTripKeepsEveryField) {
  const json base = test_base<TypeParam>();
  const json changed = perturbed(base);
  ASSERT_NE(changed, base);
  const json back = read_config<TypeParam>(changed, "test.json");
  EXPECT_EQ(back, changed);
  // The text form keeps every bit (what a results file holds is what is read back).
  EXPECT_EQ(json(read_config<TypeParam>(json::parse(changed.dump()), "test.json")), changed);
  // Missing keys keep the base's values; an empty object reads as the base.
  EXPECT_EQ(json(read_config<TypeParam>(json::object(), "test.json")), json(TypeParam{}));
  const TypeParam changed_base = read_config<TypeParam>(changed, "test.json");
  EXPECT_EQ(json(read_config<TypeParam>(json::object(), "test.json", changed_base)), changed);
}

TYPED_TEST(SimConfigJson, UnknownKeyIsAnErrorNamingSourceAndKey) {
  json j = test_base<TypeParam>();
  j["no_such_field"] = 1;
  try {
    read_config<TypeParam>(j, "scene.json");
    FAIL() << "an unknown key must be rejected";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scene.json: no_such_field: unknown key"), std::string::npos) << what;
  }
}

TYPED_TEST(SimConfigJson, WrongTypeIsAnErrorNamingTheField) {
  const json base = test_base<TypeParam>();
  for (const auto& item : base.items()) {
    json j = json::object();
    j[item.key()] =
        item.value().is_string() ? json(1.5) : json("not a " + std::string(item.value().type_name()));
    try {
      read_config<TypeParam>(j, "cfg.json", test_base<TypeParam>());
      ADD_FAILURE() << item.key() << ": a wrong type must be rejected";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cfg.json: " + item.key()), std::string::npos) << what;
    }
  }
}

// A position or a joint array of the wrong length is an error naming the field, never truncated or padded.
TEST(SimConfigJsonReader, WrongLengthsAreErrorsNamingTheField) {
  const std::vector<std::pair<std::string, json>> bad = {{"goal", {0.5, 0.4}},
                                                         {"goal", {0.5, 0.4, 0.5, 0.1}},
                                                         {"start_pose", {0, 0, 0, 0, 0, 0}},
                                                         {"start_pose", {0, 0, 0, 0, 0, 0, 0, 0}}};
  for (const auto& [key, value] : bad) {
    try {
      read_config<DemonstratorConfig>(json{{key, value}}, "demo.json");
      ADD_FAILURE() << key << " = " << value.dump() << " must be rejected";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("demo.json: " + key + ": "), std::string::npos) << what;
    }
  }
  try {
    read_config<PerturbationConfig>(json{{"pushes", json::array({json{{"start", 0.1}, {"force", {1, 2}}}})}},
                                    "pert.json");
    FAIL() << "a push force of two components must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pert.json: pushes: expected an array of 3 numbers"),
              std::string::npos)
        << e.what();
  }
}

TEST(SimConfigJsonReader, ValuesAndNestedConfigsReadAsGiven) {
  const PandaSimConfig c = read_config<PandaSimConfig>(
      json{{"control_dt", 0.02}, {"controller", {{"mode", "twist"}, {"damping", 0.05}}}}, "sim.json");
  EXPECT_EQ(c.control_dt, 0.02);
  EXPECT_EQ(c.controller.mode, TaskMode::kTwist);
  EXPECT_EQ(c.controller.damping, 0.05);
  EXPECT_EQ(c.controller.position_gain, TaskSpaceControllerConfig{}.position_gain);  // kept from the base
  const DemonstratorConfig d = read_config<DemonstratorConfig>(json{{"goal", {0.5, 0.1, 0.4}}}, "demo.json");
  EXPECT_EQ(d.goal, Eigen::Vector3d(0.5, 0.1, 0.4));
  try {
    read_config<PandaSimConfig>(json{{"controller", {{"mode", "velocity"}}}}, "sim.json");
    FAIL() << "an unknown mode must be rejected";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sim.json: controller"), std::string::npos) << what;
    EXPECT_NE(what.find("velocity"), std::string::npos) << what;
    EXPECT_NE(what.find("position, twist"), std::string::npos) << what;
  }
  // The JSON keys are the field names; describe() prints them on one line.
  const std::string line = describe(PandaSimConfig{});
  EXPECT_NE(line.find("controller.mode=position"), std::string::npos) << line;
  EXPECT_NE(line.find("control_dt=0.01"), std::string::npos) << line;
}

}  // namespace
}  // namespace andp::sim
