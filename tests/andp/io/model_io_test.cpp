#include "andp/io/model_io.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "andp/core/mlp.hpp"
#include "andp/methods/bc/bc_model.hpp"
#include "common/json_file.hpp"

namespace andp {
namespace {

namespace fs = std::filesystem;

class ModelIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("andp_model_io_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    andp_ = small_andp(3);
    model_.model = andp_;
    model_.state_names = {"x", "y", "box"};
    model_.training = {{"note", "test"}};
  }
  // A 3-state ANDP (x_c of 2) whose network reads the first `network_input` state entries.
  static std::shared_ptr<AndpModel> small_andp(int network_input) {
    MlpConfig mc;
    mc.layers = {network_input, 8, 5};
    mc.activation = Activation::kTanh;
    auto mlp = std::make_unique<Mlp>(mc);
    mlp->set_input_normalization(Vec::Constant(network_input, 0.25), Vec::Constant(network_input, 1.0 / 3.0));
    AndpConfig ac;
    ac.state_dim = 3;
    ac.controlled_dim = 2;
    ac.num_systems = 5;
    auto model = std::make_shared<AndpModel>(ac, std::move(mlp), Vec::LinSpaced(2, 0.1, 0.7));
    std::mt19937_64 rng(3);
    model->initialize(1.7, 0.1, rng);
    return model;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const { std::ofstream(path(name)) << text; }
  std::string error_of(const std::string& file) const {
    try {
      load_model(file);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  std::shared_ptr<AndpModel> andp_;
  ModelFile model_;
};

TEST_F(ModelIo, RoundTripIsBitExact) {
  save_model(path("m.json"), model_);
  const ModelFile back = load_model(path("m.json"));
  EXPECT_EQ(back.kind(), "andp");
  EXPECT_EQ(back.andp()->params(), andp_->params());  // exact, not approximate
  EXPECT_EQ(back.andp()->attractor(), andp_->attractor());
  EXPECT_EQ(back.andp()->config().eps, andp_->config().eps);
  EXPECT_EQ(back.state_names, model_.state_names);
  auto p1 = model_.make_policy(), p2 = back.make_policy();
  Vec x(3), v1(2), v2(2);
  x << 0.3, -2, 5;
  p1->evaluate(x, v1);
  p2->evaluate(x, v2);
  EXPECT_EQ(v1, v2);
  EXPECT_TRUE(back.provenance.contains("git_revision"));
}

TEST_F(ModelIo, BehaviourCloningRoundTrip) {
  MlpConfig mc;
  mc.layers = {2, 6, 2};
  ModelFile bc;
  auto bc_model =
      std::make_shared<BcModel>(2, 2, std::make_unique<Mlp>(mc), Vec::Constant(2, 3.0), Vec::Zero(2));
  bc.model = bc_model;
  std::mt19937_64 rng(1);
  bc_model->initialize(rng);
  save_model(path("bc.json"), bc);
  const ModelFile bc_back = load_model(path("bc.json"));
  ASSERT_TRUE(bc_back.as<BcModel>());
  EXPECT_EQ(bc_back.as<BcModel>()->params(), bc_model->params());
  EXPECT_THROW(bc_back.andp(), std::runtime_error);  // the checked accessor names the kind
}

TEST_F(ModelIo, BadFilesGiveErrorsNamingFileAndField) {
  save_model(path("good.json"), model_);
  std::ifstream in(path("good.json"));
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  EXPECT_NE(error_of(path("missing.json")).find("missing.json': cannot open: no such file"),
            std::string::npos);
  write("empty.json", "");
  EXPECT_NE(error_of(path("empty.json")).find("empty"), std::string::npos);
  write("trunc.json", good.substr(0, good.size() / 2));
  EXPECT_NE(error_of(path("trunc.json")).find("trunc.json: not valid JSON"), std::string::npos);
  // A hostile provenance nested a million deep is refused while parsing (it used to overflow the stack).
  write("deep.json", good.substr(0, good.rfind('}')) + R"(, "deep": )" + std::string(1000000, '[') +
                         std::string(1000000, ']') + "}");
  EXPECT_NE(error_of(path("deep.json")).find("deep.json: JSON nested deeper than 64 levels"),
            std::string::npos);

  auto j = nlohmann::json::parse(good);
  auto variant = [&](const std::string& name, auto&& edit) {
    auto k = j;
    edit(k);
    write(name, k.dump());
    return error_of(path(name));
  };
  EXPECT_NE(variant("v2.json", [](auto& k) { k["version"] = 2; }).find("unsupported version 2"),
            std::string::npos);
  EXPECT_NE(variant("fmt.json", [](auto& k) { k["format"] = "other"; }).find("not an ANDP model file"),
            std::string::npos);
  // JSON has no NaN: nlohmann writes null, which must be reported with the index.
  EXPECT_NE(variant("nan.json", [](auto& k) { k["params"][7] = nullptr; })
                .find("params[7]' is not a finite number"),
            std::string::npos);
  EXPECT_NE(variant("short.json", [](auto& k) { k["params"].erase(0); })
                .find("field 'params' must be an array of "),
            std::string::npos);
  EXPECT_NE(variant("dims.json", [](auto& k) { k["controlled_dim"] = 4; })
                .find("'controlled_dim' must be an integer in [1, "),
            std::string::npos);
  EXPECT_NE(variant("att.json", [](auto& k) { k["andp"]["attractor"] = {1.0}; }).find("andp"),
            std::string::npos);
  EXPECT_NE(variant("kind.json", [](auto& k) { k["kind"] = "gmm"; }).find("unknown model kind 'gmm'"),
            std::string::npos);
  EXPECT_NE(variant("net.json",
                    [](auto& k) {
                      k["network"]["layers"] = {3, 8, 4};
                    })
                .find("net.json"),
            std::string::npos);
  EXPECT_NE(variant("names.json", [](auto& k) { k["state_names"] = {"a"}; }).find("state_names"),
            std::string::npos);
}

// Sizes from a hostile file are checked before anything is allocated; each refusal names the field.
TEST_F(ModelIo, HostileSizesAreRefusedBeforeAllocatingAndNamed) {
  save_model(path("good.json"), model_);
  const auto good = read_json_file(path("good.json"));
  auto variant = [&](const std::string& name, auto&& edit) {
    auto k = good;
    edit(k);
    write(name, k.dump());
    return error_of(path(name));
  };
  const auto expect = [](const std::string& error, const std::string& needle) {
    EXPECT_NE(error.find(needle), std::string::npos) << error;
  };
  // A hidden layer of 50000 units (it used to crash every command) and one whose size overflows an int.
  expect(variant("wide.json",
                 [](auto& k) {
                   k["network"]["layers"] = {3, 50000, 5};
                 }),
         "field 'network': field 'layers[1]' must be an integer in [1, 16384], got 50000");
  expect(variant("huge.json",
                 [](auto& k) {
                   k["network"]["layers"] = {3, 2147483647, 2147483647, 5};
                 }),
         "layers[1]' must be an integer in [1, 16384]");
  expect(variant("frac.json", [](auto& k) { k["network"]["layers"] = {3, 32.5, 5}; }), "got 32.5");
  // N = 2e7 asked for 5.8 GB before the parameter count was compared.
  expect(variant("n.json", [](auto& k) { k["andp"]["num_systems"] = 20000000; }),
         "field 'num_systems' must be an integer in [1, 1024], got 20000000");
  expect(variant("dim.json", [](auto& k) { k["state_dim"] = 4294967298ll; }),
         "field 'state_dim' must be an integer in [1, 256], got 4294967298");
  expect(variant("version.json", [](auto& k) { k["version"] = 1099511627776ll; }),
         "field 'version' must be an integer in [0, 2147483647], got 1099511627776");
  expect(variant("params.json", [](auto& k) { k["num_params"] = 3000000000ll; }), "field 'num_params'");
  expect(variant("kind.json", [](auto& k) { k["kind"] = std::string(5 << 20, 'k'); }),
         "(5242880 characters)");
  EXPECT_LT(variant("kind2.json", [](auto& k) { k["kind"] = std::string(5 << 20, 'k'); }).size(), 400u);
  // A million-deep document is refused while parsing (it used to overflow the stack).
  write("deep.json", "{\"format\": \"andp-model\", \"provenance\": " + std::string(1000000, '[') +
                         std::string(1000000, ']') + "}");
  expect(error_of(path("deep.json")), "nested deeper than 64 levels");
}

// A file that reads and writes back but cannot run as a state policy (its network reads 2 of the 3 state
// entries) is refused when read, naming the file, not later in a control loop. Found by the model fuzzer.
TEST_F(ModelIo, AStateModelWhoseNetworkReadsLessThanTheStateIsRefusedWhenRead) {
  ModelFile narrow;
  narrow.model = small_andp(2);
  narrow.state_names = {"x", "y", "box"};
  save_model(path("narrow.json"), narrow);
  const std::string error = error_of(path("narrow.json"));
  EXPECT_NE(error.find("narrow.json: the model cannot be evaluated as a state policy"), std::string::npos)
      << error;
  EXPECT_NE(error.find("input is the full state"), std::string::npos) << error;
}

TEST_F(ModelIo, AFailedSaveLeavesTheOldFile) {
  save_model(path("keep.json"), model_);
  ModelFile broken;  // holds no model
  EXPECT_THROW(save_model(path("keep.json"), broken), std::runtime_error);
  EXPECT_NO_THROW(load_model(path("keep.json")));
}

}  // namespace
}  // namespace andp
