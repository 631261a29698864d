# One library per pipeline stage; data flows core -> io -> slicing -> moments -> features -> servo.
function(usvs_stage name)
  add_library(usvs_${name} STATIC ${ARGN})
  target_include_directories(usvs_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  usvs_warnings(usvs_${name})
endfunction()

usvs_stage(core core/pose.cpp core/mesh.cpp core/shapes.cpp core/volume.cpp)
target_link_libraries(usvs_core PUBLIC Eigen3::Eigen)

usvs_stage(phantoms phantoms/phantoms.cpp phantoms/mesh_union.cpp)
target_link_libraries(usvs_phantoms PUBLIC usvs_core PRIVATE CGAL::CGAL)

usvs_stage(io io/mesh_io.cpp io/mesh_orient.cpp)
target_link_libraries(usvs_io PUBLIC usvs_core PRIVATE assimp::assimp CGAL::CGAL)

usvs_stage(slicing slicing/plane_slicer.cpp)
target_link_libraries(usvs_slicing PUBLIC usvs_core)

usvs_stage(moments moments/contour_moments.cpp)
target_link_libraries(usvs_moments PUBLIC usvs_core)

usvs_stage(features features/features.cpp features/interaction.cpp features/probe.cpp)
target_link_libraries(usvs_features PUBLIC usvs_moments usvs_slicing)

# CGAL's own Polygon_mesh_slicer, the reference that tests and benchmarks compare with.
usvs_stage(cgal_reference slicing/cgal_reference_slicer.cpp)
target_include_directories(usvs_cgal_reference PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(usvs_cgal_reference PUBLIC usvs_core PRIVATE CGAL::CGAL)

usvs_stage(servo servo/control_law.cpp servo/servo_loop.cpp)
target_link_libraries(usvs_servo PUBLIC usvs_features)

usvs_stage(imaging imaging/probe_images.cpp)
target_link_libraries(usvs_imaging PUBLIC usvs_core PRIVATE ${OpenCV_LIBS})

usvs_stage(registration registration/registration.cpp)
target_link_libraries(usvs_registration PUBLIC usvs_servo)
