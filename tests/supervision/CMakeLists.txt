# Supervision over real processes: `apo status` against running stages (status_test) and the
# launcher's watchdog killing and restarting a hung stage (watchdog_test). Each test case runs in
# a process of its own and so on a DDS domain of its own (test_domain.hpp: claimed_domain()).
if(TARGET apo-relation-classifier AND TARGET apo-planner AND TARGET apo-segmenter)
  # Serial: the 2 s death deadline is about the status tool, not about a loaded machine.
  apo_add_gtest(status_test SERIAL
    SOURCES status_test.cpp
    LIBS apo_test_support nlohmann_json::nlohmann_json
    LABELS "status;dds")
  add_dependencies(status_test apo apo-relation-classifier apo-planner apo-segmenter)
endif()

if(TARGET apo-relation-classifier)
  apo_add_gtest(watchdog_test SERIAL
    SOURCES watchdog_test.cpp
    LIBS apo_launch_testing apo_test_support nlohmann_json::nlohmann_json
    LABELS "launch;dds")
  add_dependencies(watchdog_test apo apo-launch apo-relation-classifier)
endif()

# The live recognizer swap (issue 10): apo demo without its recognizer, which runs under a launcher
# of its own and is replaced by the other implementation at one moment of one task.
if(TARGET apo-recognizer-pcl AND TARGET apo-recognizer-ppf AND TARGET apo-planner
   AND TARGET apo-executor AND TARGET apo-segmenter AND TARGET apo-sensor-sim)
  apo_add_gtest(recognizer_swap_test SERIAL
    SOURCES recognizer_swap_test.cpp
    LIBS apo_test_support nlohmann_json::nlohmann_json
    LABELS "launch;dds;e2e")
  add_dependencies(recognizer_swap_test apo apo-relation-classifier apo-planner apo-executor
                   apo-segmenter apo-sensor-sim apo-recognizer-pcl apo-recognizer-ppf)
endif()

# The kill matrix (issue 10): apo demo with each process killed at three moments of each task and
# restarted by the launcher. CI runs a seeded sample of 4 runs (seed 8: the recognizer during
# task 3, the simulator while the person moves, ...); tests/supervision/kill_matrix runs all 54.
if(TARGET apo-relation-classifier AND TARGET apo-planner AND TARGET apo-executor
   AND TARGET apo-segmenter AND TARGET apo-sensor-sim AND TARGET apo-recognizer-pcl)
  add_executable(kill_matrix kill_matrix.cpp)
  target_link_libraries(kill_matrix PRIVATE apo_test_support nlohmann_json::nlohmann_json
                        apo_warnings)
  set_target_properties(kill_matrix PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_dependencies(kill_matrix apo apo-relation-classifier apo-planner apo-executor apo-segmenter
                   apo-sensor-sim apo-recognizer-pcl)
  add_test(NAME kill_matrix_sample COMMAND kill_matrix --sample 4 --seed 8)
  set_tests_properties(kill_matrix_sample PROPERTIES
    LABELS "launch;dds;e2e" RUN_SERIAL TRUE TIMEOUT 600
    ENVIRONMENT "APO_BIN_DIR=${CMAKE_BINARY_DIR}/bin;APO_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# The soak (issue 10): apo demo soak --repeat N for 30 minutes with the RSS of every stage
# sampled; run by tests/supervision/soak, not a ctest.
if(TARGET apo-relation-classifier AND TARGET apo-planner AND TARGET apo-executor
   AND TARGET apo-segmenter AND TARGET apo-sensor-sim AND TARGET apo-recognizer-pcl)
  add_executable(soak soak.cpp)
  target_link_libraries(soak PRIVATE apo_test_support apo::sensor_sim_core
                        nlohmann_json::nlohmann_json apo_warnings)
  set_target_properties(soak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_dependencies(soak apo apo-relation-classifier apo-planner apo-executor apo-segmenter
                   apo-sensor-sim apo-recognizer-pcl)
endif()
