#include "arrays.hpp"

#include <utility>

namespace andp::python {

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k) s += (k ? ", " : "") + std::to_string(a.shape(k));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

CArray as_array(const py::handle& obj, const char* what, int ndim) {
  if (obj.is_none()) throw py::value_error(std::string(what) + ": None given, an array is needed");
  CArray a = CArray::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw py::type_error(std::string(what) + ": not convertible to a float64 array");
  }
  if (a.ndim() != ndim)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(ndim) +
                          " dimension(s), got shape " + shape_text(a));
  return a;
}

ConstMap as_columns(const CArray& a, const char* what, int d) {
  if (a.ndim() != 2) throw py::value_error(std::string(what) + ": expected an (M, d) array");
  if (d >= 0 && a.shape(1) != d)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(d) + " columns, got shape " +
                          shape_text(a));
  return ConstMap(a.data(), a.shape(1), a.shape(0));
}

Vec as_vector(const py::handle& obj, const char* what, int size) {
  const CArray a = as_array(obj, what, 1);
  if (size >= 0 && a.shape(0) != size)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(size) + " entries, got shape " +
                          shape_text(a));
  return Eigen::Map<const Vec>(a.data(), a.shape(0));
}

MutMap as_output(const py::handle& out, const char* what, py::ssize_t rows, py::ssize_t cols) {
  if (!py::isinstance<py::array>(out)) throw py::type_error(std::string(what) + ": must be a numpy array");
  py::array a = py::reinterpret_borrow<py::array>(out);
  if (!a.dtype().is(py::dtype::of<double>()) || !(a.flags() & py::array::c_style) || !a.writeable())
    throw py::type_error(std::string(what) + ": must be a writable float64 C-contiguous array");
  const bool vector = cols == 1 && a.ndim() == 1 && a.shape(0) == rows;
  const bool matrix = a.ndim() == 2 && a.shape(0) == cols && a.shape(1) == rows;
  if (!vector && !matrix)
    throw py::value_error(std::string(what) + ": expected shape " +
                          (cols == 1 ? "(" + std::to_string(rows) + ",)"
                                     : "(" + std::to_string(cols) + ", " + std::to_string(rows) + ")") +
                          ", got " + shape_text(a));
  return MutMap(static_cast<double*>(a.mutable_data()), rows, cols);
}

py::array to_rows(Mat&& m) {
  auto* owned = new Mat(std::move(m));
  py::capsule owner(owned, [](void* p) { delete static_cast<Mat*>(p); });
  return py::array_t<double>(
      {owned->cols(), owned->rows()},
      {owned->rows() * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))},
      owned->data(), owner);
}

py::array to_numpy(Vec&& v) {
  auto* owned = new Vec(std::move(v));
  py::capsule owner(owned, [](void* p) { delete static_cast<Vec*>(p); });
  return py::array_t<double>({owned->size()}, {static_cast<py::ssize_t>(sizeof(double))}, owned->data(),
                             owner);
}

nlohmann::json to_json_value(const py::handle& obj) {
  if (obj.is_none()) return nlohmann::json::object();
  const std::string text =
      py::str(py::module_::import("json").attr("dumps")(obj, py::arg("allow_nan") = false));
  return nlohmann::json::parse(text);
}

py::object from_json_value(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

}  // namespace andp::python
