# The recognizer contract over DDS: one test, run against every built implementation
# (apo-recognizer-pcl, apo-recognizer-ppf, ...) as a real process.

set(apo_recognizer_contract_impls "")
foreach(impl pcl ppf)
  if(TARGET apo-recognizer-${impl})
    list(APPEND apo_recognizer_contract_impls ${impl})
  endif()
endforeach()

if(apo_recognizer_contract_impls AND TARGET sensor_sim_core)
  list(JOIN apo_recognizer_contract_impls "," impls_text)
  apo_add_gtest(recognizer_contract_test
    SOURCES recognizer_contract_test.cpp
    LIBS apo::dds apo::sensor_sim_core apo_test_support
    LABELS sensing)
  target_compile_definitions(recognizer_contract_test PRIVATE
    APO_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    APO_RECOGNIZER_IMPLEMENTATIONS="${impls_text}")
  foreach(impl IN LISTS apo_recognizer_contract_impls)
    add_dependencies(recognizer_contract_test apo-recognizer-${impl})
  endforeach()
endif()
