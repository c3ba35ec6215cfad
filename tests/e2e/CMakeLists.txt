# End to end over real processes: `apo demo SCENARIO` runs apo-sensor-sim and the five stages as
# processes on the test's own DDS domain; the tests check its JSON summary (the paper's three
# tasks, each shipped scenario, a crashed stage, SIGINT, a timeout, bad command lines).
# Each case runs seven processes that want both cores, so the cases run one at a time
# (RUN_SERIAL). APO_E2E_TIME_SCALE (default 2), APO_E2E_RECOGNIZER (pcl) and APO_E2E_LAUNCH (a
# launch file other than deploy/launch/pipeline.json) change how they run.
add_executable(e2e_test e2e_test.cpp)
target_link_libraries(e2e_test PRIVATE apo_test_support nlohmann_json::nlohmann_json
  GTest::gtest GTest::gtest_main apo_warnings)
set_target_properties(e2e_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
target_compile_definitions(e2e_test PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(stage apo apo-sensor-sim apo-segmenter apo-recognizer-pcl apo-recognizer-ppf
    apo-relation-classifier apo-planner apo-executor)
  if(TARGET ${stage})
    add_dependencies(e2e_test ${stage})
  endif()
endforeach()
gtest_discover_tests(e2e_test TEST_PREFIX "e2e_test." DISCOVERY_TIMEOUT 30
  PROPERTIES
    ENVIRONMENT "APO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    ENVIRONMENT_MODIFICATION "APO_BIN_DIR=set:${PROJECT_BINARY_DIR}/bin"
    LABELS e2e
    RUN_SERIAL TRUE
    TIMEOUT 300)
