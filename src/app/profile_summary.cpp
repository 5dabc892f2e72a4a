#include "app/profile_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace reflector {

namespace {

std::string number(double value, const char* format = "%.6g") {
  char text[48];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

}  // namespace

nlohmann::ordered_json profileSummaryJson(const std::string& path, const ProfileTable& profile,
                                          std::optional<double> caseHeightMm) {
  nlohmann::ordered_json summary;
  summary["file"] = path;
  summary["format"] = "reflector profile";
  summary["rows"] = profile.radiusMm.size();
  summary["axis_mm"] = {profile.axis.x, profile.axis.y};
  summary["lattice"] = {profile.nx, profile.ny};
  const std::vector<double>& r = profile.radiusMm;
  const std::vector<double>& z = profile.heightMm;
  const auto [lowest, highest] = std::minmax_element(z.begin(), z.end());
  summary["radius_mm"] = {{"min", r.front()}, {"max", r.back()}};
  summary["height_mm"] = {{"min", *lowest}, {"max", *highest}, {"at_axis", z.front()}, {"at_rim", z.back()}};
  // The steepest segment, and the segments where the height rises outward.
  double steepest = 0.0;
  std::size_t steepestAt = 0, rising = 0, firstRise = 0;
  for (std::size_t k = 0; k + 1 < r.size(); ++k) {
    const double slope = std::atan2(std::abs(z[k + 1] - z[k]), r[k + 1] - r[k]) * 180.0 / M_PI;
    if (slope > steepest) {
      steepest = slope;
      steepestAt = k;
    }
    if (z[k + 1] > z[k] + kProfileLevelMm && rising++ == 0) firstRise = k;
  }
  nlohmann::ordered_json slope = {{"max_deg", steepest}};
  if (r.size() > 1) slope["between_mm"] = {r[steepestAt], r[steepestAt + 1]};
  // When the last segment is the steepest (a design's drop to its rim row), the profile's own
  // steepest before it too: the drop hid it.
  if (r.size() > 2 && steepestAt + 2 == r.size()) {
    double inner = 0.0;
    std::size_t innerAt = 0;
    for (std::size_t k = 0; k + 2 < r.size(); ++k) {
      const double angle = std::atan2(std::abs(z[k + 1] - z[k]), r[k + 1] - r[k]) * 180.0 / M_PI;
      if (angle > inner) {
        inner = angle;
        innerAt = k;
      }
    }
    slope["before_last_row"] = {{"max_deg", inner}, {"between_mm", {r[innerAt], r[innerAt + 1]}}};
  }
  summary["slope"] = slope;
  nlohmann::ordered_json monotone = {{"falls_to_the_rim", rising == 0}, {"rising_segments", rising},
                                     {"segments", r.empty() ? 0 : r.size() - 1}};
  if (rising > 0) monotone["first_rise_between_mm"] = {r[firstRise], r[firstRise + 1]};
  summary["monotone"] = monotone;
  std::size_t below = 0, above = 0;
  for (double height : z) {
    below += height < -kProfileLevelMm;
    if (caseHeightMm) above += height > *caseHeightMm + kProfileLevelMm;
  }
  nlohmann::ordered_json constraints = {{"rows_below_zero", below}};
  if (caseHeightMm) {
    constraints["case_height_mm"] = *caseHeightMm;
    constraints["rows_above_case"] = above;
  }
  summary["constraints"] = constraints;
  return summary;
}

std::string profileSummaryText(const nlohmann::ordered_json& s) {
  std::string out;
  auto line = [&](const std::string& name, const std::string& value) {
    out += name + std::string(name.size() < 13 ? 13 - name.size() : 1, ' ') + value + "\n";
  };
  line("file:", s["file"].get<std::string>());
  const std::size_t rows = s["rows"].get<std::size_t>();
  line("profile:", std::to_string(rows) + (rows == 1 ? " row" : " rows") + ", axis (" + number(s["axis_mm"][0].get<double>()) + ", " +
                       number(s["axis_mm"][1].get<double>()) + ") mm, made on a " + std::to_string(s["lattice"][0].get<int>()) +
                       " x " + std::to_string(s["lattice"][1].get<int>()) + " lattice");
  const auto& height = s["height_mm"];
  line("radius:", number(s["radius_mm"]["min"].get<double>()) + " .. " + number(s["radius_mm"]["max"].get<double>()) +
                      " mm (height " + number(height["at_rim"].get<double>()) + " mm at the last row)");
  line("height:", number(height["min"].get<double>()) + " .. " + number(height["max"].get<double>()) + " mm (" +
                      number(height["at_axis"].get<double>()) + " at the axis)");
  const auto& slope = s["slope"];
  std::string slopeText = "up to " + number(slope["max_deg"].get<double>(), "%.3g") + " deg";
  if (slope.contains("between_mm")) {
    slopeText += " (between r = " + number(slope["between_mm"][0].get<double>(), "%.4g") + " and " +
                 number(slope["between_mm"][1].get<double>(), "%.4g") + " mm)";
  }
  if (slope.contains("before_last_row")) {
    const auto& inner = slope["before_last_row"];
    slopeText += "; before the last row up to " + number(inner["max_deg"].get<double>(), "%.3g") + " deg (between r = " +
                 number(inner["between_mm"][0].get<double>(), "%.4g") + " and " +
                 number(inner["between_mm"][1].get<double>(), "%.4g") + " mm)";
  }
  line("slope:", slopeText);
  const auto& monotone = s["monotone"];
  if (monotone["falls_to_the_rim"].get<bool>()) {
    line("monotone:", "yes: the height never rises from the axis to the rim (a spun part comes off its mandrel)");
  } else {
    line("monotone:", "no: the height rises outward in " + std::to_string(monotone["rising_segments"].get<std::size_t>()) + " of " +
                          std::to_string(monotone["segments"].get<std::size_t>()) + " segments, first between r = " +
                          number(monotone["first_rise_between_mm"][0].get<double>(), "%.4g") + " and " +
                          number(monotone["first_rise_between_mm"][1].get<double>(), "%.4g") +
                          " mm (a spun part would not come off its mandrel: turn or mill it)");
  }
  const auto& constraints = s["constraints"];
  std::string constraintText = std::to_string(constraints["rows_below_zero"].get<std::size_t>()) + " rows below z = 0";
  if (constraints.contains("rows_above_case")) {
    constraintText += ", " + std::to_string(constraints["rows_above_case"].get<std::size_t>()) + " above the case (" +
                      number(constraints["case_height_mm"].get<double>()) + " mm)";
  }
  line("constraints:", constraintText);
  return out;
}

}  // namespace reflector
