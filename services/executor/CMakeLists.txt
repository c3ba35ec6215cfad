# apo-executor (Ikeuchi & Suehiro 1994, Sec. IV-D, Figs. 18-20): task plans executed in a Bullet
# physics world with a simulated parallel-jaw gripper, and verified against the observation.
#   executor_core  the pure core: Bullet world, motion macros, monitors, verification, input join
#                  (Bullet + apo_common + the relation classifier's and the planner's cores)
#   executor_node  DDS wiring and conversions
#   apo-executor   the executable

# Bullet has no imported target: wrap Debian's single-precision build (bullet.pc /
# BulletConfig.cmake; not bullet-float64, whose headers need BT_USE_DOUBLE_PRECISION).
find_package(Bullet REQUIRED)
if(BULLET_DEFINITIONS MATCHES "BT_USE_DOUBLE_PRECISION")
  message(FATAL_ERROR "the executor needs Bullet's single-precision build, found the double one")
endif()
set(executor_bullet_includes)
foreach(dir IN LISTS BULLET_INCLUDE_DIRS)
  if(NOT IS_ABSOLUTE "${dir}")
    set(dir "${BULLET_ROOT_DIR}/${dir}")
  endif()
  list(APPEND executor_bullet_includes "${dir}")
endforeach()
add_library(executor_bullet INTERFACE)
target_include_directories(executor_bullet SYSTEM INTERFACE ${executor_bullet_includes})
# Only the three libraries a headless rigid-body world needs (BULLET_LIBRARIES also lists the
# soft-body and inverse-dynamics ones).
target_link_libraries(executor_bullet INTERFACE BulletDynamics BulletCollision LinearMath)

add_library(executor_core
  src/bullet_world.cpp
  src/execution.cpp
  src/executor.cpp
  src/join.cpp
  src/params.cpp
  src/plan_check.cpp
  src/plan_run.cpp
)
add_library(apo::executor_core ALIAS executor_core)
target_include_directories(executor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(executor_core
  PUBLIC apo::common apo::relation_classifier_core apo::planner_core
  PRIVATE executor_bullet apo_warnings)
# Default model directory and workcell when the config names none: the source tree's deploy/.
target_compile_definitions(executor_core PRIVATE APO_EXECUTOR_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
apo_register_core(executor_core)

add_library(executor_node
  src/conversions.cpp
  src/executor_node.cpp
)
target_include_directories(executor_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(executor_node
  PUBLIC apo::executor_core apo::relation_classifier_msg apo::dds
  PRIVATE apo_warnings)

add_executable(apo-executor src/main.cpp)
target_link_libraries(apo-executor PRIVATE executor_node apo_warnings)

if(BUILD_TESTING)
  # The core's internals (Bullet world, plan run) are tested through their headers in src/.
  apo_add_gtest(executor_test
    SOURCES
      test/bullet_world_test.cpp
      test/executor_test.cpp
      test/faults_test.cpp
      test/join_test.cpp
      test/macros_test.cpp
      test/params_test.cpp
      test/plan_check_test.cpp
      test/scenarios_test.cpp
      test/scenes.cpp
    # The sensor simulator's core loads and validates the shipped scenarios (scenarios_test).
    LIBS apo::executor_core executor_bullet apo::sensor_sim_core
    LABELS executor)
  target_include_directories(executor_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  apo_add_gtest(executor_node_test
    SOURCES test/conversions_test.cpp test/node_test.cpp test/scenes.cpp
    LIBS executor_node
    LABELS executor)
  foreach(t executor_test executor_node_test)
    # Fallback for running the binaries by hand; ctest sets APO_SOURCE_DIR.
    target_compile_definitions(${t} PRIVATE EXECUTOR_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
