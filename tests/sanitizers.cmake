# SPDX-License-Identifier: MIT
# cmake -DSOURCE_DIR=... -DBUILD_DIR=... -P sanitizers.cmake
# Configures, builds and runs the C++ tests with -fsanitize=address,undefined (no recovery).
foreach(step configure build test)
  if(step STREQUAL "configure")
    set(cmd ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BUILD_DIR} -DCMAKE_BUILD_TYPE=RelWithDebInfo
            -DPOLYELL_SANITIZE=ON -DPOLYELL_BUILD_PYTHON=OFF -DPOLYELL_BUILD_BENCH=OFF
            -DPOLYELL_TEST_SANITIZERS=OFF -DPOLYELL_YADE=OFF)
  elseif(step STREQUAL "build")
    set(cmd ${CMAKE_COMMAND} --build ${BUILD_DIR} -j2)
  else()
    set(cmd ${CMAKE_CTEST_COMMAND} --test-dir ${BUILD_DIR} --output-on-failure -j2)
  endif()
  execute_process(COMMAND ${cmd} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "sanitizer ${step} failed (exit ${rc})")
  endif()
endforeach()
