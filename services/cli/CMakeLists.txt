# apo: the user CLI (demo, launch, topic, status, ...).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/launch/CMakeLists.txt)  # TEMP until the launcher lands
  add_subdirectory(launch)
endif()

add_executable(apo
  src/main.cpp
  src/args.cpp
  src/demo_command.cpp
  src/status_command.cpp
  src/topic_command.cpp
)
target_link_libraries(apo PRIVATE apo::dds apo_launch apo_warnings)
