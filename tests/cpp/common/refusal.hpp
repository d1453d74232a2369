// SPDX-License-Identifier: MIT
// The message of a refused call, for the tests that bad input is refused and named.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace polyell::test {

/// what() of the std::invalid_argument that f throws, or "(accepted)" when it throws none.
inline std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace polyell::test
