cmake_minimum_required(VERSION 3.22)
project(apo VERSION 0.1.0 LANGUAGES C CXX)

# APO: assembly plan from observation (Ikeuchi & Suehiro 1994) as DDS microservices.
# One build tree; every executable lands in build/bin/.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
# APO_FUZZ: this tree is the libFuzzer build of tests/fuzz (clang, its own build directory,
# configured by tests/fuzz/build); only the fuzz targets and what they link are built in it.
option(APO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; a separate build tree)" OFF)
if(APO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "APO_FUZZ needs clang (tests/fuzz/build configures it)")
  endif()
  # Every translation unit is instrumented for coverage, ASan and UBSan; the fuzz executables
  # link libFuzzer's main (tests/fuzz/CMakeLists.txt). UBSan findings abort like ASan's.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)

# Warnings as errors on the project's own targets only; third-party and generated headers are
# SYSTEM includes so their warnings never fail our build.
add_library(apo_warnings INTERFACE)
# Designated initializers that leave fields at their defaults are the house style for params
# structs, so GCC's missing-field-initializers warning is off.
target_compile_options(apo_warnings INTERFACE -Wall -Wextra -Wpedantic -Werror
  -Wno-missing-field-initializers)
if(APO_FUZZ)
  # The gcc build is the warnings gate; clang's extra warnings do not fail the fuzz build.
  target_compile_options(apo_warnings INTERFACE -Wno-error)
endif()

include(CTest)
enable_testing()

# apo_add_gtest(NAME [SERIAL] SOURCES... LIBS libs...): one GoogleTest executable registered with
# ctest. Tests are discovered per test case so ctest -j runs them in parallel; SERIAL runs them
# alone (for tests that time real processes, which a loaded machine would make flaky).
include(GoogleTest)
function(apo_add_gtest name)
  cmake_parse_arguments(ARG "SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main apo_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  # One value per property: gtest_discover_tests re-splits lists, so the two variables travel as
  # ENVIRONMENT and ENVIRONMENT_MODIFICATION. Test names carry the executable as prefix, so
  # `ctest -R common_test` selects a whole binary.
  set(props ENVIRONMENT "APO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    ENVIRONMENT_MODIFICATION "APO_BIN_DIR=set:${PROJECT_BINARY_DIR}/bin")
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  if(ARG_SERIAL)
    list(APPEND props RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 TEST_PREFIX "${name}." PROPERTIES ${props})
endfunction()

# The dependency rule of DESIGN.md: a service's *_core target must never link IDL or Fast DDS.
# Called at the end of configuration; fails the configure step when a core breaks the rule.
function(apo_check_core_purity)
  get_property(cores GLOBAL PROPERTY APO_CORE_TARGETS)
  foreach(core IN LISTS cores)
    get_target_property(libs ${core} LINK_LIBRARIES)
    foreach(lib IN LISTS libs)
      if(lib MATCHES "^(fastrtps|fastcdr|apo_idl|apo::idl|apo_dds|apo::dds)$")
        message(FATAL_ERROR "${core} links ${lib}: a *_core target must not depend on DDS or IDL")
      endif()
    endforeach()
  endforeach()
endfunction()

# apo_register_core(TARGET): marks TARGET as a pure core for the purity check.
function(apo_register_core target)
  set_property(GLOBAL APPEND PROPERTY APO_CORE_TARGETS ${target})
endfunction()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(deploy)
add_subdirectory(tests)

apo_check_core_purity()
