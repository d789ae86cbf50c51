# libFuzzer harnesses (clang only; bench/fuzz.sh builds them with -DCBRTF_FUZZ=ON). The
# whole build is instrumented for coverage and AddressSanitizer + UBSan; the harnesses link
# libFuzzer's main.
foreach(harness nifti_check label_map tf_import api)
  add_executable(${harness}_fuzz ${harness}_fuzz.cpp)
  target_include_directories(${harness}_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${harness}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(nifti_check_fuzz PRIVATE cbrtf_volume)
target_link_libraries(label_map_fuzz PRIVATE cbrtf_volume)
target_link_libraries(tf_import_fuzz PRIVATE cbrtf_tf)
target_link_libraries(api_fuzz PRIVATE cbrtf_app)
