# The topic contract. fastddsgen 2.3 generates the C++ types at build time (always with -cs, once
# over all IDL files from this one flat folder); nothing generated is committed.
set(APO_IDL_FILES common sensor segment world relation plan execution status)

find_program(FASTDDSGEN fastddsgen REQUIRED)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/apo/msg)
set(idl_paths)
set(gen_sources)
set(gen_headers)
foreach(name IN LISTS APO_IDL_FILES)
  list(APPEND idl_paths ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${name}.h ${gen_dir}/${name}PubSubTypes.h)
endforeach()

add_custom_command(
  OUTPUT ${gen_sources} ${gen_headers}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen_dir}
  COMMAND ${FASTDDSGEN} -cs -replace -d ${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${idl_paths}
  DEPENDS ${idl_paths}
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "fastddsgen: generating the APO message types"
  VERBATIM)

# Generated code: compiled without our warning flags; its headers are SYSTEM includes.
add_library(apo_idl_generated ${gen_sources})
target_include_directories(apo_idl_generated SYSTEM PUBLIC
  ${CMAKE_CURRENT_BINARY_DIR}/generated ${gen_dir})
target_link_libraries(apo_idl_generated PUBLIC fastrtps fastcdr)
set_target_properties(apo_idl_generated PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Our part: validators, JSON codecs, type traits and the topic table.
add_library(apo_idl
  src/validate.cpp
  src/json.cpp
)
add_library(apo::idl ALIAS apo_idl)
target_include_directories(apo_idl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(apo_idl
  PUBLIC apo_idl_generated nlohmann_json::nlohmann_json
  PRIVATE apo_warnings)

if(BUILD_TESTING)
  apo_add_gtest(idl_test
    SOURCES test/validate_test.cpp test/json_test.cpp
    LIBS apo::idl)
endif()
