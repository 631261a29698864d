# One library per pipeline stage; data flows core -> io -> slicing -> moments -> features -> servo.
function(usvs_stage name)
  add_library(usvs_${name} STATIC ${ARGN})
  target_include_directories(usvs_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  usvs_warnings(usvs_${name})
endfunction()

usvs_stage(core core/pose.cpp core/mesh.cpp core/shapes.cpp core/volume.cpp core/output_file.cpp core/polygon.cpp)
target_link_libraries(usvs_core PUBLIC Eigen3::Eigen)

usvs_stage(phantoms phantoms/phantoms.cpp phantoms/mesh_union.cpp phantoms/volumes.cpp)
target_link_libraries(usvs_phantoms PUBLIC usvs_core PRIVATE CGAL::CGAL)

usvs_stage(io io/mesh_io.cpp io/mesh_validate.cpp io/mesh_orient.cpp io/volume_io.cpp io/volume_payload.cpp io/volume_itk.cpp io/volume_inr.cpp)
target_link_libraries(usvs_io PUBLIC usvs_core PRIVATE assimp::assimp CGAL::CGAL CGAL::CGAL_ImageIO ZLIB::ZLIB ${ITK_LIBRARIES})
# ITK's headers only where they are used; /usr/include, which ITK lists too, stays a system
# directory (as -I it would break the C++ headers' #include_next).
set(usvs_itk_includes ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM usvs_itk_includes /usr/include)
set_source_files_properties(io/volume_itk.cpp PROPERTIES INCLUDE_DIRECTORIES "${usvs_itk_includes}")
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")  # Debian's ITK headers accept GCC only
  set_property(SOURCE io/volume_itk.cpp APPEND PROPERTY COMPILE_OPTIONS
               -include ${PROJECT_SOURCE_DIR}/cmake/itk_clang.h)
endif()

# Volumes -> surface meshes: CGAL Mesh_3 from a grey image, in one translation unit
# (~60 s and 3.3 GB to compile).
usvs_stage(segmentation segmentation/volume_to_mesh.cpp segmentation/object_field.cpp segmentation/mesh_pieces.cpp)
target_link_libraries(usvs_segmentation PUBLIC usvs_core PRIVATE usvs_io CGAL::CGAL CGAL::CGAL_ImageIO)
if(USVS_MESH3_PARALLEL)
  target_link_libraries(usvs_segmentation PRIVATE CGAL::TBB_support)
  target_compile_definitions(usvs_segmentation PRIVATE USVS_MESH3_PARALLEL)
endif()

usvs_stage(slicing slicing/plane_slicer.cpp)
target_link_libraries(usvs_slicing PUBLIC usvs_core)

usvs_stage(moments moments/contour_moments.cpp)
target_link_libraries(usvs_moments PUBLIC usvs_core)

usvs_stage(features features/features.cpp features/interaction.cpp features/probe.cpp features/field_of_view.cpp)
target_link_libraries(usvs_features PUBLIC usvs_moments usvs_slicing)

# CGAL's own Polygon_mesh_slicer, the reference that tests and benchmarks compare with.
usvs_stage(cgal_reference slicing/cgal_reference_slicer.cpp)
target_include_directories(usvs_cgal_reference PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(usvs_cgal_reference PUBLIC usvs_core PRIVATE CGAL::CGAL)

usvs_stage(servo servo/control_law.cpp servo/servo_loop.cpp)
target_link_libraries(usvs_servo PUBLIC usvs_features)

usvs_stage(imaging imaging/probe_images.cpp)
target_link_libraries(usvs_imaging PUBLIC usvs_core PRIVATE ${OpenCV_LIBS})

# The front door (registration.hpp), the fit measure (Boost.Geometry) and case files (nlohmann-json).
usvs_stage(registration registration/registration.cpp registration/front_door.cpp registration/fit.cpp registration/case_file.cpp
           registration/slicer_files.cpp registration/uncertainty.cpp)
target_link_libraries(usvs_registration PUBLIC usvs_servo usvs_imaging usvs_icp PRIVATE usvs_segmentation usvs_io nlohmann_json::nlohmann_json)

# The ICP baseline: PCL's ICP behind a pimpl, in one translation unit (~25-45 s, 1.35 GB to compile).
usvs_stage(icp registration/icp.cpp)
# lz4: the batched queries use FLANN's headers directly, and they call LZ4 (index
# serialisation); libflann's own dependency on it is not passed on to its users.
target_link_libraries(usvs_icp PUBLIC usvs_core PRIVATE pcl_registration pcl_search pcl_kdtree pcl_common lz4)

# Tracking a moving object (docs/tracking.md): motions, the simulated loop, the controllers.
usvs_stage(tracking tracking/motion.cpp tracking/tracking.cpp)
target_link_libraries(usvs_tracking PUBLIC usvs_servo)
