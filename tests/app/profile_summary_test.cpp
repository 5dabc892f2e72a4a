#include "app/profile_summary.h"

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "test_support.h"

using namespace reflector;
using namespace reflector::test;

namespace {

ProfileTable table(std::vector<double> radii, std::vector<double> heights) {
  ProfileTable profile;
  profile.nx = profile.ny = 16;
  profile.radiusMm = std::move(radii);
  profile.heightMm = std::move(heights);
  return profile;
}

}  // namespace

TEST_CASE("a profile that falls to the rim is spinnable; its steepest segment is named") {
  // 0 → 10 mm level, 10 → 20 mm down 10 mm (45°), 20 → 30 mm down 30 mm (71.57°).
  const auto summary = profileSummaryJson("p.csv", table({0, 10, 20, 30}, {40, 40, 30, 0}), 35.0);
  CHECK(summary["monotone"]["falls_to_the_rim"].get<bool>());
  CHECK(summary["monotone"]["rising_segments"].get<std::size_t>() == 0);
  CHECK(summary["slope"]["max_deg"].get<double>() == doctest::Approx(std::atan(3.0) * 180.0 / M_PI));
  CHECK(summary["slope"]["between_mm"][0].get<double>() == 20.0);
  CHECK(summary["height_mm"]["at_axis"].get<double>() == 40.0);
  CHECK(summary["constraints"]["rows_above_case"].get<std::size_t>() == 2);
  CHECK(summary["constraints"]["rows_below_zero"].get<std::size_t>() == 0);
  const std::string text = profileSummaryText(summary);
  INFO(text);
  CHECK(text.find("monotone:    yes") != std::string::npos);
  CHECK(text.find("slope:       up to 71.6 deg (between r = 20 and 30 mm)") != std::string::npos);
  CHECK(text.find("2 above the case (35 mm)") != std::string::npos);
}

TEST_CASE("a drop to the rim row does not hide the profile's own steepest segment") {
  // A design standing 10 mm high 0.06 mm inside its rim: the drop is 89.7°, the profile 45°.
  const auto summary = profileSummaryJson("p.csv", table({0, 10, 20, 79.94, 80}, {60, 60, 50, 10, 0}));
  CHECK(summary["slope"]["max_deg"].get<double>() > 89.0);
  REQUIRE(summary["slope"].contains("before_last_row"));
  CHECK(summary["slope"]["before_last_row"]["max_deg"].get<double>() == doctest::Approx(45.0));
  CHECK(summary["slope"]["before_last_row"]["between_mm"][0].get<double>() == 10.0);
  CHECK(profileSummaryText(summary).find("; before the last row up to 45 deg (between r = 10 and 20 mm)") != std::string::npos);
  // When the steepest is elsewhere, nothing more.
  CHECK_FALSE(profileSummaryJson("p.csv", table({0, 10, 20, 30}, {40, 10, 5, 0}))["slope"].contains("before_last_row"));
}

TEST_CASE("a saw-tooth profile is not spinnable: the first rise outward is named") {
  const auto summary = profileSummaryJson("p.csv", table({0, 2.5, 5, 7.5, 10}, {40, 35, 38, 33, 0}));
  CHECK_FALSE(summary["monotone"]["falls_to_the_rim"].get<bool>());
  CHECK(summary["monotone"]["rising_segments"].get<std::size_t>() == 1);
  CHECK(summary["monotone"]["first_rise_between_mm"][0].get<double>() == 2.5);
  CHECK_FALSE(summary["constraints"].contains("rows_above_case"));
  const std::string text = profileSummaryText(summary);
  CHECK(text.find("no: the height rises outward in 1 of 4 segments, first between r = 2.5 and 5 mm") != std::string::npos);
  // A rise within the files' nanometre is level.
  CHECK(profileSummaryJson("p.csv", table({0, 1, 2}, {40, 40.0000005, 0}))["monotone"]["falls_to_the_rim"].get<bool>());
}

TEST_CASE("reflector info reads a profile CSV; a malformed one gets its line and exit 2") {
  auto dir = freshTempDir("info-profile");
  std::ofstream(dir / "p.csv") << "# reflector profile axis_x=0 axis_y=0 nx=16 ny=16\nradius_mm,height_mm\n0,40\n10,30\n30,0\n";
  CommandResult info = runReflector("info " + quoted(dir / "p.csv") + " --case-height 35");
  INFO(info.output);
  CHECK(info.exitCode == 0);
  CHECK(info.output.find("profile:     3 rows, axis (0, 0) mm, made on a 16 x 16 lattice") != std::string::npos);
  CHECK(info.output.find("1 above the case (35 mm)") != std::string::npos);
  CommandResult json = runReflector("info " + quoted(dir / "p.csv") + " --json");
  CHECK(json.exitCode == 0);
  CHECK(json.output.find("\"falls_to_the_rim\": true") != std::string::npos);
  std::ofstream(dir / "bad.csv") << "# reflector profile axis_x=0 axis_y=0 nx=16 ny=16\n0,40\n10,30\n5,0\n";
  CommandResult bad = runReflector("info " + quoted(dir / "bad.csv"));
  CHECK(bad.exitCode == 2);
  CHECK(bad.output.find("bad.csv:4: radius 5 mm does not ascend") != std::string::npos);
  std::filesystem::remove_all(dir);
}
