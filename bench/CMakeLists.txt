find_package(benchmark REQUIRED)

add_executable(profile_bench profile_bench.cpp ${PROJECT_SOURCE_DIR}/src/profile/synthetic_profiles.cpp)
target_link_libraries(profile_bench PRIVATE cbrtf_lib benchmark::benchmark)
