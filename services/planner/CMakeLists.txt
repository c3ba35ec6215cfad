# planner_core: task models, demons, grasp choice (Ikeuchi & Suehiro 1994, Sec. III-D, IV-D).
# Pure: apo_common and the relation classifier's core only.
add_library(planner_core
  src/demons.cpp
  src/geometry.cpp
  src/grasp.cpp
  src/join.cpp
  src/params.cpp
  src/planner.cpp
  src/task_model.cpp
)
add_library(apo::planner_core ALIAS planner_core)
target_include_directories(planner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(planner_core
  PUBLIC apo::common apo::relation_classifier_core
  PRIVATE apo_warnings)
# Default model directory and workcell when the config names none: the source tree's deploy/.
target_compile_definitions(planner_core PRIVATE APO_PLANNER_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
apo_register_core(planner_core)

# planner_node: DDS wiring and conversions.
add_library(planner_node
  src/conversions.cpp
  src/planner_node.cpp
)
target_include_directories(planner_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(planner_node
  PUBLIC apo::planner_core apo::relation_classifier_msg apo::dds
  PRIVATE apo_warnings)

add_executable(apo-planner src/main.cpp)
target_link_libraries(apo-planner PRIVATE planner_node apo_warnings)

# planner_tool: `apo plan` (the CLI links it). Task identification by the relation classifier's
# core, the plan printed in the JSON form of apo/plan/task_plan (hence planner_node's conversions).
add_library(planner_tool src/plan_command.cpp)
add_library(apo::planner_tool ALIAS planner_tool)
target_include_directories(planner_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(planner_tool
  PUBLIC apo::planner_core
  PRIVATE planner_node apo::idl apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(planner_test
    SOURCES
      test/classifier_integration_test.cpp
      test/geometry_test.cpp
      test/grasp_test.cpp
      test/join_test.cpp
      test/params_test.cpp
      test/planner_test.cpp
      test/scenes.cpp
      test/task_model_test.cpp
    LIBS apo::planner_core
    LABELS planner)
  apo_add_gtest(planner_node_test
    SOURCES
      test/conversions_test.cpp
      test/node_test.cpp
      test/scenes.cpp
    LIBS planner_node
    LABELS planner)
  apo_add_gtest(planner_tool_test
    SOURCES test/plan_command_test.cpp test/scenes.cpp
    LIBS planner_tool
    LABELS planner)
  foreach(t planner_test planner_node_test planner_tool_test)
    # Fallback for running the binaries by hand; ctest sets APO_SOURCE_DIR.
    target_compile_definitions(${t} PRIVATE PLANNER_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
