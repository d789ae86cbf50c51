find_package(GTest REQUIRED)
include(GoogleTest)

# Tests find ../shared beside the repository root; CI (CI=true) fails where it is absent.
set(CBRTF_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "the shared data folder")

add_executable(cbrtf_tests
  test_support.cpp
  volume_test.cpp
  patient_frame_test.cpp
  phantom_test.cpp
  phantom_layout_test.cpp
  rays_test.cpp
  kb_test.cpp
  cli_test.cpp
  mpr_test.cpp
  render_test.cpp
  visibility_test.cpp
  retrieval_test.cpp
  profile_test.cpp
  features_test.cpp
  ray_band_test.cpp
  tf_design_test.cpp
  tf_test.cpp
  tf_exchange_test.cpp
  tf_exchange_paraview2d_test.cpp
  server_test.cpp
  hardening_test.cpp
  image_index_test.cpp
  feature_block_test.cpp
  ${PROJECT_SOURCE_DIR}/tests/support/synthetic_profiles.cpp
)
# The tests reach into SQLite (to corrupt KBs), httplib (as the server's client), OpenCV
# (to check preprocessing) and expat (to read a ParaView state back) themselves: no module
# passes them on.
target_link_libraries(cbrtf_tests PRIVATE cbrtf_app GTest::gtest_main SQLite::SQLite3 PkgConfig::HTTPLIB ${OpenCV_LIBS}
  EXPAT::EXPAT)
target_include_directories(cbrtf_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set(TEST_OPENCV_ISYSTEM "")
foreach(dir ${OpenCV_INCLUDE_DIRS})
  list(APPEND TEST_OPENCV_ISYSTEM "-isystem" "${dir}")
endforeach()
set_source_files_properties(features_test.cpp PROPERTIES COMPILE_OPTIONS "${TEST_OPENCV_ISYSTEM}")
target_compile_definitions(cbrtf_tests PRIVATE
  CBRTF_SHARED_DIR="${CBRTF_SHARED_DIR}"
  CBRTF_BINARY="$<TARGET_FILE:cbrtf>")
add_dependencies(cbrtf_tests cbrtf)
gtest_discover_tests(cbrtf_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
# The web app in Debian's headless Chromium (tests/e2e/run.sh; 77: skipped, with the reason).
add_test(NAME WebApp.EndToEndInChromium
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/e2e/run.sh $<TARGET_FILE:cbrtf> ${CMAKE_BINARY_DIR}/e2e)
set_tests_properties(WebApp.EndToEndInChromium PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS e2e)
# The DTW kernels' CPU clones against each other (tests/cpu_clones/run.sh; 77: skipped).
add_executable(cbrtf_cpu_clone_digest cpu_clones/digest.cpp)
target_link_libraries(cbrtf_cpu_clone_digest PRIVATE cbrtf_profile)
add_test(NAME CpuClones.SameDistancesOnEveryCpu
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/cpu_clones/run.sh $<TARGET_FILE:cbrtf_cpu_clone_digest>)
set_tests_properties(CpuClones.SameDistancesOnEveryCpu PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
# The layering the build enforces: a file linked as part of the volume module cannot include
# the renderer's headers, and can include core's (the control that the probe itself builds).
foreach(probe upward downward)
  add_library(cbrtf_layering_${probe} OBJECT EXCLUDE_FROM_ALL layering/${probe}_include.cpp)
  target_link_libraries(cbrtf_layering_${probe} PRIVATE cbrtf_volume)
endforeach()
add_test(NAME Layering.UpwardIncludeIsABuildError
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target cbrtf_layering_upward)
set_tests_properties(Layering.UpwardIncludeIsABuildError PROPERTIES PASS_REGULAR_EXPRESSION "render/mpr.h: No such file")
add_test(NAME Layering.DownwardIncludeBuilds
  COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target cbrtf_layering_downward)
