# Install rules and the exported CMake package (find_package(vsgrasp)).
# Layout (GNUInstallDirs): bin/ the executables, lib/ the libraries,
# lib/vsgrasp/ the MODULE libraries, include/vsgrasp/ the headers,
# share/vsgrasp/configs/ the configs, lib/cmake/vsgrasp/ the package.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(VSGRASP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/vsgrasp)
set(VSGRASP_INSTALL_MODULEDIR ${CMAKE_INSTALL_LIBDIR}/vsgrasp)
set(VSGRASP_INSTALL_CONFIGDIR ${CMAKE_INSTALL_DATADIR}/vsgrasp/configs)

# Programs find modules and configs relative to themselves (module_loader.cpp,
# config.cpp): only these relative paths are compiled in, so an installed tree
# can be moved and the binaries hold no source or build path.
file(RELATIVE_PATH VSGRASP_BIN_TO_LIB_DIR /${CMAKE_INSTALL_BINDIR} /${CMAKE_INSTALL_LIBDIR})
file(RELATIVE_PATH VSGRASP_BIN_TO_MODULE_DIR /${CMAKE_INSTALL_BINDIR} /${VSGRASP_INSTALL_MODULEDIR})
file(RELATIVE_PATH VSGRASP_BIN_TO_CONFIG_DIR /${CMAKE_INSTALL_BINDIR} /${VSGRASP_INSTALL_CONFIGDIR})

# The build tree mirrors the install layout for configs: a link from
# build/share/vsgrasp/configs to the source configs/ (a link, not a copy, so
# edited YAMLs and `vsgrasp sim assets` output stay in the source tree).
get_filename_component(_vsgrasp_build_configs ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${VSGRASP_BIN_TO_CONFIG_DIR} ABSOLUTE)
get_filename_component(_vsgrasp_parent ${_vsgrasp_build_configs} DIRECTORY)
file(MAKE_DIRECTORY ${_vsgrasp_parent})
if(NOT IS_SYMLINK ${_vsgrasp_build_configs})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/configs ${_vsgrasp_build_configs} SYMBOLIC)
endif()

# Static libraries by default; if built shared, libraries find each other and
# executables find lib/ relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/${VSGRASP_BIN_TO_LIB_DIR}")

# One line per folder: exports `target` as vsgrasp::<name without vsgrasp_>
# (an alias of the same name in the build tree) and installs it with the
# folder's include/ tree.
function(vsgrasp_install_library target)
  string(REGEX REPLACE "^vsgrasp_" "" name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  if(BUILD_SHARED_LIBS)
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN")
  endif()
  add_library(vsgrasp::${name} ALIAS ${target})
  target_include_directories(${target} PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  install(TARGETS ${target} EXPORT vsgrasp-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

function(vsgrasp_install_module target)
  install(TARGETS ${target} LIBRARY DESTINATION ${VSGRASP_INSTALL_MODULEDIR})
endfunction()

function(vsgrasp_install_program target)
  install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

# Called once at the end of the top-level CMakeLists: configs, version.h and
# the package files.
function(vsgrasp_install_package)
  if(TARGET vsgrasp_sim)  # VSGRASP_WITH_SIM: MuJoCo is then a (link) dependency
    set(VSGRASP_PACKAGE_WITH_SIM ON)
  else()
    set(VSGRASP_PACKAGE_WITH_SIM OFF)
  endif()
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${VSGRASP_INSTALL_CONFIGDIR})
  install(FILES ${PROJECT_BINARY_DIR}/generated/vsgrasp/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/vsgrasp)
  install(EXPORT vsgrasp-targets NAMESPACE vsgrasp:: FILE vsgrasp-targets.cmake DESTINATION ${VSGRASP_INSTALL_CMAKEDIR})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/scripts/cmake/vsgrasp-config.cmake.in
                                ${PROJECT_BINARY_DIR}/vsgrasp-config.cmake
                                INSTALL_DESTINATION ${VSGRASP_INSTALL_CMAKEDIR}
                                PATH_VARS VSGRASP_INSTALL_CONFIGDIR VSGRASP_INSTALL_MODULEDIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/vsgrasp-config-version.cmake
                                   COMPATIBILITY SameMajorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/vsgrasp-config.cmake ${PROJECT_BINARY_DIR}/vsgrasp-config-version.cmake
          DESTINATION ${VSGRASP_INSTALL_CMAKEDIR})
endfunction()
