# SPDX-License-Identifier: MIT
# polyell's YADE plugin: the PolyEllipsoid Shape, its functors and contact law as YADE classes.
#
# Three libraries, installed into a folder of yade's libDir (yade loads every lib*.so there):
#   libpolyell_guard.so  no YADE symbols: at load it compares the running libyade's GNU build-id
#                        with polyell_yade.manifest (written here) and only then dlopens
#   polyell_yade.so      the physics classes (Shape, Bo1, Ig2, Ip2, Law2, the GlobalEngines), and
#   polyell_yade_gl.so   the OpenGL display functor (needs Qt's headers; skipped without them).
# The two class libraries have no "lib" prefix, so yade never loads them by itself: a plugin
# built for another yade registers nothing and every yade start keeps working.
#
# The headers are a build dependency (../shared/yade-2023.02a-dev by default; point
# POLYELL_YADE_INCLUDE_DIR at the YADE source of the installed version elsewhere).

set(POLYELL_YADE_INCLUDE_DIR "${CMAKE_SOURCE_DIR}/../shared/yade-2023.02a-dev/include" CACHE PATH
    "YADE C++ headers matching the installed yade (core/, lib/, pkg/)")
set(POLYELL_YADE_HEADERS_VERSION "2023.02a" CACHE STRING
    "YADE version the headers in POLYELL_YADE_INCLUDE_DIR come from")
set(POLYELL_YADE_LIBDIR "/usr/lib/x86_64-linux-gnu/yade-double" CACHE PATH
    "yade.config.libDir of the installed yade (holds libyade.so)")
set(POLYELL_YADE_PLUGIN_DIR "${POLYELL_YADE_LIBDIR}/polyell" CACHE PATH
    "Where cmake --install puts the plugin (a folder under yade's libDir)")

function(polyell_yade_skip why)
  message(STATUS "polyell: YADE plugin skipped (the rest of polyell builds as usual): ${why}")
endfunction()

# Read by tests/ (which registers the plugin's tests only when it is built).
set(POLYELL_YADE_BUILT OFF CACHE INTERNAL "")
set(_config "${POLYELL_YADE_LIBDIR}/py/yade/config.py")
if(NOT EXISTS "${POLYELL_YADE_INCLUDE_DIR}/core/Shape.hpp")
  polyell_yade_skip("no YADE headers in POLYELL_YADE_INCLUDE_DIR=${POLYELL_YADE_INCLUDE_DIR}")
  return()
endif()
if(NOT EXISTS "${POLYELL_YADE_LIBDIR}/libyade.so" OR NOT EXISTS "${_config}")
  polyell_yade_skip("no yade in POLYELL_YADE_LIBDIR=${POLYELL_YADE_LIBDIR} (apt-get install yade)")
  return()
endif()

# What the plugin is built against: yade's version and features, libyade's GNU build-id.
file(STRINGS "${_config}" _version_line REGEX "^version=")
file(STRINGS "${_config}" _features_line REGEX "^features=")
string(REGEX REPLACE "^version='([^']*)'.*" "\\1" _yade_version "${_version_line}")
string(REGEX REPLACE "^features='([^']*)'.*" "\\1" _yade_features "${_features_line}")
string(STRIP "${_yade_features}" _yade_features)
if(NOT _yade_version STREQUAL POLYELL_YADE_HEADERS_VERSION)
  polyell_yade_skip("the installed yade is ${_yade_version}, the headers are of ${POLYELL_YADE_HEADERS_VERSION}")
  return()
endif()
find_program(POLYELL_READELF NAMES readelf ${CMAKE_READELF})
if(NOT POLYELL_READELF)
  polyell_yade_skip("readelf (binutils) not found: cannot read libyade's build-id")
  return()
endif()
execute_process(COMMAND ${POLYELL_READELF} -n "${POLYELL_YADE_LIBDIR}/libyade.so"
                OUTPUT_VARIABLE _notes RESULT_VARIABLE _rc)
string(REGEX MATCH "Build ID: ([0-9a-f]+)" _match "${_notes}")
set(_build_id "${CMAKE_MATCH_1}")
if(NOT _rc EQUAL 0 OR _build_id STREQUAL "")
  polyell_yade_skip("libyade.so has no GNU build-id")
  return()
endif()

# Headers YADE's own headers include (Debian -dev packages, see .ci/install-deps).
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Debian interpreter (the one YADE embeds)")
find_package(Python 3.11 COMPONENTS Interpreter Development.Module)
find_path(POLYELL_EIGEN_DIR Eigen/Core PATHS /usr/include/eigen3 NO_DEFAULT_PATH)
find_path(POLYELL_BOOST_DIR boost/serialization/shared_ptr.hpp)
find_path(POLYELL_BOOST_LOG_DIR boost/log/trivial.hpp)
find_path(POLYELL_MPI_DIR mpi.h PATHS /usr/lib/x86_64-linux-gnu/openmpi/include NO_DEFAULT_PATH)
find_path(POLYELL_CGAL_DIR CGAL/Cartesian.h)
foreach(lib serialization log python311)
  find_library(POLYELL_BOOST_${lib} NAMES boost_${lib} boost_${lib}-mt)
endforeach()
set(_missing "")
foreach(v Python_FOUND POLYELL_EIGEN_DIR POLYELL_BOOST_DIR POLYELL_BOOST_LOG_DIR POLYELL_MPI_DIR
          POLYELL_CGAL_DIR POLYELL_BOOST_serialization POLYELL_BOOST_log POLYELL_BOOST_python311)
  if(NOT ${v})
    list(APPEND _missing ${v})
  endif()
endforeach()
if(_missing)
  polyell_yade_skip("missing ${_missing} (the packages are listed in .ci/install-deps)")
  return()
endif()

# The Debian build's feature macros: they change YADE's class layouts, so all are needed
# (EIGEN_DONT_ALIGN above all: without it every Eigen member has another size).
add_library(polyell_yade_flags INTERFACE)
target_compile_features(polyell_yade_flags INTERFACE cxx_std_17)
target_compile_definitions(polyell_yade_flags INTERFACE
  YADE_OPENMP YADE_MPI YADE_BOOST_LOG BOOST_LOG_DYN_LINK MAX_LOG_LEVEL=5 YADE_COMPLEX_MP
  EIGEN_DONT_VECTORIZE EIGEN_DONT_ALIGN EIGEN_DISABLE_UNALIGNED_ARRAY_ASSERT YADE_OPENGL
  YADE_FEM YADE_CGAL CGAL_DISABLE_ROUNDING_MATH_CHECK YADE_VTK THERMAL YADE_LS_DEM
  YADE_POTENTIAL_PARTICLES PARTIALSAT FLOW_ENGINE LINSOLV TWOPHASEFLOW LBM_ENGINE YADE_GTS
  YADE_GL2PS YADE_REAL_BIT=64 YADE_REAL_DEC=15)
target_compile_options(polyell_yade_flags INTERFACE -fopenmp -frounding-math
                       -Wno-deprecated-declarations)
target_include_directories(polyell_yade_flags SYSTEM INTERFACE
  ${POLYELL_YADE_INCLUDE_DIR} ${POLYELL_EIGEN_DIR} ${Python_INCLUDE_DIRS} ${POLYELL_MPI_DIR})
target_link_directories(polyell_yade_flags INTERFACE ${POLYELL_YADE_LIBDIR})
target_link_libraries(polyell_yade_flags INTERFACE pkg_dem pkg_common yade
  ${POLYELL_BOOST_serialization} ${POLYELL_BOOST_log} ${POLYELL_BOOST_python311} -fopenmp)

# The build tree is a yade prefix of its own: YADE_PREFIX=<build>/yade-prefix yade ... loads
# the freshly built plugin (symlinks to every entry of the system libDir, plus polyell/), while
# plain `yade` is untouched. ctest uses it, so the plugin is tested before any install.
set(POLYELL_YADE_PREFIX "${CMAKE_BINARY_DIR}/yade-prefix" CACHE INTERNAL "")
set(_tree "${POLYELL_YADE_PREFIX}/lib/x86_64-linux-gnu/yade-double")
set(POLYELL_YADE_BUILD_PLUGIN_DIR "${_tree}/polyell" CACHE INTERNAL "")
file(MAKE_DIRECTORY "${POLYELL_YADE_BUILD_PLUGIN_DIR}")
file(GLOB _entries RELATIVE "${POLYELL_YADE_LIBDIR}" "${POLYELL_YADE_LIBDIR}/*")
foreach(e IN LISTS _entries)
  # An installed polyell plugin is not linked in: the build tree's own must be the only one.
  if(NOT e STREQUAL "polyell" AND NOT EXISTS "${_tree}/${e}")
    file(CREATE_LINK "${POLYELL_YADE_LIBDIR}/${e}" "${_tree}/${e}" SYMBOLIC)
  endif()
endforeach()

configure_file(polyell_yade.manifest.in "${POLYELL_YADE_BUILD_PLUGIN_DIR}/polyell_yade.manifest" @ONLY)

add_library(polyell_guard SHARED guard.cpp)
target_compile_features(polyell_guard PRIVATE cxx_std_17)
target_link_libraries(polyell_guard PRIVATE polyell_warnings ${CMAKE_DL_LIBS})

add_library(polyell_yade SHARED PolyEllipsoid.cpp PolyellMindlin.cpp PolyEllipsoidMC.cpp
            PolyEllipsoidDeposition.cpp)
target_link_libraries(polyell_yade PRIVATE polyell_core polyell_yade_flags)
set_target_properties(polyell_yade PROPERTIES PREFIX "")
set(_targets polyell_guard polyell_yade)

find_path(POLYELL_QT_DIR QtGui/qopengl.h PATHS /usr/include/x86_64-linux-gnu/qt5 NO_DEFAULT_PATH)
find_path(POLYELL_QGLVIEWER_DIR QGLViewer/qglviewer.h)
find_path(POLYELL_GLU_DIR GL/glu.h)
if(POLYELL_QT_DIR AND POLYELL_QGLVIEWER_DIR AND POLYELL_GLU_DIR)
  add_library(polyell_yade_gl SHARED Gl1_PolyEllipsoid.cpp)
  target_compile_definitions(polyell_yade_gl PRIVATE YADE_QT5)
  target_include_directories(polyell_yade_gl SYSTEM PRIVATE ${POLYELL_QT_DIR}
                             ${POLYELL_QT_DIR}/QtGui ${POLYELL_QT_DIR}/QtCore)
  target_link_libraries(polyell_yade_gl PRIVATE polyell_yade polyell_core polyell_yade_flags GL)
  set_target_properties(polyell_yade_gl PROPERTIES PREFIX "")
  list(APPEND _targets polyell_yade_gl)
  set(POLYELL_YADE_GL ON CACHE INTERNAL "")
else()
  message(STATUS "polyell: YADE display functor Gl1_PolyEllipsoid skipped: no Qt5/QGLViewer/GLU "
                 "headers (qtbase5-dev libqglviewer-dev-qt5 libglu1-mesa-dev)")
  set(POLYELL_YADE_GL OFF CACHE INTERNAL "")
endif()

set_target_properties(${_targets} PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${POLYELL_YADE_BUILD_PLUGIN_DIR}"
  BUILD_RPATH "$ORIGIN;${POLYELL_YADE_LIBDIR}"
  INSTALL_RPATH "$ORIGIN;${POLYELL_YADE_LIBDIR}")
install(TARGETS ${_targets} LIBRARY DESTINATION "${POLYELL_YADE_PLUGIN_DIR}")
install(FILES "${POLYELL_YADE_BUILD_PLUGIN_DIR}/polyell_yade.manifest"
        DESTINATION "${POLYELL_YADE_PLUGIN_DIR}")

message(STATUS "polyell: YADE plugin for yade ${_yade_version} (libyade build-id ${_build_id}), "
               "installed to ${POLYELL_YADE_PLUGIN_DIR}")
set(POLYELL_YADE_BUILT ON CACHE INTERNAL "")
