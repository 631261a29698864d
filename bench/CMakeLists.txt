# Google Benchmark suite: usvs's PlaneSlicer against CGAL's Polygon_mesh_slicer, servo iteration.
add_executable(usvs_bench bench_slicing.cpp)
target_link_libraries(usvs_bench PRIVATE usvs_features usvs_servo usvs_cgal_reference benchmark::benchmark)
usvs_warnings(usvs_bench)
