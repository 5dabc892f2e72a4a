#include "geometry/profile_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_scanner.h"

namespace reflector {

namespace {

constexpr const char* kHeader = "# reflector profile";

std::string formatValue(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

// To the nanometre (1e-6 mm), trailing zeros dropped: what a shop reads, far below any tolerance
// it holds, and free of the knots' fit's 1e-8 mm residue (40.000000000437 for a knot at the case).
std::string formatMm(double value) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.6f", value);
  std::string text(buffer);
  while (text.back() == '0') text.pop_back();
  if (text.back() == '.') text.pop_back();
  if (text == "-0") text = "0";
  return text;
}

}  // namespace

bool isProfileCsvText(const std::string& text) { return text.rfind(kHeader, 0) == 0; }

ProfileTable profileOfDesign(const ParameterMap& map, const Lattice& lattice, const std::vector<double>& heights) {
  if (map.kind() != SymmetryKind::Rotational) throw std::invalid_argument("profileOfDesign: the map is not rotational");
  ProfileTable profile;
  profile.axis = map.axis();
  profile.nx = lattice.nx();
  profile.ny = lattice.ny();
  std::vector<double> knots = map.parametersFromHeights(heights);
  const std::vector<double>& radii = map.knotRadii();
  if (knots.empty()) return profile;
  // Within the heights' own range (the fit's residue overshoots a knot clamped at the case).
  double lowest = 1e300, highest = -1e300;
  for (std::size_t i : lattice.freeIndices()) {
    lowest = std::min(lowest, heights[i]);
    highest = std::max(highest, heights[i]);
  }
  for (double& knot : knots) knot = std::clamp(knot, lowest, highest);
  if (radii.front() > 0.0) {
    profile.radiusMm.push_back(0.0);
    profile.heightMm.push_back(knots.front());
  }
  for (std::size_t k = 0; k < knots.size(); ++k) {
    profile.radiusMm.push_back(radii[k]);
    profile.heightMm.push_back(knots[k]);
  }
  // A border all one distance from the axis: the rim, where the mesh meets z = 0.
  double nearest = 1e300, farthest = 0.0;
  for (Vec2 p : lattice.border().points()) {
    const double r = glm::length(p - map.axis());
    nearest = std::min(nearest, r);
    farthest = std::max(farthest, r);
  }
  if (farthest - nearest <= 1e-6 * farthest && farthest > profile.radiusMm.back()) {
    profile.radiusMm.push_back(farthest);
    profile.heightMm.push_back(0.0);
  }
  return profile;
}

std::string profileCsvText(const ProfileTable& profile) {
  std::ostringstream out;
  out << kHeader << " axis_x=" << formatMm(profile.axis.x) << " axis_y=" << formatMm(profile.axis.y)
      << " nx=" << profile.nx << " ny=" << profile.ny << "\n";
  out << "# The rotational reflector's height (mm) against the distance from its axis (mm, the lamp's x, y),\n"
         "# linear between rows. reflector.obj is this profile read at the points of the nx x ny lattice,\n"
         "# flat triangles between them; a part turned to the profile is the smooth surface through the same\n"
         "# points (`reflector simulate PROBLEM --reflector profile.csv --lattice 256x256` comes closer to it).\n";
  out << "radius_mm,height_mm\n";
  for (std::size_t k = 0; k < profile.radiusMm.size(); ++k) {
    out << formatMm(profile.radiusMm[k]) << "," << formatMm(profile.heightMm[k]) << "\n";
  }
  return out.str();
}

void writeProfileCsv(const std::filesystem::path& path, const ProfileTable& profile) {
  writeFileAtomic(path, profileCsvText(profile));
}

ProfileTable parseProfileCsv(const std::string& text, const std::string& source) {
  if (looksBinary(text)) throw errorInFile(source, "is binary, not a profile CSV");
  std::vector<std::string_view> lines = splitLines(text);
  if (lines.empty() || !isProfileCsvText(text)) {
    throw errorAtLine(source, 1, "expected '# reflector profile axis_x=.. axis_y=.. nx=N ny=N'");
  }
  ProfileTable profile;
  // The header: the axis and the lattice.
  const std::string header(trim(lines[0]));
  const std::vector<double> values =
      parseHeaderNumbers(std::string_view(header).substr(std::string_view(kHeader).size()), {"axis_x", "axis_y", "nx", "ny"}, source);
  for (std::size_t n = 2; n < 4; ++n) {
    if (values[n] < 1 || values[n] > 4096 || values[n] != std::floor(values[n])) {
      throw errorAtLine(source, 1, "nx and ny must be whole numbers in [1, 4096]");
    }
  }
  profile.axis = Vec2(values[0], values[1]);
  profile.nx = static_cast<int>(values[2]);
  profile.ny = static_cast<int>(values[3]);

  // The rows: radius, height.
  bool columnsSeen = false;
  for (std::size_t n = 1; n < lines.size(); ++n) {
    const std::string_view line = trim(lines[n]);
    const int lineNumber = static_cast<int>(n) + 1;
    if (line.empty() || line.front() == '#') continue;
    if (!columnsSeen && profile.radiusMm.empty() && line == "radius_mm,height_mm") {
      columnsSeen = true;
      continue;
    }
    const std::size_t comma = line.find(',');
    if (comma == std::string_view::npos || line.find(',', comma + 1) != std::string_view::npos) {
      throw errorAtLine(source, lineNumber, "expected two values, radius_mm,height_mm");
    }
    auto radius = parseFiniteDouble(trim(line.substr(0, comma)));
    auto height = parseFiniteDouble(trim(line.substr(comma + 1)));
    if (!radius || !height) throw errorAtLine(source, lineNumber, "radius and height must be finite numbers (mm)");
    if (*radius < 0.0) throw errorAtLine(source, lineNumber, "radius " + formatValue(*radius) + " mm is negative");
    if (!profile.radiusMm.empty() && !(*radius > profile.radiusMm.back())) {
      throw errorAtLine(source, lineNumber, "radius " + formatValue(*radius) + " mm does not ascend (the row before: " +
                                                formatValue(profile.radiusMm.back()) + " mm)");
    }
    if (std::abs(*height) > 1e4) throw errorAtLine(source, lineNumber, "height " + formatValue(*height) + " mm lies beyond 10000 mm");
    profile.radiusMm.push_back(*radius);
    profile.heightMm.push_back(*height);
    profile.lines.push_back(lineNumber);
  }
  if (profile.radiusMm.empty()) throw errorInFile(source, "has no radius,height rows");
  return profile;
}

ProfileTable readProfileCsv(const std::filesystem::path& path) { return parseProfileCsv(readFile(path), path.string()); }

double profileHeight(const ProfileTable& profile, double radiusMm) {
  const std::vector<double>& r = profile.radiusMm;
  if (r.empty()) return 0.0;
  if (radiusMm <= r.front()) return profile.heightMm.front();
  if (radiusMm >= r.back()) return profile.heightMm.back();
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(r.begin(), r.end(), radiusMm) - r.begin()) - 1;
  const double t = (radiusMm - r[k]) / (r[k + 1] - r[k]);
  return (1.0 - t) * profile.heightMm[k] + t * profile.heightMm[k + 1];
}

std::vector<double> heightsOnLattice(const ProfileTable& profile, const Lattice& lattice) {
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) heights[i] = profileHeight(profile, glm::length(lattice.point(i) - profile.axis));
  return heights;
}

}  // namespace reflector
