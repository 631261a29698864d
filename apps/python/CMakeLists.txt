# The Python module `usvs` (pybind11): a thin shell over the stage libraries, built into
# build/python (import it with PYTHONPATH=build/python; docs/python.md). Debian's python3 is
# the one with python3-numpy and python3-pytest (scripts/install-deps.sh); another
# interpreter with -DPython3_EXECUTABLE=...
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(usvs_python MODULE NO_EXTRAS module.cpp core.cpp registration.cpp)  # NO_EXTRAS: no LTO
set_target_properties(usvs_python PROPERTIES OUTPUT_NAME usvs LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_compile_definitions(usvs_python PRIVATE USVS_VERSION="${PROJECT_VERSION}")
target_link_libraries(usvs_python PRIVATE usvs_io usvs_features usvs_servo usvs_registration)
usvs_warnings(usvs_python)

# The tests (tests/python, pytest) against the module just built and the command-line tool.
if(USVS_BUILD_TESTS AND TARGET usvs)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python PROPERTIES ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;USVS_CLI=$<TARGET_FILE:usvs>"
                                         TIMEOUT 900)
endif()
