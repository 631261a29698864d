# Writes examples/*/pose*.json and the volumes they use (run from the repository root).
add_executable(usvs_make_examples make_examples.cpp)
target_link_libraries(usvs_make_examples PRIVATE usvs_io usvs_phantoms usvs_features)
