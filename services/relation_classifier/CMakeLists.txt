# apo-relation-classifier (Ikeuchi & Suehiro 1994, Sec. III-B, III-C, IV-C, IV-D): world models in,
# relation transitions out.
#   relation_classifier_core  the pure algorithm: contacts, the ten relations, the disassembly
#                             simulation, the segment join (Eigen + apo_common only)
#   relation_classifier_tool  `apo classify` (pure as well; the CLI links it)
#   relation_classifier_msg   conversions of apo/relation/transition (also the planner's and
#                             the executor's)
#   relation_classifier_node  DDS wiring
#   apo-relation-classifier   the executable

add_library(relation_classifier_core
  src/contacts.cpp
  src/corrected_world.cpp
  src/fine_localization.cpp
  src/observation_correction.cpp
  src/identification.cpp
  src/joiner.cpp
  src/json.cpp
  src/params.cpp
  src/polygon.cpp
  src/relation.cpp
)
add_library(apo::relation_classifier_core ALIAS relation_classifier_core)
target_include_directories(relation_classifier_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(relation_classifier_core
  PUBLIC Eigen3::Eigen apo::common
  PRIVATE apo_warnings)
# Default model directory and workcell when the config names none: the source tree's deploy/.
target_compile_definitions(relation_classifier_core PRIVATE
  APO_RELATION_CLASSIFIER_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
apo_register_core(relation_classifier_core)

add_library(relation_classifier_tool src/classify_command.cpp)
add_library(apo::relation_classifier_tool ALIAS relation_classifier_tool)
target_include_directories(relation_classifier_tool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(relation_classifier_tool
  PUBLIC apo::relation_classifier_core
  PRIVATE apo_warnings)
apo_register_core(relation_classifier_tool)

# The one conversion of apo/relation/transition to and from the core types, for the classifier
# and for the stages that read the topic (planner, executor). Its header is outside include/,
# which is the pure core's.
add_library(relation_classifier_msg src/conversions.cpp)
add_library(apo::relation_classifier_msg ALIAS relation_classifier_msg)
target_include_directories(relation_classifier_msg PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include_msg)
target_link_libraries(relation_classifier_msg
  PUBLIC apo::relation_classifier_core apo::dds
  PRIVATE apo_warnings)

add_library(relation_classifier_node src/relation_classifier_node.cpp)
target_include_directories(relation_classifier_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(relation_classifier_node
  PUBLIC apo::relation_classifier_msg
  PRIVATE apo_warnings)

add_executable(apo-relation-classifier src/main.cpp)
target_link_libraries(apo-relation-classifier PRIVATE relation_classifier_node apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(relation_classifier_test
    SOURCES test/relation_test.cpp
    LIBS apo::relation_classifier_core)
  apo_add_gtest(relation_classifier_geometry_test
    SOURCES
      test/polygon_test.cpp
      test/contacts_test.cpp
      test/fine_localization_test.cpp
      test/identification_test.cpp
      test/joiner_test.cpp
      test/params_test.cpp
    LIBS apo::relation_classifier_core)
  apo_add_gtest(relation_classifier_tool_test
    SOURCES test/classify_command_test.cpp test/json_test.cpp
    LIBS apo::relation_classifier_tool)
  apo_add_gtest(relation_classifier_node_test
    SOURCES test/conversions_test.cpp test/node_test.cpp
    LIBS relation_classifier_node)
  foreach(t relation_classifier_geometry_test relation_classifier_tool_test
            relation_classifier_node_test)
    # Fallback for running the binaries by hand; ctest sets APO_SOURCE_DIR.
    target_compile_definitions(${t} PRIVATE APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
