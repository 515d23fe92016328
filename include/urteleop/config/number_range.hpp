#pragma once
// The allowed range of a numeric setting, as one value that every reader of that setting (the
// YAML configuration and the command line) checks against, so they refuse the same values in
// the same words.

#include <charconv>
#include <string>
#include <string_view>

namespace urteleop::config {

struct NumberRange {
  double min{0.0};
  double max{0.0};
  std::string_view unit{};  // "Hz", "s"; empty for a plain number

  /// False for NaN, as for anything outside [min, max].
  constexpr bool contains(double value) const noexcept { return value >= min && value <= max; }

  /// "must be between 1 and 1000 Hz".
  std::string requirement() const {
    std::string text = "must be between " + shortest(min) + " and " + shortest(max);
    if (!unit.empty()) text += " " + std::string(unit);
    return text;
  }

 private:
  static std::string shortest(double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
  }
};

}  // namespace urteleop::config
