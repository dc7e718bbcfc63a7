# `cmake --install` and the CMake package: an installed prefix gives
# find_package(cager) and the targets cager::cager (the library),
# cager::arch (opt-in: cager's -march for the consumer's own code) and, with
# COMPONENTS cagegen, cager::cagegen (the automatic cage builder, GPL).
# Install components: library (static library, headers, package files),
# cagegen (its library and header), cli (the `cager` program).
include(CMakePackageConfigHelpers)

set(CAGER_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/cager" CACHE STRING
  "Where the CMake package files go, relative to the prefix")
mark_as_advanced(CAGER_INSTALL_CMAKEDIR)

set_target_properties(cager_arch PROPERTIES EXPORT_NAME arch)
install(TARGETS cager cager_arch EXPORT cagerTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT library)
# The cage builder's header goes with the cage builder.
install(DIRECTORY include/cager DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT library
  PATTERN cagegen EXCLUDE)
install(EXPORT cagerTargets NAMESPACE cager:: DESTINATION ${CAGER_INSTALL_CMAKEDIR}
  COMPONENT library)

configure_package_config_file(cmake/cagerConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cagerConfig.cmake INSTALL_DESTINATION ${CAGER_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same minor matches.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cagerConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES
  ${PROJECT_BINARY_DIR}/cagerConfig.cmake
  ${PROJECT_BINARY_DIR}/cagerConfigVersion.cmake
  # SuiteSparse 5 has no CMake package: the config finds CHOLMOD with this.
  cmake/FindCHOLMOD.cmake
  DESTINATION ${CAGER_INSTALL_CMAKEDIR} COMPONENT library)

if(CAGER_BUILD_CAGEGEN)
  # Its own export set and component: the CGAL packages it uses
  # (Alpha_wrap_3, Surface_mesh_simplification) are GPL-3.0-or-later, so a
  # program that links cager::cagegen is bound by the GPL; one that links
  # cager::cager alone is not.
  set_target_properties(cager_cagegen PROPERTIES EXPORT_NAME cagegen)
  install(TARGETS cager_cagegen EXPORT cagerCagegenTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT cagegen)
  install(DIRECTORY include/cager/cagegen DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cager
    COMPONENT cagegen)
  install(EXPORT cagerCagegenTargets NAMESPACE cager:: DESTINATION ${CAGER_INSTALL_CMAKEDIR}
    COMPONENT cagegen)
endif()

if(CAGER_BUILD_CLI)
  install(TARGETS cager_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
endif()
