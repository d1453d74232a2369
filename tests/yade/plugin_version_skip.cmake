# SPDX-License-Identifier: MIT
# cmake -DSOURCE_DIR=... -DBUILD_DIR=... -P plugin_version_skip.cmake
# Configures polyell as if the YADE headers were of another version than the installed yade:
# configure must succeed, skip the plugin with one clear line, and build no plugin target.
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BUILD_DIR} -DPOLYELL_YADE_HEADERS_VERSION=2000.01
          -DPOLYELL_BUILD_TESTS=OFF -DPOLYELL_BUILD_PYTHON=OFF -DPOLYELL_BUILD_BENCH=OFF
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure failed (${rc}):\n${out}\n${err}")
endif()
string(REGEX MATCHALL "polyell: YADE plugin skipped[^\n]*" lines "${out}")
list(LENGTH lines count)
if(NOT count EQUAL 1 OR NOT lines MATCHES "the headers are of 2000.01")
  message(FATAL_ERROR "expected one 'YADE plugin skipped' line naming the versions, got:\n${out}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BUILD_DIR} --target help OUTPUT_VARIABLE targets)
if(targets MATCHES "polyell_yade")
  message(FATAL_ERROR "the plugin's targets exist although it was skipped:\n${targets}")
endif()
message(STATUS "ok: ${lines}")
