#pragma once
// numpy <-> library types for the Python module (docs/python.md): poses are 4x4 float64
// arrays, point lists (n, 2) or (n, 3) float64 arrays, faces (n, 3) int32.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "usvs/core/contour.hpp"
#include "usvs/core/errors.hpp"
#include "usvs/core/pose.hpp"
#include "usvs/features/probe.hpp"

namespace usvs::python {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A float64 array of shape (rows, cols) (rows < 0: any); InputError naming `what` otherwise.
Array as_matrix(py::handle obj, py::ssize_t rows, py::ssize_t cols, const std::string& what);

/// A 4x4 rigid transform -> pose (core::pose_from_matrix: InputError if not rigid).
core::Pose to_pose(py::handle obj, const std::string& what);
/// A pose -> 4x4 float64 array.
Eigen::Matrix4d from_pose(const core::Pose& T);

/// Fixed-size vectors (rows of a matrix) <-> (n, N) arrays.
template <int N>
std::vector<Eigen::Matrix<double, N, 1>> to_points(py::handle obj, const std::string& what) {
  const Array a = as_matrix(obj, -1, N, what);
  std::vector<Eigen::Matrix<double, N, 1>> out(std::size_t(a.shape(0)));
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (int j = 0; j < N; ++j) out[std::size_t(i)](j) = r(i, j);
  return out;
}
template <int N>
py::array_t<double> from_points(const std::vector<Eigen::Matrix<double, N, 1>>& p) {
  py::array_t<double> a({py::ssize_t(p.size()), py::ssize_t(N)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int j = 0; j < N; ++j) w(py::ssize_t(i), j) = p[i](j);
  return a;
}

/// "multi" or "single" (InputError otherwise).
features::ProbeKind to_probe(const std::string& s);
const char* probe_name(features::ProbeKind k);
/// A Section, or a sequence of (n, 2) loops -> Section (without normals).
core::Section to_section(py::handle obj);

// Parts of the module, defined in their own files.
void bind_core(py::module_& m);
void bind_registration(py::module_& m);

}  // namespace usvs::python
