# SPDX-License-Identifier: MIT
# Sources of pkg/dem (add each .cpp here).
target_sources(polyell_core PRIVATE
  material.cpp
  contact_law.cpp
  container.cpp
  body_store.cpp
  contact_store.cpp
  scene.cpp
  scene_forces.cpp
  scene_state.cpp
  placement.cpp
)
