# apo_launch: the `apo launch FILE` supervisor (no DDS). apo::launch::main is wired into the
# `apo` CLI; apo-launch is the same thing as a standalone executable.
add_library(apo_launch
  src/child_process.cpp
  src/launch.cpp
  src/launch_file.cpp
  src/line_splitter.cpp
  src/notify_socket.cpp
  src/posix.cpp
  src/supervisor.cpp
)
add_library(apo::launch ALIAS apo_launch)
target_include_directories(apo_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# ${APO_SOURCE_DIR} in launch files defaults to this source tree.
target_compile_definitions(apo_launch PRIVATE APO_LAUNCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(apo_launch
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE apo::common apo_warnings)

add_executable(apo-launch src/apo_launch_main.cpp)
target_link_libraries(apo-launch PRIVATE apo::launch apo_warnings)

if(BUILD_TESTING)
  # A stand-in service that speaks sd_notify and misbehaves on request.
  add_executable(apo-launch-test-helper test/launch_test_helper.cpp)
  target_link_libraries(apo-launch-test-helper PRIVATE apo::common apo_warnings)
  set_target_properties(apo-launch-test-helper PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)

  # Runs the launcher as a child process and reads its output; also used by tests/systemd.
  add_library(apo_launch_testing STATIC test/launch_process.cpp)
  target_include_directories(apo_launch_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/test)
  target_compile_definitions(apo_launch_testing PRIVATE
    APO_LAUNCH_EXECUTABLE="$<TARGET_FILE:apo-launch>")
  target_link_libraries(apo_launch_testing PUBLIC apo_test_support PRIVATE apo_warnings)
  add_dependencies(apo_launch_testing apo-launch)

  apo_add_gtest(launch_test
    SOURCES test/launch_file_test.cpp test/launch_test.cpp
    LIBS apo::launch apo_launch_testing
    LABELS launch)
  target_compile_definitions(launch_test PRIVATE
    APO_LAUNCH_TEST_HELPER="$<TARGET_FILE:apo-launch-test-helper>"
    APO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(launch_test apo-launch-test-helper)
endif()
