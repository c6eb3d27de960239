# SPDX-License-Identifier: GPL-3.0-or-later
# Software version and git commit, baked into a generated header for provenance records. The
# commit is read again at every build (WriteVersionHeader.cmake), not only when CMake
# configures, so a binary never records the commit of an earlier configure.
set(PARACHUTE_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/parachute/Version.hpp)
set(parachute_version_args -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -DTEMPLATE=${CMAKE_CURRENT_LIST_DIR}/Version.hpp.in
    -DOUT=${PARACHUTE_VERSION_HEADER} -DPROJECT_VERSION=${PROJECT_VERSION})
# Once now, so that the header exists before the first build.
execute_process(COMMAND ${CMAKE_COMMAND} ${parachute_version_args} -P ${CMAKE_CURRENT_LIST_DIR}/WriteVersionHeader.cmake)
add_custom_target(parachute_version_header
                  COMMAND ${CMAKE_COMMAND} ${parachute_version_args} -P ${CMAKE_CURRENT_LIST_DIR}/WriteVersionHeader.cmake
                  BYPRODUCTS ${PARACHUTE_VERSION_HEADER}
                  VERBATIM)
add_library(parachute_version INTERFACE)
add_library(parachute::version ALIAS parachute_version)
target_include_directories(parachute_version INTERFACE ${CMAKE_BINARY_DIR}/generated)
# Every target that links parachute::version builds after the header is refreshed.
add_dependencies(parachute_version parachute_version_header)
