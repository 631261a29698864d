cmake_minimum_required(VERSION 3.16)
project(usvs VERSION 0.1.0 LANGUAGES C CXX)  # C: ITK's HDF5 and PCL's VTK look for a C compiler

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(USVS_BUILD_TESTS "Build the tests" ON)
option(USVS_BUILD_BENCH "Build the benchmarks" ON)
option(USVS_BUILD_APPS "Build the usvs command-line tool" ON)
# The Python module (apps/python) is a shared library: every static stage it links is built
# position-independent. A sanitizer build turns it off (the module would need the sanitizer's
# runtime preloaded into python).
option(USVS_BUILD_PYTHON "Build the Python module into build/python" ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/sanitize.cmake)
# Every target of the project: warnings, and the sanitizers in a USVS_SANITIZE tree.
function(usvs_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  usvs_sanitize(${target})
endfunction()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED COMPONENTS ImageIO)   # CGAL::CGAL, CGAL::CGAL_ImageIO (INRIMAGE, Mesh_3 images)
find_package(ZLIB REQUIRED)                          # compressed volume payloads checked before reading
# ITK: MetaImage, NRRD, NIfTI and DICOM (GDCM) readers and writers (src/io/volume_itk.cpp only).
# Debian's ITKConfig also looks for HDF5 (hence the C language above); its GDCM targets name
# command-line tools of libgdcm-tools, which it reports as missing files when absent (harmless).
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIOMeta ITKIONRRD ITKIONIFTI ITKIOGDCM)
option(USVS_MESH3_PARALLEL "CGAL Mesh_3 with TBB (2-3x faster, not deterministic run to run)" OFF)
if(USVS_MESH3_PARALLEL)
  find_package(TBB REQUIRED)
  include(CGAL_TBB_support)                          # CGAL::TBB_support
endif()
find_package(assimp 5.2 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search registration features)  # prints a harmless pcap/png warning

add_subdirectory(src)
if(USVS_BUILD_APPS)
  add_subdirectory(apps/usvs)
  add_subdirectory(examples)
endif()
if(USVS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
elseif(USVS_FUZZ)
  add_subdirectory(tests/fuzz)  # the fuzz targets alone (docs/fuzzing.md)
endif()
if(USVS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(USVS_BUILD_PYTHON)
  add_subdirectory(apps/python)  # after the tests: it registers its pytest suite with ctest
endif()
