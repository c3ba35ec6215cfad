# apo: the user CLI (demo, launch, topic, status, ...).
add_subdirectory(launch)

add_executable(apo
  src/main.cpp
  src/args.cpp
  src/demo_command.cpp
  src/demo_pipeline.cpp
  src/demo_report.cpp
  src/demo_setup.cpp
  src/status_command.cpp
  src/topic_command.cpp
)
target_link_libraries(apo PRIVATE apo::dds apo_launch apo::relation_classifier_tool
  apo::planner_tool apo::recorder_bag apo::sensor_sim_core apo_warnings)
