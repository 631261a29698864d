# Fuzz targets (docs/fuzzing.md). In a USVS_FUZZ tree (clang): fuzz_TARGET, libFuzzer
# executables (scripts/fuzz.sh runs them). In the normal trees: replay_TARGET, the same entry
# function with a small main, and a ctest case that replays the seeds and every crashing input
# kept (corpus/TARGET, regressions/TARGET).
if(USVS_FUZZ)
  add_custom_target(usvs_fuzz)
endif()

# usvs_fuzz_target(NAME [SEEDS_MAY_BE_REFUSED] LIBRARIES...): the seeds must be accepted, but
# where they name files that the target cannot have (case files: meshes and volumes beside them).
function(usvs_fuzz_target name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "SEEDS_MAY_BE_REFUSED" "" "")
  set(libs ${arg_UNPARSED_ARGUMENTS})
  if(USVS_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(exe fuzz_${name})
    add_dependencies(usvs_fuzz fuzz_${name})
  else()
    add_executable(replay_${name} fuzz_${name}.cpp replay_main.cpp)
    set(exe replay_${name})
    set(dirs --valid ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    if(arg_SEEDS_MAY_BE_REFUSED)
      set(dirs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    endif()
    if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
      list(APPEND dirs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND replay_${name} ${dirs})
  endif()
  target_link_libraries(${exe} PRIVATE ${libs})
  usvs_warnings(${exe})
endfunction()

usvs_fuzz_target(mesh usvs_io)
usvs_fuzz_target(volume usvs_io)
usvs_fuzz_target(case SEEDS_MAY_BE_REFUSED usvs_registration)
usvs_fuzz_target(segment usvs_imaging)
usvs_fuzz_target(image usvs_imaging)
