# FindCHOLMOD
# -----------
# Finds SuiteSparse's CHOLMOD (sparse Cholesky). SuiteSparse 5.x, as packaged
# by Debian 12 (libsuitesparse-dev), ships no CMake configuration, hence this module.
#
# Result variables:
#   CHOLMOD_FOUND, CHOLMOD_INCLUDE_DIR, CHOLMOD_LIBRARY, CHOLMOD_VERSION
# Imported target:
#   CHOLMOD::CHOLMOD  (headers, libcholmod and the SuiteSparse libraries it uses)

find_path(CHOLMOD_INCLUDE_DIR NAMES cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY NAMES cholmod)
find_library(CHOLMOD_SUITESPARSECONFIG_LIBRARY NAMES suitesparseconfig)
find_library(CHOLMOD_AMD_LIBRARY NAMES amd)
find_library(CHOLMOD_COLAMD_LIBRARY NAMES colamd)

if(CHOLMOD_INCLUDE_DIR AND EXISTS "${CHOLMOD_INCLUDE_DIR}/cholmod_core.h")
  file(STRINGS "${CHOLMOD_INCLUDE_DIR}/cholmod_core.h" _cholmod_version_lines
       REGEX "#define CHOLMOD_(MAIN|SUB|SUBSUB)_VERSION[ \t]+[0-9]+")
  foreach(_part MAIN SUB SUBSUB)
    string(REGEX REPLACE ".*#define CHOLMOD_${_part}_VERSION[ \t]+([0-9]+).*" "\\1"
           _cholmod_${_part} "${_cholmod_version_lines}")
  endforeach()
  set(CHOLMOD_VERSION "${_cholmod_MAIN}.${_cholmod_SUB}.${_cholmod_SUBSUB}")
  unset(_cholmod_version_lines)
endif()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(CHOLMOD
  REQUIRED_VARS CHOLMOD_LIBRARY CHOLMOD_INCLUDE_DIR CHOLMOD_SUITESPARSECONFIG_LIBRARY
  VERSION_VAR CHOLMOD_VERSION)

if(CHOLMOD_FOUND AND NOT TARGET CHOLMOD::CHOLMOD)
  add_library(CHOLMOD::CHOLMOD UNKNOWN IMPORTED)
  set_target_properties(CHOLMOD::CHOLMOD PROPERTIES
    IMPORTED_LOCATION "${CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}")
  # The shared libcholmod pulls in BLAS, LAPACK and METIS itself; these are
  # the SuiteSparse libraries whose symbols Eigen's wrapper calls directly.
  set(_cholmod_deps "${CHOLMOD_SUITESPARSECONFIG_LIBRARY}")
  foreach(_lib CHOLMOD_AMD_LIBRARY CHOLMOD_COLAMD_LIBRARY)
    if(${_lib})
      list(APPEND _cholmod_deps "${${_lib}}")
    endif()
  endforeach()
  set_property(TARGET CHOLMOD::CHOLMOD PROPERTY INTERFACE_LINK_LIBRARIES "${_cholmod_deps}")
  unset(_cholmod_deps)
endif()

mark_as_advanced(CHOLMOD_INCLUDE_DIR CHOLMOD_LIBRARY CHOLMOD_SUITESPARSECONFIG_LIBRARY
                 CHOLMOD_AMD_LIBRARY CHOLMOD_COLAMD_LIBRARY)
