// Configs one way (common/config_json.hpp): every config of the learner survives a JSON round trip with
// every field changed, and the strict reader names the source and the field of an unknown key, a wrong type
// or an unknown enum name instead of falling back to a default.
#include "common/config_json.hpp"

#include <gtest/gtest.h>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/data/demonstrations.hpp"
#include "andp/data/image_augmentation.hpp"
#include "andp/data/image_dataset.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/eval/certificate.hpp"
#include "andp/eval/evaluation.hpp"
#include "andp/eval/rollout.hpp"
#include "andp/learn/image_learner.hpp"
#include "andp/learn/learner.hpp"
#include "andp/learn/trainer.hpp"
#include "andp/methods/andp/andp_model.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {
namespace {

using nlohmann::json;

// Every leaf changed to another valid value of its type (enums to another name).
json perturbed(const json& j, const std::string& key = "") {
  if (j.is_object()) {
    json out = json::object();
    for (const auto& item : j.items()) out[item.key()] = perturbed(item.value(), item.key());
    return out;
  }
  if (j.is_array()) {
    json out = j;
    out.push_back(7);
    return out;
  }
  if (key == "activation") return j == "relu" ? "tanh" : "relu";
  if (key == "integrator") return j == "euler" ? "rk4" : "euler";
  if (key == "precision") return j == "float64" ? "float32" : "float64";
  if (j.is_boolean()) return !j.get<bool>();
  if (j.is_number_unsigned()) return j.get<std::uint64_t>() + 3;
  if (j.is_number_integer()) return j.get<long>() + 3;
  if (j.is_number_float()) return j.get<double>() * 1.5 + 0.25;
  if (j.is_string()) return j.get<std::string>() + "_other";
  return j;
}

template <class T>
class ConfigJson : public ::testing::Test {};
using Configs =
    ::testing::Types<TrainerConfig, LearnerConfig, ImageLearnerConfig, CnnConfig, MlpConfig, SedsConfig,
                     AndpConfig, EvaluationConfig, RolloutConfig, StabilityCheckConfig, ConvergenceTimeConfig,
                     VelocityConfig, ShapeConfig, ImageLoadConfig, ImageAugmentationConfig>;
TYPED_TEST_SUITE(ConfigJson, Configs);

TYPED_TEST(ConfigJson, RoundTripKeepsEveryField) {
  const json defaults = TypeParam{};
  const json changed = perturbed(defaults);
  ASSERT_NE(changed, defaults);
  const json back = read_config<TypeParam>(changed, "test.json");
  EXPECT_EQ(back, changed);
  // Missing keys keep the base's values; an empty object reads as the base.
  EXPECT_EQ(json(read_config<TypeParam>(json::object(), "test.json")), defaults);
  const TypeParam base = read_config<TypeParam>(changed, "test.json");
  EXPECT_EQ(json(read_config<TypeParam>(json::object(), "test.json", base)), changed);
}

TYPED_TEST(ConfigJson, UnknownKeyIsAnErrorNamingSourceAndKey) {
  json j = TypeParam{};
  j["no_such_field"] = 1;
  try {
    read_config<TypeParam>(j, "recipe.json");
    FAIL() << "an unknown key must be rejected";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("recipe.json"), std::string::npos) << what;
    EXPECT_NE(what.find("no_such_field"), std::string::npos) << what;
  }
}

TYPED_TEST(ConfigJson, WrongTypeIsAnErrorNamingTheField) {
  const json defaults = TypeParam{};
  for (const auto& item : defaults.items()) {
    json j = json::object();
    j[item.key()] =
        item.value().is_string() ? json(1.5) : json("not a " + std::string(item.value().type_name()));
    try {
      read_config<TypeParam>(j, "cfg.json");
      ADD_FAILURE() << item.key() << ": a wrong type must be rejected";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("cfg.json: " + item.key()), std::string::npos) << what;
    }
  }
}

TEST(ConfigJsonReader, NumbersMustFitTheField) {
  EXPECT_THROW(read_config<TrainerConfig>(json{{"epochs", 2.5}}, "t"), std::invalid_argument);
  EXPECT_THROW(read_config<TrainerConfig>(json{{"seed", -1}}, "t"), std::invalid_argument);
  EXPECT_THROW(read_config<TrainerConfig>(json{{"epochs", 1e12}}, "t"), std::invalid_argument);
  // An integer is a valid floating-point value.
  EXPECT_EQ(read_config<TrainerConfig>(json{{"learning_rate", 1}}, "t").learning_rate, 1.0);
}

TEST(ConfigJsonReader, UnknownEnumNameIsAnErrorListingTheNames) {
  try {
    read_config<LearnerConfig>(json{{"activation", "sigmoid"}}, "lc.json");
    FAIL() << "an unknown activation must be rejected";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lc.json: activation"), std::string::npos) << what;
    EXPECT_NE(what.find("sigmoid"), std::string::npos) << what;
    EXPECT_NE(what.find("softplus"), std::string::npos) << what;
  }
}

TEST(ConfigJsonReader, NestedConfigsAreCheckedAndMergedKeyByKey) {
  ImageLearnerConfig base;
  base.cnn.height = 32;
  const ImageLearnerConfig c = read_config(json{{"cnn", {{"width", 48}}}}, "il.json", base);
  EXPECT_EQ(c.cnn.width, 48);
  EXPECT_EQ(c.cnn.height, 32);  // kept from the base
  try {
    read_config<ImageLearnerConfig>(json{{"cnn", {{"kernal", 3}}}}, "il.json");
    FAIL() << "a typo inside a nested config must be rejected";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("il.json: cnn.kernal: unknown key"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_config<CnnConfig>(json{{"channels", {4, "8"}}}, "c"), std::invalid_argument);
  EXPECT_THROW(read_config<CnnConfig>(json::array(), "c"), std::invalid_argument);
}

TEST(ConfigJsonDescribe, OneLineOfKeyValuePairsFromTheJson) {
  TrainerConfig tc;
  tc.epochs = 12;
  const std::string line = describe(tc);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_NE(line.find("epochs=12"), std::string::npos) << line;
  EXPECT_NE(line.find("optimizer=adam+lbfgs"), std::string::npos) << line;
  const std::string nested = describe(ImageLearnerConfig{});
  EXPECT_NE(nested.find("cnn.fc_hidden=[512,256,128,64]"), std::string::npos) << nested;
}

}  // namespace
}  // namespace andp
