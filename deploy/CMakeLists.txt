# Deployment: systemd units and their environment file, Fast DDS profiles, launch files, the
# workcell data, and the install rules of everything (deploy/README.md, "Install").
#
# The unit templates in systemd/ are configured
#   at configure time, into ${CMAKE_BINARY_DIR}/deploy/systemd/, for this build tree (binaries in
#     build/bin, configs in the source tree), checked by the tests in tests/systemd;
#   at configure time, into ${CMAKE_BINARY_DIR}/deploy/systemd-install/, for
#     CMAKE_INSTALL_PREFIX: a preview of the installed units, checked by tests/systemd;
#   at install time, for the prefix installed to (`cmake --install build --prefix P` included),
#     with apo.env, the services' configs and the launch files (deploy_files.cmake).
# A service's unit is generated only when its executable target exists, so this directory must
# be added after services/ (it is, in the root CMakeLists.txt).
include(GNUInstallDirs)
include(${CMAKE_CURRENT_SOURCE_DIR}/deploy_files.cmake)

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
# Executables installed besides the services': the CLI and the standalone tools.
set(apo_tool_targets apo apo-launch apo-bag)

set(apo_unit_build_dir ${CMAKE_BINARY_DIR}/deploy/systemd)
set(apo_unit_install_dir ${CMAKE_BINARY_DIR}/deploy/systemd-install)
set(APO_TEMPLATE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/systemd)
# The relative install dirs deploy_files.cmake places files by.
set(APO_BINDIR ${CMAKE_INSTALL_BINDIR})
set(APO_SYSCONFDIR ${CMAKE_INSTALL_SYSCONFDIR})
set(APO_DATADIR ${CMAKE_INSTALL_DATADIR})
set(APO_DOCDIR ${CMAKE_INSTALL_DOCDIR})

# `apo demo` of an installation finds its launch files and scenarios at ../share/apo from its
# own binary (services/cli/src/demo_setup.cpp).
file(RELATIVE_PATH apo_data_from_bin /p/${CMAKE_INSTALL_BINDIR} /p/${CMAKE_INSTALL_DATADIR}/apo)
if(NOT apo_data_from_bin STREQUAL "../share/apo")
  message(WARNING "CMAKE_INSTALL_BINDIR/DATADIR put the data at ${apo_data_from_bin} from the "
                  "binaries: an installed `apo demo` looks for ../share/apo and needs --launch")
endif()

# The build tree's units: binaries in build/bin, each service's configs in its source folder.
set(APO_BIN_DIR ${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
set(APO_ENV_FILE ${apo_unit_build_dir}/apo.env)
set(APO_DOC_URL file://${PROJECT_SOURCE_DIR}/deploy/README.md)
set(APO_USER_SETTINGS "# No User=: units of a build tree run as the user who starts them.")
apo_hardening(APO_HARDENING ${APO_TEMPLATE_DIR} ${PROJECT_BINARY_DIR})
set(APO_PROFILE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fastdds)
configure_file(systemd/apo.env.in ${apo_unit_build_dir}/apo.env @ONLY)
# Re-run CMake when the fragment changes (it is read with file(STRINGS), not configure_file).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS systemd/hardening.conf)

set(APO_UNIT_TEMPLATES apo.target apo-discovery.service)  # the templates that are configured
set(apo_units apo.target apo-discovery.service)           # the units, template instances by name
set(apo_service_configs "")                               # the configs installed to etc/apo
set(apo_installed_targets "")
foreach(template IN LISTS APO_UNIT_TEMPLATES)
  apo_configure_unit(${APO_TEMPLATE_DIR} ${template} ${apo_unit_build_dir} "")
endforeach()

# Adds unit <unit>, template <template>, running target <target> with <config_dir>/<config>.
macro(apo_add_service_unit unit template target config_dir config)
  if(NOT "${template}" IN_LIST APO_UNIT_TEMPLATES)
    apo_configure_unit(${APO_TEMPLATE_DIR} ${template} ${apo_unit_build_dir} ${config_dir})
    list(APPEND APO_UNIT_TEMPLATES ${template})
  endif()
  list(APPEND apo_units ${unit})
  list(APPEND apo_installed_targets ${target})
  set_property(GLOBAL APPEND PROPERTY APO_UNIT_TARGETS ${target})
  if(EXISTS ${config_dir}/${config})
    list(APPEND apo_service_configs ${config_dir}/${config})
  else()
    message(WARNING "${unit} runs --config ${config_dir}/${config}, which does not exist")
  endif()
endmacro()

foreach(entry IN LISTS apo_service_units)
  string(REPLACE "|" ";" fields "${entry}")
  list(GET fields 0 unit)
  list(GET fields 1 target)
  list(GET fields 2 folder)
  if(TARGET ${target})
    apo_add_service_unit(${unit}.service ${unit}.service ${target}
      ${PROJECT_SOURCE_DIR}/services/${folder}/config ${folder}.json)
  endif()
endforeach()
foreach(impl IN LISTS apo_recognizer_implementations)
  if(TARGET apo-recognizer-${impl})
    apo_add_service_unit(apo-recognizer@${impl}.service apo-recognizer@.service
      apo-recognizer-${impl} ${PROJECT_SOURCE_DIR}/services/recognizer/config
      recognizer_${impl}.json)
  endif()
endforeach()

# The units of the build tree (template instances by name), for tests/systemd.
list(JOIN apo_units "\n" apo_units_text)
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/deploy/systemd-units.txt
  CONTENT "${apo_units_text}\n" @ONLY)

# The preview of the installed units, for CMAKE_INSTALL_PREFIX.
apo_configure_install_units(${CMAKE_INSTALL_PREFIX} ${apo_unit_install_dir})

# ---- install ----------------------------------------------------------------------------------
foreach(target IN LISTS apo_tool_targets)
  if(TARGET ${target})
    list(APPEND apo_installed_targets ${target})
  endif()
endforeach()
install(TARGETS ${apo_installed_targets} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(DIRECTORY models workcells scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/apo
  FILES_MATCHING PATTERN "*.json")
install(FILES fastdds/loopback.xml fastdds/discovery_client.xml
  DESTINATION ${CMAKE_INSTALL_DATADIR}/apo/fastdds)
install(FILES systemd/apo.sysusers.conf DESTINATION lib/sysusers.d RENAME apo.conf)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME deploy.md)

# Units, apo.env, configs and launch files, configured for the prefix installed to.
file(GLOB apo_launch_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/launch/*.json)
set(apo_install_script ${CMAKE_BINARY_DIR}/deploy/install_configured_files.cmake)
file(CONFIGURE OUTPUT ${apo_install_script} @ONLY CONTENT [[
# Generated by deploy/CMakeLists.txt: run by `cmake --install` (install(SCRIPT)).
set(APO_TEMPLATE_DIR "@APO_TEMPLATE_DIR@")
set(APO_UNIT_TEMPLATES "@APO_UNIT_TEMPLATES@")
set(APO_SERVICE_CONFIGS "@apo_service_configs@")
set(APO_LAUNCH_FILES "@apo_launch_files@")
set(APO_SERVICE_USER "@APO_SERVICE_USER@")
set(APO_FAST_DISCOVERY_SERVER "@APO_FAST_DISCOVERY_SERVER@")
set(APO_BINDIR "@APO_BINDIR@")
set(APO_SYSCONFDIR "@APO_SYSCONFDIR@")
set(APO_DATADIR "@APO_DATADIR@")
set(APO_DOCDIR "@APO_DOCDIR@")
set(APO_STAGING_DIR "@CMAKE_BINARY_DIR@/deploy/install-staging")
include("@CMAKE_CURRENT_SOURCE_DIR@/deploy_files.cmake")
apo_install_configured_files()
]])
install(SCRIPT ${apo_install_script})
