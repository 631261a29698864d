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
usvs_test(test_output_file usvs_core)
usvs_test(test_interaction usvs_features)
usvs_test(test_field_of_view usvs_features)
usvs_test(test_moments usvs_moments usvs_features ${OpenCV_LIBS})
usvs_test(test_slicing usvs_slicing usvs_cgal_reference usvs_features usvs_moments)
usvs_test(test_servo usvs_servo usvs_phantoms)
usvs_test(test_io usvs_io usvs_slicing usvs_features usvs_moments)

# The command-line contract for bad input (docs/cli.md): exit 2, one line on stderr, nothing on stdout.
if(TARGET usvs)
  add_test(NAME cli_bad_input
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.sh $<TARGET_FILE:usvs> ${CMAKE_CURRENT_BINARY_DIR}/cli_bad_input)
  # Faults at run time: unwritable folder, full disk, SIGINT (docs/cli.md).
  add_test(NAME cli_output_faults
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_output_faults.sh $<TARGET_FILE:usvs> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/cli_output_faults)
endif()
usvs_test(test_imaging usvs_imaging usvs_features ${OpenCV_LIBS})
usvs_test(test_icp usvs_icp usvs_features usvs_slicing)
usvs_test(test_volume usvs_io usvs_segmentation usvs_phantoms ZLIB::ZLIB)
# Volumes written by ITK in every format, read by usvs and by ITK's readers (ITK in this unit only).
usvs_test(test_volume_itk usvs_io usvs_registration ${ITK_LIBRARIES})
set(usvs_test_itk_includes ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM usvs_test_itk_includes /usr/include)  # kept a system directory (see src/CMakeLists.txt)
target_include_directories(test_volume_itk PRIVATE ${usvs_test_itk_includes})
if(TARGET usvs)
  target_compile_definitions(test_volume_itk PRIVATE USVS_BINARY="$<TARGET_FILE:usvs>")
endif()
usvs_test(test_registration usvs_registration usvs_imaging usvs_phantoms usvs_segmentation)
if(TARGET usvs)
  add_test(NAME cli_register
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_register.sh $<TARGET_FILE:usvs> ${CMAKE_CURRENT_BINARY_DIR}/cli_register)
endif()
usvs_test(test_front_door usvs_registration usvs_imaging usvs_phantoms nlohmann_json::nlohmann_json)
if(TARGET usvs)
  target_compile_definitions(test_front_door PRIVATE USVS_BINARY="$<TARGET_FILE:usvs>")
endif()
usvs_test(test_settings usvs_registration)
usvs_test(test_segmentation usvs_io usvs_segmentation)
usvs_test(test_registration_fov usvs_registration usvs_imaging)
# usvs mesh leaves nothing in the working directory, on success or failure (docs/cli.md).
if(TARGET usvs)
  add_test(NAME cli_mesh_workdir
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_mesh_workdir.sh $<TARGET_FILE:usvs> ${PROJECT_SOURCE_DIR}/tests/data/spine_crop_12.mha)
endif()

# Files for 3D Slicer, read back with ITK's transform reader and VTK's legacy reader.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKTransform ITKIOTransformBase ITKIOTransformInsightLegacy)
set(usvs_itk_transform_libs ${ITK_LIBRARIES})
find_package(VTK 9.1 REQUIRED COMPONENTS IOLegacy CommonDataModel)
usvs_test(test_slicer_files usvs_registration usvs_slicing usvs_features ${usvs_itk_transform_libs} VTK::IOLegacy VTK::CommonDataModel
          nlohmann_json::nlohmann_json)
target_include_directories(test_slicer_files PRIVATE ${ITK_INCLUDE_DIRS})
if(TARGET usvs)
  target_compile_definitions(test_slicer_files PRIVATE USVS_BINARY="$<TARGET_FILE:usvs>")
endif()
usvs_test(test_tracking usvs_tracking usvs_io usvs_registration)
# The fuzz targets' seeds and every crashing input found, replayed (docs/fuzzing.md).
add_subdirectory(fuzz)
