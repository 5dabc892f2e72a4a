#include "geometry/profile_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_scanner.h"

namespace reflector {

namespace {

constexpr const char* kHeader = "# reflector profile";

std::string formatValue(double value) { return formatShortest(value); }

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

bool isProfileCsvText(const std::string& text) {
  // The header, then a space or the line's end ("# reflector profileaxis_x=0" is not it).
  const std::string_view body = skipByteOrderMark(text), header(kHeader);
  if (body.substr(0, header.size()) != header) return false;
  return body.size() == header.size() || body[header.size()] == ' ' || body[header.size()] == '\t' ||
         body[header.size()] == '\r' || body[header.size()] == '\n';
}

ProfileTable profileOfDesign(const ParameterMap& map, const Lattice& lattice, const std::vector<double>& heights) {
  if (map.kind() != SymmetryKind::Rotational) throw std::invalid_argument("profileOfDesign: the map is not rotational");
  ProfileTable profile;
  profile.axis = map.axis();
  profile.nx = lattice.nx();
  profile.ny = lattice.ny();
  // The design's heights by radius: one group of free points at each distance from the axis.
  std::vector<std::pair<double, double>> byRadius;
  for (std::size_t i : lattice.freeIndices()) byRadius.emplace_back(glm::length(lattice.point(i) - map.axis()), heights[i]);
  if (byRadius.empty()) return profile;
  std::sort(byRadius.begin(), byRadius.end());
  const double tolerance = 1e-9 * std::min(lattice.cellWidth(), lattice.cellDepth());
  std::vector<double> groupRadius, groupHeight;
  for (std::size_t a = 0; a < byRadius.size();) {
    std::size_t b = a;
    double sum = 0.0;
    while (b < byRadius.size() && byRadius[b].first - byRadius[a].first <= tolerance) sum += byRadius[b++].second;
    groupRadius.push_back(byRadius[a].first);
    groupHeight.push_back(sum / static_cast<double>(b - a));
    a = b;
  }
  const double lowest = *std::min_element(groupHeight.begin(), groupHeight.end());
  const double highest = *std::max_element(groupHeight.begin(), groupHeight.end());
  // The knots when the heights follow them (a design whose parameters are the knots): a short
  // table, linear between the knots as the optimizer's profile is. Otherwise (heights the paper's
  // wrapper interpolated between its vertices, or lowered by the slope limit) every radius.
  std::vector<double> knots = map.parametersFromHeights(heights);
  for (double& knot : knots) knot = std::clamp(knot, lowest, highest);  // (the fit's residue at a clamped knot)
  const std::vector<double>& radii = map.knotRadii();
  ProfileTable knotted;
  knotted.radiusMm = radii;
  knotted.heightMm = knots;
  bool followsKnots = radii.size() == knots.size() && !knots.empty();
  for (std::size_t g = 0; followsKnots && g < groupRadius.size(); ++g) {
    followsKnots = std::abs(profileHeight(knotted, groupRadius[g]) - groupHeight[g]) <= 1e-6;
  }
  const std::vector<double>& rowRadius = followsKnots ? radii : groupRadius;
  const std::vector<double>& rowHeight = followsKnots ? knots : groupHeight;
  if (rowRadius.front() > 0.0) {
    profile.radiusMm.push_back(0.0);
    profile.heightMm.push_back(rowHeight.front());
  }
  profile.radiusMm.insert(profile.radiusMm.end(), rowRadius.begin(), rowRadius.end());
  profile.heightMm.insert(profile.heightMm.end(), rowHeight.begin(), rowHeight.end());
  // A circle about the axis: its rim, where the mesh meets z = 0. (Another border meets the
  // plane at other radii in other directions: no rim row, the part is cut along the border.)
  double nearest = 1e300, farthest = 0.0;
  for (Vec2 p : lattice.border().points()) {
    const double r = glm::length(p - map.axis());
    nearest = std::min(nearest, r);
    farthest = std::max(farthest, r);
  }
  if (lattice.border().kind() == BorderKind::Circle && farthest - nearest <= 1e-6 * farthest && farthest > profile.radiusMm.back()) {
    profile.radiusMm.push_back(farthest);
    profile.heightMm.push_back(0.0);
    profile.rim = true;
  }
  return profile;
}

std::string profileCsvText(const ProfileTable& profile) {
  std::ostringstream out;
  out << kHeader << " axis_x=" << formatMm(profile.axis.x) << " axis_y=" << formatMm(profile.axis.y)
      << " nx=" << profile.nx << " ny=" << profile.ny << "\n";
  out << "# The rotational reflector's height above the border's plane z = 0 (mm) against the distance from\n"
         "# its axis (mm; the axis through the lamp's x, y), linear between rows.";
  if (profile.lampHeightMm) out << " The lamp's centre is " << formatMm(*profile.lampHeightMm) << " mm above the plane.";
  out << "\n# " << (profile.rim ? "The last row is the rim, where the part meets the plane." : "No rim row: the part meets the plane along the border.")
      << " reflector.obj is this profile read at the points\n"
         "# of the nx x ny lattice, flat triangles between them; a part turned to the profile is the smooth surface\n"
         "# through the same points (`reflector simulate PROBLEM --reflector profile.csv --lattice 128x128` comes closer).\n";
  out << "radius_mm,height_mm\n";
  for (std::size_t k = 0; k < profile.radiusMm.size(); ++k) {
    out << formatMm(profile.radiusMm[k]) << "," << formatMm(profile.heightMm[k]) << "\n";
  }
  return out.str();
}

void writeProfileCsv(const std::filesystem::path& path, const ProfileTable& profile) {
  writeFileAtomic(path, profileCsvText(profile));
}

ProfileTable parseProfileCsv(const std::string& file, const std::string& source) {
  if (looksBinary(file)) throw errorInFile(source, "is binary, not a profile CSV");
  const std::string_view text = skipByteOrderMark(file);
  std::vector<std::string_view> lines = splitLines(text);
  if (lines.empty() || !isProfileCsvText(file)) {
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
  for (std::size_t n = 0; n < 2; ++n) {
    if (std::abs(values[n]) > 1e4) throw errorAtLine(source, 1, std::string(n == 0 ? "axis_x" : "axis_y") + " lies beyond 10000 mm of 0");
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
    if (*radius > 1e4) throw errorAtLine(source, lineNumber, "radius " + formatValue(*radius) + " mm lies beyond 10000 mm");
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
