#pragma once
// The project's one JSON form of Eigen vectors and matrices: a vector (one row or one column at compile time)
// is an array of its coefficients, any other matrix an array of its rows. Writing is always `json(m)` (the
// serializer below). Reading has two doors onto the same form:
//   - `j.get<Matrix>()` for configs (include this where a config with an Eigen field declares its
//     ANDP_CONFIG_JSON): a fixed size must match exactly, a wrong length throws std::invalid_argument, which
//     read_config reports with the source and the field;
//   - andp::json_vector / json_matrix for files the project writes (model files): sizes given at run time,
//     every entry a finite number, std::runtime_error naming the entry ('path[r][c]').
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/json_file.hpp"

namespace nlohmann {

template <class Scalar, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
struct adl_serializer<Eigen::Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>> {
  using Matrix = Eigen::Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>;
  static constexpr bool kVector = Rows == 1 || Cols == 1;

  template <class Json>
  static void to_json(Json& j, const Matrix& m) {
    j = Json::array();
    if constexpr (kVector) {
      for (Eigen::Index k = 0; k < m.size(); ++k) j.push_back(m(k));
    } else {
      for (Eigen::Index r = 0; r < m.rows(); ++r) {
        Json row = Json::array();
        for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
        j.push_back(std::move(row));
      }
    }
  }

  template <class Json>
  static void from_json(const Json& j, Matrix& m) {
    if (!j.is_array()) throw std::invalid_argument("expected an array, got " + j.dump());
    if constexpr (kVector) {
      const Eigen::Index n = static_cast<Eigen::Index>(j.size());
      check_size(Rows == 1 ? Cols : Rows, n, j);
      m.resize(n);
      for (Eigen::Index k = 0; k < n; ++k) m(k) = j[static_cast<std::size_t>(k)].template get<Scalar>();
    } else {
      from_rows(j, m);
    }
  }

 private:
  template <class Json>
  static void from_rows(const Json& j, Matrix& m) {
    const Eigen::Index rows = static_cast<Eigen::Index>(j.size());
    check_size(Rows, rows, j);
    const Eigen::Index cols = rows == 0 ? (Cols == Eigen::Dynamic ? 0 : Cols)
                                        : static_cast<Eigen::Index>(j[0].is_array() ? j[0].size() : 0);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const Json& row = j[static_cast<std::size_t>(r)];
      if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols ||
          (Cols != Eigen::Dynamic && cols != Cols))
        throw std::invalid_argument("row " + std::to_string(r) + ": expected an array of " +
                                    std::to_string(Cols != Eigen::Dynamic ? Cols : cols) + " numbers, got " +
                                    row.dump());
    }
    m.resize(rows, cols);  // sizes checked first: a fixed-size matrix cannot take another
    for (Eigen::Index r = 0; r < rows; ++r)
      for (Eigen::Index c = 0; c < cols; ++c)
        m(r, c) = j[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)].template get<Scalar>();
  }

  template <class Json>
  static void check_size(int expected, Eigen::Index given, const Json& j) {
    if (expected != Eigen::Dynamic && given != expected)
      throw std::invalid_argument("expected an array of " + std::to_string(expected) +
                                  (kVector ? " numbers" : " rows") + ", got " + std::to_string(given) + ": " +
                                  j.dump());
  }
};

}  // namespace nlohmann

namespace andp {

// j as a vector of `size` finite numbers (size < 0: any number of them). Errors name `path`, e.g.
// "'attractor' must be an array of 2 numbers, got [1]" or "'params[7]' is not a finite number".
inline Eigen::VectorXd json_vector(const nlohmann::json& j, const std::string& path, Eigen::Index size = -1) {
  if (!j.is_array() || (size >= 0 && static_cast<Eigen::Index>(j.size()) != size)) {
    const std::string count = size >= 0 ? std::to_string(size) + " numbers" : "numbers";
    throw std::runtime_error("'" + path + "' must be an array of " + count + ", got " + json_excerpt(j));
  }
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t k = 0; k < j.size(); ++k) {
    if (!j[k].is_number() || !std::isfinite(j[k].get<double>()))
      throw std::runtime_error("'" + path + "[" + std::to_string(k) + "]' is not a finite number");
    v[static_cast<Eigen::Index>(k)] = j[k].get<double>();
  }
  return v;
}

// j as `rows` rows of `cols` finite numbers each (< 0: any, the rows of equal length).
inline Eigen::MatrixXd json_matrix(const nlohmann::json& j, const std::string& path, Eigen::Index rows = -1,
                                   Eigen::Index cols = -1) {
  if (!j.is_array() || (rows >= 0 && static_cast<Eigen::Index>(j.size()) != rows))
    throw std::runtime_error("'" + path + "' must be an array of " +
                             (rows >= 0 ? std::to_string(rows) + " rows" : std::string("rows")));
  if (cols < 0) cols = j.empty() || !j[0].is_array() ? 0 : static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), cols);
  for (std::size_t r = 0; r < j.size(); ++r)
    m.row(static_cast<Eigen::Index>(r)) = json_vector(j[r], path + "[" + std::to_string(r) + "]", cols);
  return m;
}

}  // namespace andp
