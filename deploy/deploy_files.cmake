# The deployment files that name paths: the systemd units, apo.env, the services' configs and
# the launch files. Included by deploy/CMakeLists.txt at configure time (the build tree's units,
# and a preview of the installed ones) and by the install script at install time, where the
# installed files are configured for the prefix actually installed to: `cmake --install build
# --prefix P` yields units, configs and launch files that name P.
#
# Install layout (relative dirs as GNUInstallDirs; FULL = made absolute like GNUInstallDirs):
#   BINDIR/                    every apo-* executable and the `apo` CLI
#   FULL_SYSCONFDIR/apo/       apo.env and each service's <name>.json
#   DATADIR/apo/               models/ workcells/ scenarios/ fastdds/ launch/
#   lib/systemd/system/        the units; lib/sysusers.d/apo.conf the `apo` user
#   DOCDIR/deploy.md           deploy/README.md

# <var> = <dir> (a relative install dir, as CMAKE_INSTALL_<DIR>) made absolute under <prefix> the
# way GNUInstallDirs makes CMAKE_INSTALL_FULL_<DIR>: etc/ and var/ of the prefixes / and /usr
# are /etc and /var, of /opt/<x> they are /etc/opt/<x> and /var/opt/<x>.
function(apo_full_install_dir var prefix dir)
  string(REGEX REPLACE "(.)/+$" "\\1" prefix "${prefix}")
  if(IS_ABSOLUTE "${dir}")
    set(full "${dir}")
  elseif(dir MATCHES "^(etc|var)(/|$)" AND prefix MATCHES "^/(usr)?$")
    set(full "/${dir}")
  elseif(dir MATCHES "^(etc|var)(/|$)" AND prefix MATCHES "^/opt/")
    string(REGEX REPLACE "^(etc|var)" "/\\1${prefix}" full "${dir}")
  elseif(prefix STREQUAL "/")
    set(full "/${dir}")
  else()
    set(full "${prefix}/${dir}")
  endif()
  set(${var} "${full}" PARENT_SCOPE)
endfunction()

# Sets, in the caller, the absolute install paths under <prefix>: APO_INSTALL_BIN_DIR,
# APO_INSTALL_CONFIG_DIR (sysconfdir/apo), APO_INSTALL_DATA_DIR (datadir/apo),
# APO_INSTALL_UNIT_DIR, APO_INSTALL_SYSUSERS_DIR, APO_INSTALL_DOC_DIR. Reads the relative dirs
# APO_BINDIR, APO_SYSCONFDIR, APO_DATADIR, APO_DOCDIR.
function(apo_install_paths prefix)
  apo_full_install_dir(bin "${prefix}" "${APO_BINDIR}")
  apo_full_install_dir(etc "${prefix}" "${APO_SYSCONFDIR}")
  apo_full_install_dir(data "${prefix}" "${APO_DATADIR}")
  apo_full_install_dir(doc "${prefix}" "${APO_DOCDIR}")
  apo_full_install_dir(lib "${prefix}" "lib")
  set(APO_INSTALL_BIN_DIR "${bin}" PARENT_SCOPE)
  set(APO_INSTALL_CONFIG_DIR "${etc}/apo" PARENT_SCOPE)
  set(APO_INSTALL_DATA_DIR "${data}/apo" PARENT_SCOPE)
  set(APO_INSTALL_UNIT_DIR "${lib}/systemd/system" PARENT_SCOPE)
  set(APO_INSTALL_SYSUSERS_DIR "${lib}/sysusers.d" PARENT_SCOPE)
  set(APO_INSTALL_DOC_DIR "${doc}" PARENT_SCOPE)
endfunction()

# <var> = the sandbox settings of systemd/hardening.conf without its comments. A tree under a
# home directory (a developer's build tree) needs ProtectHome=read-only instead of yes.
function(apo_hardening var template_dir tree)
  file(STRINGS "${template_dir}/hardening.conf" lines REGEX "^[A-Za-z]")
  if(tree MATCHES "^/(home|root|run/user)(/|$)")
    list(TRANSFORM lines REPLACE "^ProtectHome=yes$" "ProtectHome=read-only")
  endif()
  list(JOIN lines "\n" text)
  set(${var} "${text}" PARENT_SCOPE)
endfunction()

# Configures unit template <template_dir>/<template>.in as <out_dir>/<template>, with the
# service's configs in <config_dir>. Reads APO_BIN_DIR, APO_ENV_FILE, APO_DOC_URL,
# APO_USER_SETTINGS, APO_HARDENING and APO_FAST_DISCOVERY_SERVER.
function(apo_configure_unit template_dir template out_dir config_dir)
  set(APO_CONFIG_DIR "${config_dir}")
  configure_file("${template_dir}/${template}.in" "${out_dir}/${template}" @ONLY)
endfunction()

# A service's config <in> as <out>: its paths into the source tree's deploy/ folder
# ("../../../deploy/models", relative to services/<name>/config/) name <data_dir>/... instead.
function(apo_configure_service_config in out data_dir)
  file(READ "${in}" text)
  string(REGEX REPLACE "\"(\\.\\./)+deploy/" "\"${data_dir}/" text "${text}")
  if(text MATCHES "\"(\\.\\./)+")
    message(FATAL_ERROR "${in}: a relative path out of its folder that is not into deploy/; "
                        "it cannot be installed (deploy/deploy_files.cmake)")
  endif()
  file(WRITE "${out}" "${text}")
endfunction()

# A launch file <in> as <out>: ${APO_SOURCE_DIR}/services/<name>/config/ becomes <config_dir>/
# and ${APO_SOURCE_DIR}/deploy/ becomes <data_dir>/ (${APO_BIN_DIR} stays: the launcher's own
# directory, the installed bin/).
function(apo_configure_launch_file in out config_dir data_dir)
  file(READ "${in}" text)
  string(REGEX REPLACE [[\$\{APO_SOURCE_DIR\}/services/[a-z_]+/config/]] "${config_dir}/"
    text "${text}")
  string(REGEX REPLACE [[\$\{APO_SOURCE_DIR\}/deploy/]] "${data_dir}/" text "${text}")
  if(text MATCHES [[\$\{APO_SOURCE_DIR\}]])
    message(FATAL_ERROR "${in} names \${APO_SOURCE_DIR} other than in services/*/config/ or "
                        "deploy/: it cannot be installed (deploy/deploy_files.cmake)")
  endif()
  file(WRITE "${out}" "${text}")
endfunction()

# Configures the installed units and apo.env for <prefix> into <out_dir>. Reads
# APO_TEMPLATE_DIR, APO_UNIT_TEMPLATES, APO_SERVICE_USER, APO_FAST_DISCOVERY_SERVER and the
# relative dirs of apo_install_paths.
function(apo_configure_install_units prefix out_dir)
  apo_install_paths("${prefix}")
  set(APO_BIN_DIR "${APO_INSTALL_BIN_DIR}")
  set(APO_ENV_FILE "${APO_INSTALL_CONFIG_DIR}/apo.env")
  set(APO_DOC_URL "file://${APO_INSTALL_DOC_DIR}/deploy.md")
  set(APO_USER_SETTINGS "User=${APO_SERVICE_USER}\nGroup=${APO_SERVICE_USER}")
  apo_hardening(APO_HARDENING "${APO_TEMPLATE_DIR}" "${prefix}")
  foreach(template IN LISTS APO_UNIT_TEMPLATES)
    apo_configure_unit("${APO_TEMPLATE_DIR}" "${template}" "${out_dir}" "${APO_INSTALL_CONFIG_DIR}")
  endforeach()
  set(APO_PROFILE_DIR "${APO_INSTALL_DATA_DIR}/fastdds")
  configure_file("${APO_TEMPLATE_DIR}/apo.env.in" "${out_dir}/apo.env" @ONLY)
endfunction()

# The install step (install(CODE) in deploy/CMakeLists.txt): configures the units, apo.env, the
# configs (APO_SERVICE_CONFIGS) and the launch files (APO_LAUNCH_FILES) for
# CMAKE_INSTALL_PREFIX in a staging folder below APO_STAGING_DIR and installs them with
# file(INSTALL), which honours DESTDIR and records them in install_manifest.txt.
function(apo_install_configured_files)
  set(prefix "${CMAKE_INSTALL_PREFIX}")
  string(SHA1 key "$ENV{DESTDIR}${prefix}")
  set(stage "${APO_STAGING_DIR}/${key}")
  file(REMOVE_RECURSE "${stage}")
  apo_install_paths("${prefix}")
  apo_configure_install_units("${prefix}" "${stage}/units")
  foreach(config IN LISTS APO_SERVICE_CONFIGS)
    get_filename_component(name "${config}" NAME)
    apo_configure_service_config("${config}" "${stage}/etc/${name}" "${APO_INSTALL_DATA_DIR}")
  endforeach()
  foreach(launch IN LISTS APO_LAUNCH_FILES)
    get_filename_component(name "${launch}" NAME)
    apo_configure_launch_file("${launch}" "${stage}/launch/${name}" "${APO_INSTALL_CONFIG_DIR}"
      "${APO_INSTALL_DATA_DIR}")
  endforeach()

  list(TRANSFORM APO_UNIT_TEMPLATES PREPEND "${stage}/units/" OUTPUT_VARIABLE units)
  file(INSTALL DESTINATION "${APO_INSTALL_UNIT_DIR}" TYPE FILE FILES ${units})
  file(INSTALL DESTINATION "${APO_INSTALL_CONFIG_DIR}" TYPE FILE FILES "${stage}/units/apo.env")
  file(GLOB configs "${stage}/etc/*.json")
  file(INSTALL DESTINATION "${APO_INSTALL_CONFIG_DIR}" TYPE FILE FILES ${configs})
  file(GLOB launches "${stage}/launch/*.json")
  file(INSTALL DESTINATION "${APO_INSTALL_DATA_DIR}/launch" TYPE FILE FILES ${launches})
  file(REMOVE_RECURSE "${stage}")
endfunction()
