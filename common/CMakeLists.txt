# apo_common: the pure part (no DDS, no IDL): poses, polyhedral models, model library, workcell,
# world model, params, sd_notify client.
add_library(apo_common
  src/model_library.cpp
  src/params.cpp
  src/polyhedron.cpp
  src/pose.cpp
  src/publication_ledger.cpp
  src/sd_notify.cpp
  src/state_file.cpp
  src/workcell.cpp
  src/world_model.cpp
)
add_library(apo::common ALIAS apo_common)
target_include_directories(apo_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(apo_common
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE apo_warnings)
apo_register_core(apo_common)

if(BUILD_TESTING)
  apo_add_gtest(common_test
    SOURCES
      test/deploy_data_test.cpp
      test/model_library_test.cpp
      test/params_test.cpp
      test/polyhedron_test.cpp
      test/pose_test.cpp
      test/sd_notify_test.cpp
      test/state_file_test.cpp
      test/workcell_test.cpp
      test/world_model_test.cpp
    LIBS apo::common apo_test_support GTest::gmock
    LABELS common)
  # Fallback for running the binary by hand; ctest sets APO_SOURCE_DIR.
  target_compile_definitions(common_test PRIVATE APO_COMMON_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

add_subdirectory(dds)
