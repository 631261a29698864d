// The Python module `usvs` (docs/python.md): the library's functions on numpy arrays.
#include <filesystem>
#include <stdexcept>

#include "convert.hpp"

PYBIND11_MODULE(usvs, m) {
  namespace py = pybind11;
  m.doc() = "usvs: moment-based multi-plane ultrasound visual servoing and registration (docs/python.md)";
  m.attr("__version__") = USVS_VERSION;
  // Bad input raises usvs.InputError (a ValueError) with the message the command line prints
  // after "usvs: error: " (docs/cli.md): the library's InputError, and what the CLI treats alike.
  static py::handle input_error = py::register_exception<usvs::core::InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    }
  });
  usvs::python::bind_core(m);
  usvs::python::bind_registration(m);
}
