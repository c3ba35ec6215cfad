# `cmake --install` into a temporary prefix, and `apo demo` run from there with neither tree in
# sight (install_test.cpp). It runs the whole pipeline, so alone (RUN_SERIAL).
add_executable(install_test install_test.cpp)
target_link_libraries(install_test PRIVATE apo_test_support nlohmann_json::nlohmann_json
  GTest::gtest GTest::gtest_main apo_warnings)
set_target_properties(install_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
target_compile_definitions(install_test PRIVATE
  APO_CMAKE_COMMAND="${CMAKE_COMMAND}"
  APO_BUILD_DIR="${PROJECT_BINARY_DIR}"
  APO_SOURCE_TREE="${PROJECT_SOURCE_DIR}")
# What the install copies must be built first.
get_property(apo_unit_targets GLOBAL PROPERTY APO_UNIT_TARGETS)
foreach(target apo apo-launch apo-bag ${apo_unit_targets})
  if(TARGET ${target})
    add_dependencies(install_test ${target})
  endif()
endforeach()
# One ctest test for the executable: its cases share one installation.
add_test(NAME install_test COMMAND install_test)
set_tests_properties(install_test PROPERTIES LABELS install RUN_SERIAL TRUE TIMEOUT 600)
