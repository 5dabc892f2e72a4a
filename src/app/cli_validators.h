#pragma once
// Validators for the subcommands' options beyond CLI11's own.

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace reflector {

// CLI::Range for a floating-point option that also refuses NaN and infinities: every comparison
// with NaN is false, so CLI11's Range lets "nan" through (a --max-seconds nan ran unbounded).
inline CLI::Validator finiteRange(double low, double high) {
  const CLI::Range range(low, high);
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is no number";
        if (!std::isfinite(value)) return "must be a finite number, got " + text;
        return range(text);
      },
      range.get_description());
}

}  // namespace reflector
