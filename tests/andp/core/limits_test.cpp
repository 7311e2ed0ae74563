// Sizes beyond the learner's limits (core/limits.hpp) are refused by the constructors, in 64-bit arithmetic,
// before any parameter or workspace is allocated.
#include "andp/core/limits.hpp"

#include <functional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "andp/core/cnn.hpp"
#include "andp/core/mlp.hpp"
#include "andp/core/stable_matrices.hpp"

namespace andp {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(Limits, CheckedProductRefusesOverflow) {
  EXPECT_EQ(checked_product(50000, 50000, 3'000'000'000ll, "x"), 2'500'000'000ll);
  EXPECT_EQ(error_of([] { checked_product(2147483647, 2147483647, kMaxParams, "weights"); }),
            "weights is above 20000000");
  EXPECT_EQ(error_of([] { check_size_limit(0, 10, "N"); }), "N is 0, must be >= 1");
  EXPECT_EQ(error_of([] { check_size_limit(11, 10, "N"); }), "N is 11, above the limit of 10");
}

TEST(Limits, MlpRefusesWideLayersAndParameterCountsBeyondTheLimit) {
  MlpConfig c;
  c.layers = {2, 50000, 8};
  EXPECT_NE(error_of([&] { Mlp m(c); }).find("mlp: layer 1 size is 50000, above the limit of 16384"),
            std::string::npos);
  c.layers = {2, 2147483647, 8};  // its weights would overflow an int
  EXPECT_NE(error_of([&] { Mlp m(c); }).find("above the limit"), std::string::npos);
  c.layers = {16000, 16000, 8};  // 256 M weights: each width is allowed, the count is not
  EXPECT_NE(error_of([&] { Mlp m(c); }).find("parameter count is above 20000000"), std::string::npos);
  c.layers.assign(kMaxLayers + 2, 4);
  EXPECT_NE(error_of([&] { Mlp m(c); }).find("layers, above the limit of 64"), std::string::npos);
  c.layers = {2, 16, 16, 8};
  EXPECT_NO_THROW(Mlp m(c));
}

TEST(Limits, StableMatricesRefuseTooManySystemsOrDimensions) {
  EXPECT_NE(error_of([] { StableMatrices s(2, 20'000'000, 0.1); }).find("count (systems N) is 20000000"),
            std::string::npos);
  EXPECT_NE(error_of([] { StableMatrices s(17, 8, 0.1); }).find("dim is 17, above the limit of 16"),
            std::string::npos);
  EXPECT_NO_THROW(StableMatrices s(kMaxControlledDim, kMaxSystems, 0.1));
}

TEST(Limits, CnnRefusesHugeInputsAndLayers) {
  CnnConfig c = small_cnn_config(3, 4);
  c.height = c.width = 20000;
  EXPECT_NE(error_of([&] { Cnn n(c); }).find("above the limit of 1024x1024 pixels"), std::string::npos);
  c = small_cnn_config(3, 4);
  c.channels = {2, 100000};
  EXPECT_NE(error_of([&] { Cnn n(c); }).find("more than 1024 channels"), std::string::npos);
  c = small_cnn_config(3, 4);
  c.fc_hidden = {50000};
  EXPECT_NE(error_of([&] { Cnn n(c); }).find("above the limit of 16384"), std::string::npos);
  EXPECT_NO_THROW(Cnn n(small_cnn_config(3, 4)));
}

}  // namespace
}  // namespace andp
