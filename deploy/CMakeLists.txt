# Deployment: systemd units and their environment file, Fast DDS profiles, launch files.
#
# The unit templates in systemd/ are configured twice:
#   ${CMAKE_BINARY_DIR}/deploy/systemd/          for this build tree (binaries in build/bin,
#                                                 configs in the source tree), checked by the
#                                                 tests in tests/systemd;
#   ${CMAKE_BINARY_DIR}/deploy/systemd-install/  with the install prefix's paths, installed by
#                                                 `cmake --install` (configured for
#                                                 CMAKE_INSTALL_PREFIX; --prefix at install time
#                                                 does not rewrite them).
# A service's unit is generated only when its executable target exists, so this directory must
# be added after services/ (it is, in the root CMakeLists.txt).
include(GNUInstallDirs)

find_program(APO_FAST_DISCOVERY_SERVER fast-discovery-server
  DOC "Fast DDS discovery server (Debian package fastdds-tools) run by apo-discovery.service")
if(NOT APO_FAST_DISCOVERY_SERVER)
  set(APO_FAST_DISCOVERY_SERVER /usr/bin/fast-discovery-server)
endif()
set(APO_SERVICE_USER apo CACHE STRING "User (and group) the installed APO units run as")

# Service units: "<unit>|<executable target>|<service folder holding config/>". Add a line here
# for a new service (and a template systemd/<unit>.service.in).
set(apo_service_units
  "apo-sensor-sim|apo-sensor-sim|sensor_sim"
  "apo-segmenter|apo-segmenter|segmenter"
  "apo-relation-classifier|apo-relation-classifier|relation_classifier"
  "apo-planner|apo-planner|planner"
  "apo-executor|apo-executor|executor"
  "apo-recorder|apo-recorder|recorder"
)
# Recognizer implementations: apo-recognizer@<impl>.service runs target apo-recognizer-<impl>
# with services/recognizer/config/recognizer_<impl>.json.
set(apo_recognizer_implementations pcl ppf)

set(apo_unit_build_dir ${CMAKE_BINARY_DIR}/deploy/systemd)
set(apo_unit_install_dir ${CMAKE_BINARY_DIR}/deploy/systemd-install)

# Configures systemd/<template>.in as <template> for the build tree and for installation.
# `config_dir` is the build tree's directory of the service's --config file ("" for none).
function(apo_configure_unit template config_dir)
  # Build tree.
  set(APO_BIN_DIR ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
  set(APO_CONFIG_DIR ${config_dir})
  set(APO_ENV_FILE ${apo_unit_build_dir}/apo.env)
  set(APO_DOC_URL file://${PROJECT_SOURCE_DIR}/deploy/README.md)
  set(APO_USER_SETTINGS "# No User=: units of a build tree run as the user who starts them.")
  configure_file(systemd/${template}.in ${apo_unit_build_dir}/${template} @ONLY)
  # Installation.
  set(APO_BIN_DIR ${CMAKE_INSTALL_FULL_BINDIR})
  set(APO_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/apo)
  set(APO_ENV_FILE ${CMAKE_INSTALL_FULL_SYSCONFDIR}/apo/apo.env)
  set(APO_DOC_URL file://${CMAKE_INSTALL_FULL_DOCDIR}/deploy.md)
  set(APO_USER_SETTINGS "User=${APO_SERVICE_USER}\nGroup=${APO_SERVICE_USER}")
  configure_file(systemd/${template}.in ${apo_unit_install_dir}/${template} @ONLY)
  install(FILES ${apo_unit_install_dir}/${template} DESTINATION lib/systemd/system)
endfunction()

# The environment file, for both trees.
set(APO_PROFILE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fastdds)
configure_file(systemd/apo.env.in ${apo_unit_build_dir}/apo.env @ONLY)
set(APO_PROFILE_DIR ${CMAKE_INSTALL_FULL_DATADIR}/apo/fastdds)
configure_file(systemd/apo.env.in ${apo_unit_install_dir}/apo.env @ONLY)
install(FILES ${apo_unit_install_dir}/apo.env DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/apo)

# Units that always exist.
apo_configure_unit(apo.target "")
apo_configure_unit(apo-discovery.service "")
set(apo_units apo.target apo-discovery.service)

foreach(entry IN LISTS apo_service_units)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 unit)
  list(GET fields 1 target)
  list(GET fields 2 folder)
  if(TARGET ${target})
    set(config_dir ${PROJECT_SOURCE_DIR}/services/${folder}/config)
    apo_configure_unit(${unit}.service ${config_dir})
    list(APPEND apo_units ${unit}.service)
    set_property(GLOBAL APPEND PROPERTY APO_UNIT_TARGETS ${target})
    if(EXISTS ${config_dir}/${folder}.json)
      install(FILES ${config_dir}/${folder}.json DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/apo)
    else()
      message(WARNING "${unit}.service runs --config ${config_dir}/${folder}.json, "
                      "which does not exist")
    endif()
  endif()
endforeach()

set(apo_recognizer_template_done FALSE)
foreach(impl IN LISTS apo_recognizer_implementations)
  if(TARGET apo-recognizer-${impl})
    set(config_dir ${PROJECT_SOURCE_DIR}/services/recognizer/config)
    if(NOT apo_recognizer_template_done)
      apo_configure_unit(apo-recognizer@.service ${config_dir})
      set(apo_recognizer_template_done TRUE)
    endif()
    list(APPEND apo_units apo-recognizer@${impl}.service)
    set_property(GLOBAL APPEND PROPERTY APO_UNIT_TARGETS apo-recognizer-${impl})
    if(EXISTS ${config_dir}/recognizer_${impl}.json)
      install(FILES ${config_dir}/recognizer_${impl}.json
        DESTINATION ${CMAKE_INSTALL_SYSCONFDIR}/apo)
    else()
      message(WARNING "apo-recognizer@${impl}.service runs --config "
                      "${config_dir}/recognizer_${impl}.json, which does not exist")
    endif()
  endif()
endforeach()

# The units of the build tree (template instances by name), for tests/systemd.
list(JOIN apo_units "\n" apo_units_text)
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/deploy/systemd-units.txt
  CONTENT "${apo_units_text}\n" @ONLY)

install(FILES systemd/apo.sysusers.conf DESTINATION lib/sysusers.d RENAME apo.conf)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME deploy.md)
install(FILES fastdds/loopback.xml fastdds/discovery_client.xml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/apo/fastdds)
