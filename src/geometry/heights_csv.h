#pragma once
// Lattice heights as CSV, the form to inspect or edit heights in a spreadsheet.
//
// Layout (mm):
//   # reflector heights nx=2 ny=4 xmin=-100 xmax=100 ymin=-50 ymax=50
//   # row l = lattice y index (first row = smallest y), column k = x index; '-' = fixed point
//   # point (k, l) at the centre of its cell: x = xmin + (k + 0.5) (xmax - xmin) / nx, ...
//   30,30
//   30,30
//   30,30
//   30,30
// The first line is required (it says where the lattice is); further '#' lines are comments.
// Then ny rows of nx comma-separated values, row l holding y_l = ymin + (l + 0.5)·D/ny and
// column k holding x_k = xmin + (k + 0.5)·W/nx. A '-' (or an empty field) marks a point that
// is not free — outside the border or snapped onto it — whose height is 0 by definition.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/lattice.h"

namespace reflector {

struct HeightsGrid {
  int nx = 0, ny = 0;
  Bounds2 bounds;
  std::vector<double> heights;   // nx·ny, row-major (index l·nx + k), mm
  std::vector<bool> present;     // false where the file has '-'
  std::vector<int> rowLines;     // the file line of each row (ny)
};

// Writes the lattice heights (fixed points as '-'), atomically.
void writeHeightsCsv(const std::filesystem::path& path, const Lattice& lattice, const std::vector<double>& heights);
std::string heightsCsvText(const Lattice& lattice, const std::vector<double>& heights);

// Reads a heights CSV; throws InputError naming the file and line for anything malformed.
HeightsGrid readHeightsCsv(const std::filesystem::path& path);
HeightsGrid parseHeightsCsv(const std::string& text, const std::string& source);

// Heights of the grid on a lattice (mm, pointCount() values, fixed points 0). When the grid
// has the lattice's nx, ny and bounds, the values are copied; otherwise they are resampled
// bilinearly between the grid's points ('-' counting as 0, the border's height), positions
// beyond the outermost grid points taking the nearest row or column.
std::vector<double> heightsOnLattice(const HeightsGrid& grid, const Lattice& lattice);

// A warning when the grid's header bounds are not the lattice's (the border's bounding box,
// to 1e-6 of its size): its heights are then resampled onto the border's lattice. source names
// the file. Nothing when they agree.
std::optional<std::string> boundsMismatchWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source);

// A warning when the grid is the lattice's (its nx, ny and bounds) and holds '-' at free points
// of it — points inside the border, which then get height 0: a pit (a hand edit's mistake, or
// a file of another border on the same bounds). Names the first one's line and value.
std::optional<std::string> dashAtFreePointWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source);

// A file on the border's bounds but finer than the lattice it is read onto on either axis: its
// heights resampled, the finer detail lost (a design's 4 x 8 heights.csv given back as the start
// of its 2 x 4 problem measured 573 where the design had 0.0044, without a word). nullopt when
// the lattices are the same or the file is coarser (interpolated onto a finer lattice), or when
// the bounds differ (boundsMismatchWarning says that).
std::optional<std::string> finerLatticeWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source);

}  // namespace reflector
