# The systemd units of deploy/systemd: systemd-analyze verify, and their ExecStart= lines run
# through the launcher (systemd is not PID 1 on build and CI machines).
include(GNUInstallDirs)
find_program(APO_SYSTEMD_ANALYZE systemd-analyze)
if(NOT APO_SYSTEMD_ANALYZE)
  message(STATUS "systemd-analyze not found: unit verification will be skipped")
  set(APO_SYSTEMD_ANALYZE "")
endif()

apo_add_gtest(systemd_units_test
  SOURCES systemd_units_test.cpp unit_file.cpp unit_file_test.cpp
  LIBS apo_launch_testing nlohmann_json::nlohmann_json
  LABELS systemd)
target_compile_definitions(systemd_units_test PRIVATE
  APO_UNIT_DIR="${CMAKE_BINARY_DIR}/deploy/systemd"
  APO_INSTALL_UNIT_DIR="${CMAKE_BINARY_DIR}/deploy/systemd-install"
  APO_UNIT_LIST="${CMAKE_BINARY_DIR}/deploy/systemd-units.txt"
  APO_INSTALL_ENV_FILE="${CMAKE_INSTALL_FULL_SYSCONFDIR}/apo/apo.env"
  APO_BIN_DIR_PATH="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  APO_BUILD_DIR="${CMAKE_BINARY_DIR}"
  APO_SYSTEMD_ANALYZE="${APO_SYSTEMD_ANALYZE}"
  APO_TEMPLATE_DIR="${PROJECT_SOURCE_DIR}/deploy/systemd"
  APO_LAUNCH_TEST_HELPER="$<TARGET_FILE:apo-launch-test-helper>")
add_dependencies(systemd_units_test apo-launch-test-helper)
# The units run these executables: build them with the test.
get_property(apo_unit_targets GLOBAL PROPERTY APO_UNIT_TARGETS)
if(apo_unit_targets)
  add_dependencies(systemd_units_test ${apo_unit_targets})
endif()

# The installed units under a real systemd, in a throw-away systemd-nspawn container
# (nspawn_test.cpp). One ctest test: its cases share one container. Skipped, saying so, where
# systemd-nspawn is missing or the test is not root.
add_executable(systemd_nspawn_test nspawn_test.cpp)
target_link_libraries(systemd_nspawn_test PRIVATE apo_test_support nlohmann_json::nlohmann_json
  GTest::gtest GTest::gtest_main apo_warnings)
set_target_properties(systemd_nspawn_test PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
target_compile_definitions(systemd_nspawn_test PRIVATE
  APO_CMAKE_COMMAND="${CMAKE_COMMAND}"
  APO_BUILD_DIR="${CMAKE_BINARY_DIR}")
# It installs the build tree: what the install copies must be built first.
foreach(target apo apo-launch apo-bag ${apo_unit_targets})
  if(TARGET ${target})
    add_dependencies(systemd_nspawn_test ${target})
  endif()
endforeach()
add_test(NAME systemd_nspawn_test COMMAND systemd_nspawn_test)
set_tests_properties(systemd_nspawn_test PROPERTIES
  LABELS "systemd;nspawn"
  RUN_SERIAL TRUE
  TIMEOUT 1800
  SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
