#pragma once
// Validators for the subcommands' options beyond CLI11's own.

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "simulation/optical_set.h"

namespace reflector {

// A path option or argument given as "" (a script's unset variable): "--out: is empty: name a
// directory". Outputs said "cannot create directory ''" or "an output path is empty", naming no
// option; inputs ": no such file", and an empty `simulate --reflector` or `experiment unseen
// --problem` fell back to the default silently (helper-75). `what` is what to name: "a
// directory", "a file (.obj, .ply, .stl or .csv)". A path of blanks only (`--out ' '`, a
// script's variable holding a space) is a legal file name but no one's intent: refused alike.
inline CLI::Validator nonEmptyPath(std::string what) {
  return CLI::Validator(
      [what](std::string& text) -> std::string {
        if (text.empty()) return "is empty: name " + what;
        if (text.find_first_not_of(" \t\r\n\v\f") == std::string::npos) return "is only blanks: name " + what;
        return "";
      },
      "");
}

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

// A count option (rays, evaluations, a seed) in [low, high], written as digits or in the notation
// a budget is usually given in ("1e5", "2e8": whole numbers only); the text becomes its digits
// for CLI11's conversion. Use with transform(), not check(), so the digits are what is read.
// (CLI11 alone refused "--max-rays 2e8" as "not in range", and its help gave the default as 2e8.)
inline CLI::Validator wholeNumber(std::uint64_t low, std::uint64_t high) {
  const std::string range = "[" + std::to_string(low) + ", " + std::to_string(high) + "]";
  return CLI::Validator(
      [low, high, range](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        std::uint64_t value = 0;
        if (digits) {
          errno = 0;
          value = std::strtoull(text.c_str(), nullptr, 10);
          if (errno == ERANGE) return "must be a whole number in " + range + ", got " + text;
        } else {
          char* end = nullptr;
          const double number = std::strtod(text.c_str(), &end);
          // (Decimal only: strtod would read "0x10" as 16, " 5" as 5.)
          if (text.empty() || text.find_first_not_of("0123456789.eE+-") != std::string::npos ||
              end != text.c_str() + text.size())
            return "must be a whole number in " + range + ", got '" + text + "' (decimal digits, or 1e5-style)";
          if (!std::isfinite(number) || number != std::floor(number) || number < static_cast<double>(low) ||
              number > static_cast<double>(high))
            return "must be a whole number in " + range + ", got " + text;
          value = static_cast<std::uint64_t>(number);
        }
        if (value < low || value > high) return "must be a whole number in " + range + ", got " + text;
        text = std::to_string(value);
        return "";
      },
      "in " + range);
}

// "NXxNY" (e.g. 4x8), counts 1..4096; an InputError naming command and option otherwise.
inline LatticeSize parseLatticeOption(const std::string& text, const std::string& command,
                                      const std::string& option = "--lattice") {
  const std::size_t x = text.find_first_of("xX");
  auto count = [&](const std::string& part) {
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (part.empty() || used != part.size() || value < 1 || value > 4096) {
      throw errorAtKey(command, option, "expected NXxNY with counts 1..4096 (e.g. 4x8), got '" + text + "'");
    }
    return value;
  };
  if (x == std::string::npos) count("");
  return {count(text.substr(0, x)), count(text.substr(x + 1))};
}

}  // namespace reflector
