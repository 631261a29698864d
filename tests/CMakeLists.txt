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
usvs_test(test_interaction usvs_features)
usvs_test(test_moments usvs_moments usvs_features ${OpenCV_LIBS})
usvs_test(test_slicing usvs_slicing usvs_cgal_reference usvs_features usvs_moments)
usvs_test(test_servo usvs_servo usvs_phantoms)
