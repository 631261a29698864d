# USVS_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer with assertions on (-UNDEBUG, so
# that Eigen checks the sizes of products and assignments), for the project's own translation
# units. Used by scripts/test.sh in a second build tree (build-asan; README "Tests").
#
# Units built on CGAL's mesh packages (corefinement, Mesh_3, Polygon_mesh_slicer, Polygon Mesh
# Processing) are left as in the Release tree: instrumented, they take most of the build's time
# and memory (docs/fuzzing.md, "Cost"), their own code is a few lines around one CGAL call, and
# compiled with the Release tree's exact command line they are ccache hits from that tree.
#
# USVS_FUZZ: the same with clang and libFuzzer's coverage instrumentation, for the fuzz targets
# of tests/fuzz alone (scripts/fuzz.sh; docs/fuzzing.md); needs CMAKE_CXX_COMPILER=clang++-14.
option(USVS_SANITIZE "Build the project's code with ASan + UBSan and assertions (a separate build tree)" OFF)
option(USVS_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; a separate build tree)" OFF)

set(USVS_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer -UNDEBUG -O1 -g1)
if(USVS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "USVS_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14)")
  endif()
  set(USVS_SANITIZE ON)
  list(PREPEND USVS_SANITIZE_FLAGS -fsanitize=fuzzer-no-link)
endif()
# A unit that includes one of these headers stays unsanitized.
set(USVS_SANITIZE_SKIP_REGEX "#include <CGAL/(Polygon_mesh_processing|Mesh_3|make_mesh_3|Polygon_mesh_slicer|Surface_mesh|Labeled_mesh_domain_3)")

if(USVS_SANITIZE)
  add_link_options(-fsanitize=address,undefined)
endif()

# Sanitizes the sources of `target` (but the CGAL units above); an executable also gets the
# sanitizers' default options (tests/sanitizers/options.cpp: suppression files, halt on error).
function(usvs_sanitize target)
  if(NOT USVS_SANITIZE)
    return()
  endif()
  get_target_property(sources ${target} SOURCES)
  foreach(src IN LISTS sources)
    get_filename_component(path "${src}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
    if(NOT path MATCHES "\\.(c|cc|cpp|cxx)$")
      continue()
    endif()
    file(READ "${path}" text)
    if(text MATCHES "${USVS_SANITIZE_SKIP_REGEX}")
      message(STATUS "USVS_SANITIZE: ${src} left unsanitized (CGAL mesh packages)")
    else()
      set_property(SOURCE "${src}" APPEND PROPERTY COMPILE_OPTIONS ${USVS_SANITIZE_FLAGS})
    endif()
  endforeach()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    target_sources(${target} PRIVATE ${PROJECT_SOURCE_DIR}/tests/sanitizers/options.cpp)
    target_compile_definitions(${target} PRIVATE USVS_SANITIZER_DIR="${PROJECT_SOURCE_DIR}/tests/sanitizers")
  endif()
endfunction()
