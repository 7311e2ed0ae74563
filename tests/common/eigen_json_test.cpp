// JSON of Eigen matrices (common/eigen_json.hpp): vectors as arrays of coefficients, matrices as arrays of
// rows, exact round trips, and a wrong size is an error (named by read_config with the source and field).
#include "common/eigen_json.hpp"

#include <gtest/gtest.h>

#include "common/config_json.hpp"

namespace andp {
namespace {

using nlohmann::json;

struct WithVectors {
  Eigen::Vector3d goal = Eigen::Vector3d(0.5, 0.25, -1.0 / 3.0);
  Eigen::VectorXd weights;
  Eigen::Matrix2d gain = Eigen::Matrix2d::Identity();
};
ANDP_CONFIG_JSON(WithVectors, goal, weights, gain)

TEST(EigenJson, VectorsAreArraysOfCoefficientsAndRoundTripExactly) {
  const Eigen::Vector3d v(0.1, -2.0 / 3.0, 1e-300);
  const json j = v;
  EXPECT_EQ(j, json({0.1, -2.0 / 3.0, 1e-300}));
  EXPECT_EQ(json::parse(j.dump()).get<Eigen::Vector3d>(), v);  // the text keeps every bit
  Eigen::VectorXd x(5);
  x << 1, 2, 3, 4, 5.5;
  EXPECT_EQ(json(x).get<Eigen::VectorXd>(), x);
  EXPECT_EQ(json(Eigen::VectorXd()).get<Eigen::VectorXd>().size(), 0);
  const Eigen::RowVector2d r(3, 4);
  EXPECT_EQ(json(r), json({3.0, 4.0}));
  EXPECT_EQ(json(r).get<Eigen::RowVector2d>(), r);
}

TEST(EigenJson, MatricesAreArraysOfRows) {
  Eigen::Matrix<double, 2, 3> m;
  m << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(json(m), json({{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}}));
  EXPECT_EQ((json(m).get<Eigen::Matrix<double, 2, 3>>()), m);
  const Eigen::MatrixXd back = json(m).get<Eigen::MatrixXd>();
  EXPECT_EQ(back, Eigen::MatrixXd(m));
  EXPECT_EQ(json::array().get<Eigen::MatrixXd>().size(), 0);
}

TEST(EigenJson, AWrongSizeOrAWrongTypeIsAnError) {
  EXPECT_THROW(json({1.0, 2.0}).get<Eigen::Vector3d>(), std::invalid_argument);
  EXPECT_THROW(json({1.0, 2.0, 3.0, 4.0}).get<Eigen::Vector3d>(), std::invalid_argument);
  EXPECT_THROW(json(1.0).get<Eigen::Vector3d>(), std::invalid_argument);
  EXPECT_THROW(json({1.0, "x", 3.0}).get<Eigen::Vector3d>(), json::type_error);
  EXPECT_THROW(json({{1.0, 2.0}, {3.0}}).get<Eigen::MatrixXd>(), std::invalid_argument);  // ragged
  EXPECT_THROW(json({{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}}).get<Eigen::Matrix2d>(), std::invalid_argument);
  EXPECT_THROW(json::array({json::array({1.0, 2.0})}).get<Eigen::Matrix2d>(), std::invalid_argument);
  EXPECT_THROW(json({1.0, 2.0}).get<Eigen::Matrix2d>(), std::invalid_argument);  // rows must be arrays
}

TEST(EigenJson, ReadConfigNamesTheFieldOfAWrongLength) {
  const WithVectors c = read_config<WithVectors>(
      json{{"goal", {1, 2, 3}}, {"weights", {0.5, 0.25}}, {"gain", {{1, 2}, {3, 4}}}}, "vec.json");
  EXPECT_EQ(c.goal, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(c.weights, Eigen::Vector2d(0.5, 0.25));
  EXPECT_EQ(c.gain(1, 0), 3.0);
  EXPECT_EQ(json(read_config<WithVectors>(json::object(), "vec.json")), json(WithVectors{}));
  for (const json& bad : {json{{"goal", {1, 2}}}, json{{"goal", {1, 2, 3, 4}}},
                          json{{"gain", json::array({json::array({1, 2})})}}}) {
    try {
      read_config<WithVectors>(bad, "vec.json");
      ADD_FAILURE() << bad.dump() << " must be rejected";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("vec.json: " + bad.begin().key() + ": expected an array of"), std::string::npos)
          << what;
    }
  }
  EXPECT_THROW(read_config<WithVectors>(json{{"goal", {1, "2", 3}}}, "vec.json"), std::invalid_argument);
}

// The file readers take what the serializer writes, and name the entry that is wrong.
TEST(EigenJson, FileReadersTakeTheSerializersFormAndNameTheBadEntry) {
  const Eigen::MatrixXd m = (Eigen::MatrixXd(2, 3) << 1, 2, 3, 4, 5, 6.5).finished();
  EXPECT_EQ(json_matrix(json(m), "a", 2, 3), m);
  EXPECT_EQ(json_matrix(json(m), "a"), m);
  const Eigen::VectorXd v = (Eigen::VectorXd(3) << 0.1, -2.0 / 3.0, 1e-300).finished();
  EXPECT_EQ(json_vector(json(v), "mean", 3), v);
  const auto error = [](const auto& read) {
    try {
      read();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error([] {
              json_vector(json({1.0, 2.0}), "mean", 3);
            }),
            "'mean' must be an array of 3 numbers, got [1.0,2.0]");
  EXPECT_EQ(error([] { json_vector(json({1.0, nullptr}), "mean"); }), "'mean[1]' is not a finite number");
  EXPECT_EQ(error([] {
              json_matrix(json({{1.0, 2.0}, {3.0}}), "a");
            }),
            "'a[1]' must be an array of 2 numbers, got [3.0]");
  EXPECT_EQ(error([] {
              json_matrix(json({{1.0, 2.0}, {3.0, "x"}}), "a", 2, 2);
            }),
            "'a[1][1]' is not a finite number");
  EXPECT_EQ(error([] { json_matrix(json({{1.0}}), "a", 2, 2); }), "'a' must be an array of 2 rows");
}

}  // namespace
}  // namespace andp
