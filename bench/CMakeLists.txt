find_package(benchmark REQUIRED)

add_executable(profile_bench profile_bench.cpp ${PROJECT_SOURCE_DIR}/tests/support/synthetic_profiles.cpp)
target_link_libraries(profile_bench PRIVATE cbrtf_profile benchmark::benchmark)
target_include_directories(profile_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(features_bench features_bench.cpp)
target_link_libraries(features_bench PRIVATE cbrtf_design benchmark::benchmark)
target_compile_definitions(features_bench PRIVATE CBRTF_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

add_executable(query_bench query_bench.cpp)
target_link_libraries(query_bench PRIVATE cbrtf_design benchmark::benchmark)

add_executable(render_bench render_bench.cpp render_fixture.cpp)
target_link_libraries(render_bench PRIVATE cbrtf_design benchmark::benchmark)

add_executable(render_frame render_frame.cpp render_fixture.cpp)
target_link_libraries(render_frame PRIVATE cbrtf_design)

add_executable(optimise_bench optimise_bench.cpp render_fixture.cpp)
target_link_libraries(optimise_bench PRIVATE cbrtf_design benchmark::benchmark)

add_executable(tf_readability tf_readability.cpp)
target_link_libraries(tf_readability PRIVATE cbrtf_design)

add_executable(scale_probe scale_probe.cpp)
target_link_libraries(scale_probe PRIVATE cbrtf_design)
