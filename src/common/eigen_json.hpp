#pragma once
// JSON of the Eigen matrices configs hold (include this where a config with an Eigen field declares its
// ANDP_CONFIG_JSON): a vector (one row or one column at compile time) is an array of its coefficients, any
// other matrix an array of its rows. A fixed size must match exactly: a wrong length is an error, which
// read_config reports with the source and the field.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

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
