# SPDX-License-Identifier: MIT
# One static library; each concern folder adds its own sources (explicit lists, no globbing).
add_library(polyell_core STATIC)
target_include_directories(polyell_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(polyell_core PUBLIC cxx_std_17)
target_link_libraries(polyell_core PRIVATE polyell_warnings PUBLIC polyell_options)
# The library is compiled as PIC (it is linked into the Python module), where GCC by default
# lets every global function be interposed and so never inlines one, even within its own file
# (the contact law's sub-models, DemScene::release). Nothing interposes them; Clang's default.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(polyell_core PRIVATE -fno-semantic-interposition)
endif()
if(POLYELL_OPENMP)
  target_link_libraries(polyell_core PUBLIC OpenMP::OpenMP_CXX)
endif()

add_subdirectory(shape)
add_subdirectory(contact)
add_subdirectory(dem)
add_subdirectory(mc)
add_subdirectory(metrics)

# The YADE plugin (its own libraries, on top of polyell_core): see yade/CMakeLists.txt.
if(POLYELL_YADE)
  add_subdirectory(yade)
else()
  set(POLYELL_YADE_BUILT OFF CACHE INTERNAL "")
endif()
