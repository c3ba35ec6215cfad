# libFuzzer targets (tests/fuzz/README.md). Two roles:
#   - in the fuzz tree (APO_FUZZ=ON, clang, configured by tests/fuzz/build into build/fuzz): the
#     fuzz executables and the seed writer;
#   - in the ordinary build: ctest tests that replay each committed corpus through the fuzz
#     executables of that tree (they do not fuzz).

set(fuzz_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(APO_FUZZ_TARGETS cdr json mcap)

if(APO_FUZZ)
  # No fuzz target reaches the classifier's observation correction (fine localization, the ODL,
  # the repair; correct_task is called by the node and `apo classify` only): it is left out of
  # this tree, which keeps its compile small.
  get_target_property(rc_sources relation_classifier_core SOURCES)
  list(FILTER rc_sources EXCLUDE REGEX "/(observation_correction|fine_localization)\\.cpp$")
  set_property(TARGET relation_classifier_core PROPERTY SOURCES ${rc_sources})

  # The conversions the stages run on a sample that passed validation, compiled in directly (the
  # *_node libraries would bring the nodes and their DDS wiring for nothing).
  set(conversions
    ${PROJECT_SOURCE_DIR}/services/planner/src/conversions.cpp
    ${PROJECT_SOURCE_DIR}/services/executor/src/conversions.cpp
    ${PROJECT_SOURCE_DIR}/services/segmenter/src/conversions.cpp
    ${PROJECT_SOURCE_DIR}/services/recognizer/src/conversions.cpp
    ${PROJECT_SOURCE_DIR}/services/sensor_sim/src/conversions.cpp)
  add_library(apo_fuzz_conversions STATIC ${conversions})
  # Harnesses include them as "<service>/src/conversions.hpp".
  target_include_directories(apo_fuzz_conversions PUBLIC ${PROJECT_SOURCE_DIR}/services)
  target_link_libraries(apo_fuzz_conversions PUBLIC
    apo::idl apo::dds apo::relation_classifier_msg apo::planner_core apo::executor_core
    apo::segmenter_core apo::recognizer_core apo::sensor_sim_core)

  # The recorder's CDR <-> JSON of `apo bag cat` (in recorder_node, with the player).
  add_library(apo_fuzz_recorder STATIC ${PROJECT_SOURCE_DIR}/services/recorder/src/conversions.cpp)
  target_include_directories(apo_fuzz_recorder PUBLIC ${PROJECT_SOURCE_DIR}/services)
  target_link_libraries(apo_fuzz_recorder PUBLIC apo::recorder_core apo::dds apo::idl)

  set(json_libs apo::idl apo::common apo::launch apo::segmenter_core apo::planner_core apo::executor_core
    apo::relation_classifier_core apo::sensor_sim_core apo::recorder_core apo::recognizer_core)

  function(apo_add_fuzzer name)
    cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS} apo_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(fuzz_${name} PRIVATE APO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endfunction()
  apo_add_fuzzer(cdr LIBS apo_fuzz_conversions)
  apo_add_fuzzer(json LIBS ${json_libs})
  apo_add_fuzzer(mcap LIBS apo_fuzz_recorder)

  # Writes the seed corpora (tests/fuzz/corpus/*) from the message samples, the shipped JSON and
  # a small recording: tests/fuzz/seeds.
  add_executable(fuzz_seeds seeds.cpp)
  target_link_libraries(fuzz_seeds PRIVATE apo_fuzz_recorder apo_warnings)
  target_compile_definitions(fuzz_seeds PRIVATE APO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

  add_custom_target(apo_fuzzers DEPENDS fuzz_cdr fuzz_json fuzz_mcap fuzz_seeds)
elseif(BUILD_TESTING)
  # One test per target: every file of its corpus and of its regression inputs run once through
  # the sanitized executable. Skipped (code 77) when the fuzz tree is not built.
  set(APO_FUZZ_BUILD_DIR ${PROJECT_BINARY_DIR}/fuzz CACHE PATH "The fuzz tree (tests/fuzz/build)")
  foreach(t IN LISTS APO_FUZZ_TARGETS)
    add_test(NAME fuzz_replay.${t}
      COMMAND ${fuzz_dir}/replay ${APO_FUZZ_BUILD_DIR}/bin/fuzz_${t} ${fuzz_dir}/corpus/${t}
        ${fuzz_dir}/regressions/${t})
    set_tests_properties(fuzz_replay.${t} PROPERTIES SKIP_RETURN_CODE 77 LABELS fuzz TIMEOUT 300)
  endforeach()
endif()
