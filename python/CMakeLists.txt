# The Python module `cager` (python/cager_py.cpp) over the static library.
# Debian: python3-dev, python3-pybind11, python3-numpy (tests: python3-pytest).
# The module only imports into the Python it was built for: by default the
# system's /usr/bin/python3, for which Debian packages pybind11 and numpy
# (not the first python3 on PATH, which may be a private installation);
# -DPython_EXECUTABLE=... picks another.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(cager_python MODULE cager_py.cpp)
set_target_properties(cager_python PROPERTIES OUTPUT_NAME cager
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(cager_python PRIVATE cager::cager
  $<BUILD_INTERFACE:cager_warnings> $<BUILD_INTERFACE:cager_arch>)

# The cage builder's binding, a module of its own: it links the GPL target
# cager::cagegen, so it is GPL-3.0-or-later (python/LICENSE.md); `cager` is not.
if(CAGER_BUILD_CAGEGEN)
  pybind11_add_module(cager_cagegen_python MODULE cagegen_py.cpp)
  set_target_properties(cager_cagegen_python PROPERTIES OUTPUT_NAME cager_cagegen
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(cager_cagegen_python PRIVATE cager::cagegen
    $<BUILD_INTERFACE:cager_warnings> $<BUILD_INTERFACE:cager_arch>)
endif()

# Where `cmake --install` puts the module, relative to the prefix: the
# interpreter's own site folder name (Debian: dist-packages), under
# lib/pythonX.Y, which Debian's python3 searches for /usr/local. Also
# usable from anywhere through PYTHONPATH=<prefix>/<this folder>.
get_filename_component(_cager_site_name "${Python_SITEARCH}" NAME)
set(CAGER_PYTHON_INSTALL_DIR
  "${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${_cager_site_name}"
  CACHE STRING "Folder (relative to the prefix, or absolute) the Python module is installed into")
if(CAGER_INSTALL)
  install(TARGETS cager_python LIBRARY DESTINATION ${CAGER_PYTHON_INSTALL_DIR} COMPONENT python)
  if(CAGER_BUILD_CAGEGEN)
    install(TARGETS cager_cagegen_python LIBRARY DESTINATION ${CAGER_PYTHON_INSTALL_DIR} COMPONENT python_cagegen)
  endif()
endif()

if(CAGER_BUILD_TESTS AND CAGER_BUILD_CLI)
  # pytest over the built module; the CLI comparisons run build/cager.
  add_test(NAME python COMMAND ${CMAKE_COMMAND} -E env
    PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}
    CAGER_CLI=$<TARGET_FILE:cager_cli>
    CAGER_README=${PROJECT_SOURCE_DIR}/README.md
    CAGER_BUILD_DIR=${PROJECT_BINARY_DIR}
    ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES LABELS "python" TIMEOUT 300)
endif()
