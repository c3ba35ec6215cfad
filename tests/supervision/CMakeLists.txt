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
