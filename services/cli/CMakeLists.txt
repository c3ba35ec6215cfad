# apo: the user CLI (demo, launch, topic, status, ...).
add_subdirectory(launch)

# apo demo's report (the per-task join of the topics and its judgement), apart for its test.
add_library(apo_demo_report src/demo_report.cpp)
target_include_directories(apo_demo_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(apo_demo_report PUBLIC apo::dds PRIVATE apo_warnings)

add_executable(apo
  src/main.cpp
  src/args.cpp
  src/demo_command.cpp
  src/demo_pipeline.cpp
  src/demo_setup.cpp
  src/status_command.cpp
  src/topic_command.cpp
)
target_link_libraries(apo PRIVATE apo_demo_report apo::dds apo_launch apo::relation_classifier_tool
  apo::planner_tool apo::recorder_bag apo::sensor_sim_core apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(cli_test SOURCES test/demo_report_test.cpp LIBS apo_demo_report)
  # Fallback for running the binary by hand; ctest sets APO_SOURCE_DIR.
  target_compile_definitions(cli_test PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
