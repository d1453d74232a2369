# SPDX-License-Identifier: MIT
# C++ tests of pkg/dem.
polyell_cpp_test(test_dem
  cpp/dem/test_contact_law.cpp
  cpp/dem/test_dynamics.cpp
  cpp/dem/test_deposition.cpp
  cpp/dem/test_guards.cpp
  cpp/dem/test_rolling.cpp
  cpp/dem/test_body_order.cpp
)
