#pragma once
// numpy <-> Eigen at the module's boundary. numpy holds samples as ROWS ((M, d), C order); the learner holds
// them as COLUMNS (d x M, column-major). The two are the same bytes, so a C-contiguous float64 (M, d) array
// is mapped as a d x M matrix without a copy, and results are handed back the same way.
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "andp/core/types.hpp"

namespace andp::python {

namespace py = pybind11;
using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ConstMap = Eigen::Map<const Mat>;
using MutMap = Eigen::Map<Mat>;

// `obj` as a float64 C-contiguous array (no copy when it already is one; lists and other dtypes are
// converted). Throws ValueError naming `what` unless it has `ndim` dimensions.
CArray as_array(const py::handle& obj, const char* what, int ndim);
// An (M, d) array (or a (d,) one read as M = 1 when allow_vector) as a d x M column-major view.
ConstMap as_columns(const CArray& a, const char* what, int d = -1);
Vec as_vector(const py::handle& obj, const char* what, int size = -1);
// `out` must already be a writable float64 C-contiguous array of that shape: results are written into it.
MutMap as_output(const py::handle& out, const char* what, py::ssize_t rows, py::ssize_t cols);

// A d x M matrix as a new (M, d) array; the matrix is moved into the array's owner (no copy).
py::array to_rows(Mat&& m);
py::array to_numpy(Vec&& v);

// Python objects <-> JSON through the json module, so configs are plain dicts and reports come back as dicts.
nlohmann::json to_json_value(const py::handle& obj);
py::object from_json_value(const nlohmann::json& j);

std::string shape_text(const py::array& a);

}  // namespace andp::python
