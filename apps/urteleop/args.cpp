#include "args.hpp"

#include <charconv>
#include <cmath>
#include <optional>
#include <system_error>

namespace urteleop::app {

namespace {
std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}
// The finite number `text` spells, or nullopt (NaN, inf, trailing text...).
std::optional<double> finite_number(const std::string& text) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// A CLI11 check: empty when `text` is a finite number that `accept` takes, else the message.
CLI::Validator number_check(const char* description, const char* requirement, bool (*accept)(double)) {
  return CLI::Validator(
      [requirement, accept](std::string& text) -> std::string {
        const std::optional<double> value = finite_number(text);
        if (!value) return "'" + text + "' is not a number";
        return accept(*value) ? std::string() : "must be " + std::string(requirement) + ", got " + text;
      },
      description);
}
}  // namespace

const CLI::Validator& non_negative_number() {
  static const CLI::Validator kCheck = number_check("NUMBER >= 0", "0 or more", [](double v) { return v >= 0.0; });
  return kCheck;
}

const CLI::Validator& positive_number() {
  static const CLI::Validator kCheck = number_check("NUMBER > 0", "more than 0", [](double v) { return v > 0.0; });
  return kCheck;
}

CLI::Validator number_in(const config::NumberRange& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        const std::optional<double> value = finite_number(text);
        if (!value) return "'" + text + "' is not a number";
        return range.contains(*value) ? std::string() : range.requirement() + ", got " + text;
      },
      "NUMBER");
}

std::vector<double> parse_number_list(std::string_view argument, std::string_view text) {
  std::vector<double> values;
  std::size_t index = 0;
  while (true) {
    const std::size_t comma = text.find(',');
    const std::string_view item = trim(text.substr(0, comma));
    const std::string where = std::string(argument) + ": item " + std::to_string(index + 1);
    if (item.empty()) throw UsageError(where + " is empty");
    double value = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), value);
    if (ec == std::errc::result_out_of_range) {
      throw UsageError(where + " '" + std::string(item) + "' is out of range");
    }
    if (ec != std::errc{} || end != item.data() + item.size()) {
      throw UsageError(where + " '" + std::string(item) + "' is not a number");
    }
    if (!std::isfinite(value)) {
      throw UsageError(where + " '" + std::string(item) + "' is not finite");
    }
    values.push_back(value);
    ++index;
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return values;
}

}  // namespace urteleop::app
