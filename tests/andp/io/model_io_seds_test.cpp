// SEDS models in model files: save -> load is bit-exact, make_policy() gives a SedsPolicy that evaluates
// like the model, and broken files name the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "andp/data/demonstrations.hpp"
#include "andp/data/synthetic_shapes.hpp"
#include "andp/io/model_io.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "andp/methods/seds/seds.hpp"

namespace andp {
namespace {

using ::testing::HasSubstr;

std::shared_ptr<SedsModel> small_fitted_model() {
  ShapeConfig sc;
  sc.name = "angle";
  sc.demos = 2;
  sc.samples = 150;
  DemoSet set = make_synthetic_shape(sc);
  const Vec attractor = mean_final_point(set, 2);
  estimate_velocities(set, 2, VelocityConfig{});
  const TrainingData data = stack(set, 2);
  SedsConfig cfg;
  cfg.components = 3;
  cfg.max_evals = 60;
  return std::make_shared<SedsModel>(SedsModel::fit(data.x, data.xdot, attractor, cfg, nullptr));
}

std::string temp_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("andp_model_io_seds_" + std::to_string(::getpid()) + name))
      .string();
}

TEST(ModelIoSeds, SaveLoadRoundTripIsBitExact) {
  ModelFile file;
  file.model = small_fitted_model();
  file.state_names = {"x", "y"};
  file.training = {{"seds", {{"components", 3}}}};
  const std::string path = temp_file("rt.json");
  save_model(path, file);
  const ModelFile back = load_model(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.kind(), "seds");
  ASSERT_TRUE(back.as<SedsModel>());
  EXPECT_FALSE(back.as<AndpModel>());
  EXPECT_FALSE(back.as<BcModel>());
  EXPECT_EQ(back.state_dim(), 2);
  EXPECT_EQ(back.controlled_dim(), 2);
  EXPECT_EQ(back.attractor(), file.as<SedsModel>()->attractor());
  EXPECT_EQ(back.state_names, file.state_names);
  EXPECT_EQ(back.training, file.training);
  ASSERT_EQ(back.as<SedsModel>()->num_components(), 3);

  auto policy = back.make_policy();
  ASSERT_NE(dynamic_cast<SedsPolicy*>(policy.get()), nullptr);
  SedsPolicy original(file.as<SedsModel>());
  Vec a(2), b(2);
  for (const Vec& x : {Vec(Vec::Constant(2, -30.0)), Vec(Vec::Constant(2, 12.5)), Vec(Vec::Zero(2))}) {
    original.evaluate(x, a);
    policy->evaluate(x, b);
    EXPECT_EQ(a, b) << "at " << x.transpose();  // bit for bit
  }
}

TEST(ModelIoSeds, BrokenSedsFieldsNameTheFileAndField) {
  ModelFile file;
  file.model = small_fitted_model();
  nlohmann::json j = model_to_json(file);
  auto expect_error = [](const nlohmann::json& doc, const std::string& what) {
    try {
      model_from_json(doc, "broken.json");
      ADD_FAILURE() << "no exception, expected " << what;
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr("broken.json"));
      EXPECT_THAT(e.what(), HasSubstr(what));
    }
  };
  nlohmann::json missing = j;
  missing.erase("seds");
  expect_error(missing, "missing field 'seds'");
  nlohmann::json bad_dim = j;
  bad_dim["state_dim"] = 3;
  bad_dim["controlled_dim"] = 3;
  expect_error(bad_dim, "seds.dim");
  nlohmann::json partial = j;
  partial["controlled_dim"] = 1;
  expect_error(partial, "state_dim must equal controlled_dim");
  nlohmann::json unstable = j;
  // A_k = +I violates the SEDS constraint A + A^T < 0.
  unstable["seds"]["components"][1]["a"] = {{1.0, 0.0}, {0.0, 1.0}};
  expect_error(unstable, "component 1: lambda_max(A + A^T)");
  nlohmann::json nan_mean = j;
  nan_mean["seds"]["components"][0]["mean"][0] = "nan";
  expect_error(nan_mean, "components[0].mean");
}

}  // namespace
}  // namespace andp
