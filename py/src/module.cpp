// SPDX-License-Identifier: MIT
// The private compiled module polyell._core; the package polyell re-exports it.
#include <pybind11/pybind11.h>

namespace polyell::py {
void bind_core(pybind11::module_& m);
void bind_dem(pybind11::module_& m);
void bind_mc(pybind11::module_& m);
void bind_metrics(pybind11::module_& m);
void bind_options(pybind11::module_& m);
}  // namespace polyell::py

PYBIND11_MODULE(_core, m) {
  m.doc() = "polyell compiled core: poly-ellipsoid shape, contact kernel, engines, metrics";
  polyell::py::bind_options(m);
  polyell::py::bind_core(m);
  polyell::py::bind_dem(m);
  polyell::py::bind_mc(m);
  polyell::py::bind_metrics(m);
}
