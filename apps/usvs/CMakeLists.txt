add_executable(usvs main.cpp common.cpp features.cpp servo.cpp phantom.cpp mesh.cpp register.cpp study.cpp report.cpp track.cpp track_report.cpp interrupt.cpp)
target_compile_definitions(usvs PRIVATE USVS_VERSION="${PROJECT_VERSION}")
target_link_libraries(usvs PRIVATE usvs_io usvs_features usvs_servo usvs_phantoms usvs_registration usvs_icp usvs_imaging usvs_segmentation usvs_tracking CLI11::CLI11 nlohmann_json::nlohmann_json ${OpenCV_LIBS})
usvs_warnings(usvs)
