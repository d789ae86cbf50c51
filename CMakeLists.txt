cmake_minimum_required(VERSION 3.25)
# ITK's CMake package runs C try_compile checks (HDF5), so C must be enabled.
project(cbrtf VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

# scripts/sanitize.sh: AddressSanitizer + UndefinedBehaviorSanitizer over everything.
option(CBRTF_SANITIZE "Build with ASan and UBSan" OFF)
# bench/fuzz.sh: libFuzzer harnesses (clang), with ASan and UBSan.
option(CBRTF_FUZZ "Build the libFuzzer harnesses (needs clang)" OFF)
if(CBRTF_SANITIZE OR CBRTF_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CBRTF_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONIFTI ITKIONRRD ITKIOMeta ITKIOGDCM)
find_package(SQLite3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(NLopt REQUIRED)
# Slicer's presets file (MRML); ITK's own development package already depends on expat.
find_package(EXPAT REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
# Debian's cpp-httplib is the split build (header + libcpp-httplib.so, with its defines).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# hnswlib (libhnswlib-dev) is header-only, and only src/retrieval/image_index.cpp includes it.
find_path(HNSWLIB_INCLUDE_DIR hnswlib/hnswlib.h REQUIRED)

# The web page, embedded: regenerated whenever a file under web/ changes.
file(GLOB_RECURSE CBRTF_WEB_FILES CONFIGURE_DEPENDS web/*.html web/*.js web/*.css web/*.svg)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/generated/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DWEB_DIR=${CMAKE_SOURCE_DIR}/web -DOUT=${CMAKE_BINARY_DIR}/generated/web_assets.cpp
          -P ${CMAKE_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${CBRTF_WEB_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding the web page")

# One static library per module of src/, each seeing only the headers of the modules it
# names: a module's include root (build/include/<module>) holds a link to src/<module>
# alone, and include roots travel only along PUBLIC links, so an upward or undeclared
# #include is a build error. Third-party libraries are PRIVATE unless a module's headers
# expose them (nlohmann::json in the JSON-writing modules, std::thread in core).
function(cbrtf_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(cbrtf_${name} STATIC ${M_SOURCES})
  set(root ${CMAKE_BINARY_DIR}/include/${name})
  file(MAKE_DIRECTORY ${root})
  file(CREATE_LINK ${CMAKE_SOURCE_DIR}/src/${name} ${root}/${name} SYMBOLIC)
  target_include_directories(cbrtf_${name} PUBLIC ${root})
  target_link_libraries(cbrtf_${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
endfunction()

cbrtf_module(core
  SOURCES src/core/progress.cpp src/core/paths.cpp src/core/parallel.cpp src/core/large_array.cpp
  PUBLIC Threads::Threads)
cbrtf_module(volume
  SOURCES src/volume/volume_io.cpp src/volume/dicom_series.cpp src/volume/volume.cpp src/volume/patient_frame.cpp
          src/volume/contrast_phase.cpp src/volume/soi.cpp src/volume/structures.cpp src/volume/intensity_stats.cpp
          src/volume/label_map.cpp src/volume/nifti_check.cpp src/volume/ircadb.cpp src/volume/dataset.cpp
  PUBLIC cbrtf_core
  PRIVATE ${ITK_LIBRARIES} gdcmCommon ZLIB::ZLIB nlohmann_json::nlohmann_json)
cbrtf_module(profile
  SOURCES src/profile/bounds.cpp src/profile/distances.cpp src/profile/dtw_kernel.cpp src/profile/search.cpp
  PUBLIC cbrtf_core)
# Distances must not depend on the CPU: no fused multiply-adds in the kernels' x86-64-v3 clones.
# The 8-float helpers of the abandoning test are inlined into those clones, so no call passes
# an AVX vector across the baseline ABI (-Wpsabi's warning).
target_compile_options(cbrtf_profile PRIVATE -ffp-contract=off -Wno-psabi)
cbrtf_module(report
  SOURCES src/report/bar_chart.cpp src/report/legend.cpp
  PUBLIC cbrtf_core
  PRIVATE ${OpenCV_LIBS})
cbrtf_module(rays
  SOURCES src/rays/ray_grid.cpp src/rays/profile_sampling.cpp src/rays/coplanar_images.cpp src/rays/oblique_ray.cpp
          src/rays/ray_band.cpp
  PUBLIC cbrtf_volume)
cbrtf_module(features
  SOURCES src/features/extractor.cpp src/features/cnn_extractor.cpp src/features/builtin_extractor.cpp
          src/features/preprocess.cpp src/features/model_path.cpp src/features/file_hash.cpp src/features/band_features.cpp
  PUBLIC cbrtf_rays
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
cbrtf_module(kb
  SOURCES src/kb/kb_store.cpp src/kb/kb_build.cpp src/kb/kb_info.cpp
  PUBLIC cbrtf_rays cbrtf_features nlohmann_json::nlohmann_json
  PRIVATE SQLite::SQLite3 ZLIB::ZLIB)
cbrtf_module(tf
  SOURCES src/tf/transfer_function.cpp src/tf/tents.cpp src/tf/ownership.cpp src/tf/tf_json.cpp src/tf/targets.cpp src/tf/tf_exchange.cpp
          src/tf/optimise.cpp
  PUBLIC cbrtf_volume nlohmann_json::nlohmann_json
  PRIVATE NLopt::nlopt EXPAT::EXPAT)
cbrtf_module(render
  SOURCES src/render/png_image.cpp src/render/mpr.cpp src/render/quarter_view.cpp src/render/plane_image.cpp
          src/render/camera.cpp src/render/ray_march.cpp src/render/normal_map.cpp src/render/raycaster.cpp src/render/visibility.cpp
  PUBLIC cbrtf_rays cbrtf_tf
  PRIVATE PNG::PNG)
cbrtf_module(retrieval
  SOURCES src/retrieval/ray_location.cpp src/retrieval/feature_block.cpp src/retrieval/retrieval_kb.cpp src/retrieval/retrieval.cpp
          src/retrieval/confidence.cpp src/retrieval/evaluation.cpp src/retrieval/eval_report.cpp src/retrieval/query.cpp
          src/retrieval/query_trust.cpp src/retrieval/line_evaluation.cpp src/retrieval/image_index.cpp
  PUBLIC cbrtf_profile cbrtf_kb cbrtf_report nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB)
cbrtf_module(phantom
  SOURCES src/phantom/det_math.cpp src/phantom/random_streams.cpp src/phantom/shapes.cpp
          src/phantom/structure_table.cpp src/phantom/patient.cpp src/phantom/intensities.cpp src/phantom/body_wall.cpp
          src/phantom/skeleton.cpp src/phantom/organs.cpp src/phantom/hollow_organs.cpp src/phantom/vessels.cpp
          src/phantom/anatomy.cpp src/phantom/tissue_classifier.cpp src/phantom/phantom.cpp
  PUBLIC cbrtf_volume)
# The phantom's bytes must not depend on the CPU: fused multiply-adds round differently from a
# product and a sum, and compilers emit them wherever the target CPU has them.
target_compile_options(cbrtf_phantom PRIVATE -ffp-contract=off)
cbrtf_module(design
  SOURCES src/design/query_context.cpp src/design/tf_design.cpp src/design/design_json.cpp src/design/kb_features.cpp
          src/design/phantom_population.cpp src/design/demo.cpp src/design/evaluation_runs.cpp
          src/design/tf_legend.cpp src/design/view.cpp
  PUBLIC cbrtf_retrieval cbrtf_render cbrtf_phantom nlohmann_json::nlohmann_json)
cbrtf_module(app
  SOURCES src/app/cli_args.cpp src/app/commands.cpp src/app/data_commands.cpp src/app/kb_commands.cpp
          src/app/query_commands.cpp src/app/tf_commands.cpp src/app/eval_commands.cpp src/app/server_api.cpp
          src/app/server.cpp ${CMAKE_BINARY_DIR}/generated/web_assets.cpp
  PUBLIC cbrtf_design
  PRIVATE CLI11::CLI11 PkgConfig::HTTPLIB)
target_compile_definitions(cbrtf_app PRIVATE CBRTF_VERSION="${PROJECT_VERSION}")

# ITK headers stay inside the two files that wrap it, so the rest builds fast.
# (/usr/include as a plain -I would break the compiler's #include_next.)
set(ITK_PRIVATE_INCLUDES ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM ITK_PRIVATE_INCLUDES /usr/include)
# GDCM's own header, to silence its warnings (ITK's GDCM image IO wraps it).
find_path(GDCM_INCLUDE_DIR gdcmTrace.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
list(APPEND ITK_PRIVATE_INCLUDES ${GDCM_INCLUDE_DIR})
set_source_files_properties(src/volume/volume_io.cpp src/volume/dicom_series.cpp PROPERTIES
  INCLUDE_DIRECTORIES "${ITK_PRIVATE_INCLUDES}" COMPILE_DEFINITIONS "${ITK_DEFINITIONS}")
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # Debian's ITK 5.2 knows only GCC in its compiler-detection header, so its two wrappers are
  # compiled as if by GCC 8 (only the clang fuzz build, bench/fuzz.sh, meets this).
  set_property(SOURCE src/volume/volume_io.cpp src/volume/dicom_series.cpp APPEND PROPERTY COMPILE_OPTIONS
    -U__clang__ -U__GNUC__ -U__GNUC_MINOR__ -D__GNUC__=8 -D__GNUC_MINOR__=3 -Wno-builtin-macro-redefined)
endif()
# Likewise OpenCV: only the feature extractors and the chart writer see its headers, as
# system headers (under C++20 they warn about enum arithmetic).
set(CBRTF_OPENCV_SOURCES src/features/cnn_extractor.cpp src/features/preprocess.cpp src/report/bar_chart.cpp)
set(OPENCV_ISYSTEM "")
foreach(dir ${OpenCV_INCLUDE_DIRS})
  list(APPEND OPENCV_ISYSTEM "-isystem" "${dir}")
endforeach()
set_source_files_properties(${CBRTF_OPENCV_SOURCES} PROPERTIES COMPILE_OPTIONS "${OPENCV_ISYSTEM}")

add_executable(cbrtf src/app/main.cpp)
target_link_libraries(cbrtf PRIVATE cbrtf_app)

option(CBRTF_TESTS "Build the tests" ON)
if(CBRTF_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CBRTF_FUZZ)
  add_subdirectory(fuzz)
endif()
option(CBRTF_BENCH "Build the benchmarks" OFF)
if(CBRTF_BENCH)
  add_subdirectory(bench)
endif()
