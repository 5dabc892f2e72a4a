#pragma once
// A rotational reflector's profile as CSV: the radius–height table a spinning or turning shop
// works from (a rotational design's heights.csv holds the same surface as 64 × 64 numbers).
//
// Layout (mm):
//   # reflector profile axis_x=0 axis_y=0 nx=64 ny=64
//   # ... comments ...
//   radius_mm,height_mm
//   0,47.25
//   1.2165,47.25
//   ...
//   77.9,0
// The first line is required: the axis (the lamp's x, y) and the lattice the design was made on.
// Further '#' lines are comments; the column header line is optional. Then one radius and one
// height per line, radii strictly ascending from 0 or more. The height between two rows is linear
// in the radius, before the first row the first height, beyond the last the last.
//
// Written by `design` under rotational symmetry, to the nanometre (1e-6 mm): the profile's knots
// (ParameterMap) when the design's heights follow them, else the height at every distinct radius
// of the lattice's free points (the paper's wrapper interpolates between its vertices, and the
// slope limit lowers single radii); a row at radius 0 with the first row's height (the lattice
// has no point on the axis: the mesh is flat inside its innermost ring); and, for a circular
// border about the axis, a last row at its radius with height 0, where the mesh meets it
// (another border meets the plane at other radii in other directions: no rim row). A design
// standing above 0 at its outermost points has a near-vertical last segment to the rim, as its
// mesh has from those points to the border.
// The mesh (reflector.obj) is this profile read at the lattice's points with flat
// triangles between; a part turned to the profile is the smooth surface through the same points.
// `simulate --reflector profile.csv` reads it back onto the header's lattice (the design's mesh
// to rounding) or onto a finer one (--lattice), which comes closer to the turned part.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/lattice.h"
#include "geometry/symmetry_map.h"

namespace reflector {

struct ProfileTable {
  Vec2 axis{0.0};
  int nx = 0, ny = 0;            // the lattice the profile was made on
  std::vector<double> radiusMm;  // ascending
  std::vector<double> heightMm;
  std::vector<int> lines;  // the file line of each row
  bool rim = false;                     // written: the last row is a circular border's rim at z = 0
  std::optional<double> lampHeightMm;   // written as a comment when set (not read back)
};

// Whether text starts with the profile header (as a heights CSV starts with its own).
bool isProfileCsvText(const std::string& text);

// The profile of a rotational map's design (heights on map's lattice, its knots read from them).
// Throws std::invalid_argument when the map is not rotational.
ProfileTable profileOfDesign(const ParameterMap& map, const Lattice& lattice, const std::vector<double>& heights);
std::string profileCsvText(const ProfileTable& profile);
// Atomically.
void writeProfileCsv(const std::filesystem::path& path, const ProfileTable& profile);

// Reads a profile CSV; throws InputError naming the file and line for anything malformed (a
// missing header field, a row without two numbers, radii negative or not ascending, no rows).
ProfileTable parseProfileCsv(const std::string& text, const std::string& source);
ProfileTable readProfileCsv(const std::filesystem::path& path);

// The profile's height at a radius (linear between rows, the end rows' heights beyond them).
double profileHeight(const ProfileTable& profile, double radiusMm);
// Its heights on a lattice's free points (fixed points 0), each at its distance from the axis.
std::vector<double> heightsOnLattice(const ProfileTable& profile, const Lattice& lattice);

}  // namespace reflector
