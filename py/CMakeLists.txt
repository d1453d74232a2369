# SPDX-License-Identifier: MIT
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Debian interpreter (the one YADE embeds)")
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core
  src/module.cpp
  src/convert.cpp
  src/bind_core.cpp
  src/bind_dem.cpp
  src/bind_mc.cpp
  src/bind_metrics.cpp
  src/bind_options.cpp
)
target_link_libraries(_core PRIVATE polyell_core polyell_warnings)

# With the default prefix /usr/local this is on the sys.path of /usr/bin/python3 and yade.
set(POLYELL_PYTHON_INSTALL_DIR "lib/python3.11/dist-packages" CACHE STRING
    "Install folder (relative to CMAKE_INSTALL_PREFIX) of the polyell package")

# The package is assembled in the build tree too, so tests run without installing.
set(POLYELL_PY_BUILD_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${POLYELL_PY_BUILD_DIR}/polyell)
set(POLYELL_PY_SOURCES
  polyell/__init__.py
  polyell/assembly.py
  polyell/metrics.py
  polyell/parameters.py
  polyell/plots.py
  polyell/io.py
  polyell/vtkfiles.py
  polyell/report.py
  polyell/runs.py
  polyell/study.py
  polyell/yade.py
  polyell/yade_bridge/__init__.py
  polyell/yade_bridge/bodies.py
  polyell/yade_bridge/cli.py
  polyell/yade_bridge/deposition.py
  polyell/yade_bridge/distributed.py
  polyell/yade_bridge/frames.py
  polyell/yade_bridge/native.py
  polyell/yade_bridge/plugin.py
  polyell/yade_bridge/relaxation.py
)
foreach(src IN LISTS POLYELL_PY_SOURCES)
  configure_file(${src} ${POLYELL_PY_BUILD_DIR}/${src} COPYONLY)
endforeach()

install(TARGETS _core LIBRARY DESTINATION ${POLYELL_PYTHON_INSTALL_DIR}/polyell)
install(DIRECTORY polyell DESTINATION ${POLYELL_PYTHON_INSTALL_DIR}
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
