#pragma once
/// @file Error types shared by every module.
///
/// HOUSE_STYLE (Errors): bad input throws InputError whose message names the file, line/key,
/// the offending value and what would be valid; expected outcomes (a miss, an item out of
/// view, "object not found") are values, never exceptions.

#include <stdexcept>
#include <string>

namespace preflight {

/// Bad user input: a scenario, model, catalog, calibration file or CLI argument. what() is one
/// line a user can act on. The CLI prints it and exits with code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A failure of the environment or a third-party library (cannot write a file, Embree or
/// OSMesa error). The CLI prints it and exits with code 3.
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Joins valid choices for an error message: {"a","b"} -> "a, b".
std::string JoinChoices(const std::initializer_list<std::string>& choices);

}  // namespace preflight
