#pragma once
// Reads a design checkpoint's values (checkpoint.json, written by Designer::checkpoint and by a
// two-stage run's stages, app/design_run.h), naming the key of one that is missing, of the wrong
// type or out of range ("FILE: key 'best.heights': ..."): a checkpoint is a file a user can edit
// or damage, and a negative count or step read as it stands would wrap or stall the run it
// resumes. Keys are dotted paths from the file's top ("corrections.rounds[0].evaluations"); the
// last part is the member read from the object given.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace reflector {

class CheckpointReader {
 public:
  explicit CheckpointReader(std::string source) : source_(std::move(source)) {}

  InputError error(const std::string& key, const std::string& what) const { return errorAtKey(source_, key, what); }
  // The value at key (a dotted path; its last part is the member of object).
  const nlohmann::json& at(const nlohmann::json& object, const std::string& key) const {
    const std::string member = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
    if (!object.is_object()) throw error(parentOf(key), "must be an object");
    auto found = object.find(member);
    if (found == object.end()) throw error(key, "is missing");
    return *found;
  }
  bool has(const nlohmann::json& object, const std::string& member) const { return object.is_object() && object.contains(member); }
  bool flag(const nlohmann::json& object, const std::string& key) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_boolean()) throw error(key, "must be true or false");
    return v.get<bool>();
  }
  std::string text(const nlohmann::json& object, const std::string& key) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_string()) throw error(key, "must be a string");
    return v.get<std::string>();
  }
  // A finite number at least min.
  double number(const nlohmann::json& object, const std::string& key, double min = -std::numeric_limits<double>::max()) const {
    return checkedNumber(at(object, key), key, min);
  }
  // A whole number in [min, max].
  long long integer(const nlohmann::json& object, const std::string& key, long long min, long long max) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_number_integer()) throw error(key, "must be a whole number");
    // (A parsed file holds every whole number >= 0 as unsigned: both bounds apply to it too.)
    const bool outside = v.is_number_unsigned()
                             ? (v.get<std::uint64_t>() > static_cast<std::uint64_t>(max) ||
                                (min > 0 && v.get<std::uint64_t>() < static_cast<std::uint64_t>(min)))
                             : (v.get<long long>() < min || v.get<long long>() > max);
    if (outside) {
      throw error(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    return v.get<long long>();
  }
  std::uint64_t count(const nlohmann::json& object, const std::string& key) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<long long>() >= 0)) throw error(key, "must be a whole number >= 0");
    return v.get<std::uint64_t>();
  }
  std::vector<double> numbers(const nlohmann::json& object, const std::string& key,
                              double min = -std::numeric_limits<double>::max()) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_array()) throw error(key, "must be an array of numbers");
    std::vector<double> values;
    values.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) values.push_back(checkedNumber(v[i], key + "[" + std::to_string(i) + "]", min));
    return values;
  }
  // The longest a checkpoint's durations may be (s): three years, longer than any run (a
  // hand-edited 1e12 s was read as it stood, and the resumed run said its time budget was spent
  // after 1000000000005.7 s).
  static constexpr double kMaxSeconds = 1e8;
  // A duration in seconds, in [0, kMaxSeconds].
  double seconds(const nlohmann::json& object, const std::string& key) const {
    const double value = number(object, key, 0.0);
    if (value > kMaxSeconds) {
      throw error(key, "must be at most " + formatNumber(kMaxSeconds) + " s (three years: no run takes longer), got " +
                           formatNumber(value));
    }
    return value;
  }
  // Lattice heights or height parameters (mm) in a case caseHeightMm high: numbers within a
  // case height of [0, caseHeightMm]. (Not within it exactly: the searches are held in the case
  // by the constraint penalty, 10^6 per mm² outside, which lets a design stray a fraction of a mm
  // past it, more at fluxes whose errors dwarf the penalty; 1e9 mm is no run's.)
  std::vector<double> heights(const nlohmann::json& object, const std::string& key, double caseHeightMm) const {
    std::vector<double> values = numbers(object, key);
    checkInCase(values, key, caseHeightMm);
    return values;
  }
  // The same check of values read otherwise (key[i] names the first outside).
  void checkInCase(const std::vector<double>& values, const std::string& key, double caseHeightMm) const {
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (values[i] < -caseHeightMm || values[i] > 2.0 * caseHeightMm) {
        throw error(key + "[" + std::to_string(i) + "]",
                    "is " + formatNumber(values[i]) + " mm, more than the case height outside the case [0, " +
                        formatNumber(caseHeightMm) + "] mm (no run's surface strays that far)");
      }
    }
  }
  std::vector<std::size_t> indices(const nlohmann::json& object, const std::string& key) const {
    const nlohmann::json& v = at(object, key);
    if (!v.is_array()) throw error(key, "must be an array of whole numbers");
    std::vector<std::size_t> values;
    values.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number_integer() || (!v[i].is_number_unsigned() && v[i].get<long long>() < 0)) {
        throw error(key + "[" + std::to_string(i) + "]", "must be a whole number >= 0");
      }
      values.push_back(v[i].get<std::size_t>());
    }
    return values;
  }

 private:
  static std::string parentOf(const std::string& key) {
    const std::size_t dot = key.rfind('.');
    return dot == std::string::npos ? std::string("(top level)") : key.substr(0, dot);
  }
  double checkedNumber(const nlohmann::json& v, const std::string& key, double min) const {
    if (!v.is_number()) throw error(key, "must be a number");
    const double value = v.get<double>();
    if (!std::isfinite(value)) throw error(key, "must be finite");
    if (value < min) throw error(key, "must be at least " + formatNumber(min));
    return value;
  }
  static std::string formatNumber(double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return text;
  }
  std::string source_;
};

}  // namespace reflector
