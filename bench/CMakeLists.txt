# Google Benchmark suite (docs/benchmarks.md; scripts/bench.sh runs it): sections and servo
# iterations against CGAL's Polygon_mesh_slicer, whole registrations against PCL's ICP.
add_executable(usvs_bench bench_slicing.cpp bench_registration.cpp)
target_link_libraries(usvs_bench PRIVATE usvs_features usvs_servo usvs_cgal_reference usvs_registration usvs_icp
                                         usvs_segmentation pcl_search pcl_kdtree pcl_common benchmark::benchmark)
usvs_warnings(usvs_bench)
