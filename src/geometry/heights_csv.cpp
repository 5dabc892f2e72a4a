#include "geometry/heights_csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_scanner.h"

namespace reflector {

namespace {

std::string formatValue(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

std::string heightsCsvText(const Lattice& lattice, const std::vector<double>& heights) {
  std::ostringstream out;
  const Bounds2& b = lattice.bounds();
  out << "# reflector heights nx=" << lattice.nx() << " ny=" << lattice.ny() << " xmin=" << formatValue(b.min.x)
      << " xmax=" << formatValue(b.max.x) << " ymin=" << formatValue(b.min.y) << " ymax=" << formatValue(b.max.y) << "\n";
  out << "# row l = lattice y index (first row = smallest y), column k = x index; '-' = fixed point (z = 0); mm\n";
  out << "# point (k, l) at the centre of its cell: x = xmin + (k + 0.5) (xmax - xmin) / nx, y = ymin + (l + 0.5) (ymax - ymin) / ny\n";
  for (int l = 0; l < lattice.ny(); ++l) {
    for (int k = 0; k < lattice.nx(); ++k) {
      std::size_t i = lattice.index(k, l);
      if (k > 0) out << ',';
      if (lattice.isFree(i)) out << formatValue(heights[i]);
      else out << '-';
    }
    out << "\n";
  }
  return out.str();
}

void writeHeightsCsv(const std::filesystem::path& path, const Lattice& lattice, const std::vector<double>& heights) {
  writeFileAtomic(path, heightsCsvText(lattice, heights));
}

HeightsGrid parseHeightsCsv(const std::string& file, const std::string& source) {
  if (looksBinary(file)) throw errorInFile(source, "is binary, not a heights CSV");
  // (A spreadsheet's UTF-8 export starts with a byte-order mark.)
  const std::string_view text = skipByteOrderMark(file);
  std::vector<std::string_view> lines = splitLines(text);
  if (lines.empty()) throw errorInFile(source, "is empty; expected a '# reflector heights nx=... ny=...' first line");
  HeightsGrid grid;
  // Step 1: the header with the lattice's size and bounds.
  std::string header(trim(lines[0]));
  const std::string prefix = "# reflector heights";
  if (header.rfind(prefix, 0) != 0) {
    throw errorAtLine(source, 1, "expected '# reflector heights nx=N ny=N xmin=.. xmax=.. ymin=.. ymax=..'");
  }
  const std::vector<double> values =
      parseHeaderNumbers(std::string_view(header).substr(prefix.size()), {"nx", "ny", "xmin", "xmax", "ymin", "ymax"}, source);
  if (values[0] < 1 || values[0] > 4096 || values[0] != std::floor(values[0]) || values[1] < 1 || values[1] > 4096 ||
      values[1] != std::floor(values[1])) {
    throw errorAtLine(source, 1, "nx and ny must be whole numbers in [1, 4096]");
  }
  grid.nx = static_cast<int>(values[0]);
  grid.ny = static_cast<int>(values[1]);
  grid.bounds = {{values[2], values[4]}, {values[3], values[5]}};
  if (!(grid.bounds.width() > 0) || !(grid.bounds.depth() > 0)) throw errorAtLine(source, 1, "needs xmin < xmax and ymin < ymax");

  // Step 2: ny rows of nx fields.
  grid.heights.assign(static_cast<std::size_t>(grid.nx) * static_cast<std::size_t>(grid.ny), 0.0);
  grid.present.assign(grid.heights.size(), false);
  int row = 0;
  for (std::size_t n = 1; n < lines.size(); ++n) {
    std::string_view line = trim(lines[n]);
    const int lineNumber = static_cast<int>(n) + 1;
    if (line.empty() || line.front() == '#') continue;
    if (row >= grid.ny) throw errorAtLine(source, lineNumber, "more than ny = " + std::to_string(grid.ny) + " rows");
    auto fields = splitFields(line);
    if (static_cast<int>(fields.size()) != grid.nx) {
      throw errorAtLine(source, lineNumber, "has " + std::to_string(fields.size()) + " values, expected nx = " + std::to_string(grid.nx));
    }
    grid.rowLines.push_back(lineNumber);
    for (int k = 0; k < grid.nx; ++k) {
      std::size_t i = static_cast<std::size_t>(row) * static_cast<std::size_t>(grid.nx) + static_cast<std::size_t>(k);
      if (fields[static_cast<std::size_t>(k)].empty() || fields[static_cast<std::size_t>(k)] == "-") continue;
      auto value = parseFiniteDouble(fields[static_cast<std::size_t>(k)]);
      if (!value) {
        throw errorAtLine(source, lineNumber, "value " + std::to_string(k + 1) + " " + quoteForMessage(fields[static_cast<std::size_t>(k)]) +
                                                  " is not a finite number or '-'");
      }
      grid.heights[i] = *value;
      grid.present[i] = true;
    }
    ++row;
  }
  if (row != grid.ny) throw errorInFile(source, "has " + std::to_string(row) + " rows, expected ny = " + std::to_string(grid.ny));
  return grid;
}

HeightsGrid readHeightsCsv(const std::filesystem::path& path) { return parseHeightsCsv(readFile(path), path.string()); }

namespace {

// Whether the grid is the lattice's own (its nx, ny and bounds): its values are then copied.
bool sameLattice(const HeightsGrid& grid, const Lattice& lattice) {
  const double tolerance = 1e-9 * std::max(lattice.bounds().width(), lattice.bounds().depth());
  return grid.nx == lattice.nx() && grid.ny == lattice.ny() &&
         std::abs(grid.bounds.min.x - lattice.bounds().min.x) <= tolerance &&
         std::abs(grid.bounds.max.x - lattice.bounds().max.x) <= tolerance &&
         std::abs(grid.bounds.min.y - lattice.bounds().min.y) <= tolerance &&
         std::abs(grid.bounds.max.y - lattice.bounds().max.y) <= tolerance;
}

}  // namespace

std::optional<std::string> dashAtFreePointWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source) {
  if (!sameLattice(grid, lattice)) return std::nullopt;
  std::size_t count = 0, first = 0;
  for (std::size_t i : lattice.freeIndices()) {
    const std::size_t g = static_cast<std::size_t>(lattice.row(i)) * static_cast<std::size_t>(grid.nx) +
                          static_cast<std::size_t>(lattice.column(i));
    if (grid.present[g]) continue;
    if (count++ == 0) first = i;
  }
  if (count == 0) return std::nullopt;
  const int row = lattice.row(first);
  const int line = static_cast<std::size_t>(row) < grid.rowLines.size() ? grid.rowLines[static_cast<std::size_t>(row)] : 0;
  return source + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": value " + std::to_string(lattice.column(first) + 1) +
         " has no height ('-' or empty) at a point inside the border" + (count > 1 ? " (and " + std::to_string(count - 1) + " more)" : std::string()) +
         ": height 0 there, a pit in the reflector";
}

std::vector<double> heightsOnLattice(const HeightsGrid& grid, const Lattice& lattice) {
  std::vector<double> heights(lattice.pointCount(), 0.0);
  const bool same = sameLattice(grid, lattice);
  auto value = [&](int k, int l) {
    std::size_t i = static_cast<std::size_t>(l) * static_cast<std::size_t>(grid.nx) + static_cast<std::size_t>(k);
    return grid.present[i] ? grid.heights[i] : 0.0;
  };
  const double cellWidth = grid.bounds.width() / grid.nx, cellDepth = grid.bounds.depth() / grid.ny;
  for (std::size_t i : lattice.freeIndices()) {
    if (same) {
      heights[i] = value(lattice.column(i), lattice.row(i));
      continue;
    }
    Vec2 p = lattice.point(i);
    // Continuous grid coordinates: u = k at x_k.
    double u = std::clamp((p.x - grid.bounds.min.x) / cellWidth - 0.5, 0.0, grid.nx - 1.0);
    double v = std::clamp((p.y - grid.bounds.min.y) / cellDepth - 0.5, 0.0, grid.ny - 1.0);
    int k0 = std::min(static_cast<int>(std::floor(u)), grid.nx - 1), l0 = std::min(static_cast<int>(std::floor(v)), grid.ny - 1);
    int k1 = std::min(k0 + 1, grid.nx - 1), l1 = std::min(l0 + 1, grid.ny - 1);
    double fu = u - k0, fv = v - l0;
    heights[i] = (1 - fu) * (1 - fv) * value(k0, l0) + fu * (1 - fv) * value(k1, l0) + (1 - fu) * fv * value(k0, l1) +
                 fu * fv * value(k1, l1);
  }
  return heights;
}

}  // namespace reflector

namespace reflector {

std::optional<std::string> finerLatticeWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source) {
  if (boundsMismatchWarning(grid, lattice, source)) return std::nullopt;
  if (grid.nx <= lattice.nx() && grid.ny <= lattice.ny()) return std::nullopt;
  const std::string file = std::to_string(grid.nx) + " x " + std::to_string(grid.ny);
  return source + ": its " + file + " lattice is finer than the " + std::to_string(lattice.nx()) + " x " +
         std::to_string(lattice.ny()) + " one it is read onto: resampled, the finer detail lost (to start from it as "
         "written, give the problem's grid nx " + std::to_string(grid.nx) + " and ny " + std::to_string(grid.ny) + ")";
}

std::optional<std::string> boundsMismatchWarning(const HeightsGrid& grid, const Lattice& lattice, const std::string& source) {
  const Bounds2& bounds = lattice.bounds();
  const double slack = 1e-6 * std::max(bounds.width(), bounds.depth());
  if (glm::length(grid.bounds.min - bounds.min) <= slack && glm::length(grid.bounds.max - bounds.max) <= slack) return std::nullopt;
  auto number = [](double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", value);
    return std::string(text);
  };
  return source + ": its header's bounds x " + number(grid.bounds.min.x) + ".." + number(grid.bounds.max.x) + ", y " +
         number(grid.bounds.min.y) + ".." + number(grid.bounds.max.y) + " are not the border's (x " + number(bounds.min.x) +
         ".." + number(bounds.max.x) + ", y " + number(bounds.min.y) + ".." + number(bounds.max.y) +
         "): resampled onto the border's lattice";
}

}  // namespace reflector
