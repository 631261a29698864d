include(GoogleTest)

# One test executable per module.
function(usvs_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE USVS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  usvs_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

usvs_test(test_pose usvs_core)
