// `reflector simulate PROBLEM.json [--reflector R.obj|R.csv] [--shape start|target]
//   [--method trace|fast] [--rays N] [--seed S] [--threads T] [--grid CxG] --out OUT`:
// the far field of one reflector, with its flux balance, speed and (where the problem has a
// target) Error_2 with its bar.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "app/design_run.h"
#include "app/form_error.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/math.h"
#include "core/text_scanner.h"
#include "geometry/heights_csv.h"
#include "geometry/profile_csv.h"
#include "geometry/mesh_io.h"
#include "photometry/photometric_io.h"
#include "simulation/optical_set.h"
#include "trace/fast_method.h"

namespace reflector {

namespace {

struct SimulateOptions {
  std::string problem, reflector, shape = "start", method, grid, lattice, out;
  std::uint64_t rays = 0, seed = 0;
  bool raysSet = false, seedSet = false, shapeSet = false, json = false;
  int threads = 0;
  // --form-error-mm: copies of the reflector as made to a form error of σ (form_error.h).
  double formErrorMm = 0;
  std::uint64_t copies = 8;
  std::string formLattice;
  bool formSet = false, copiesSet = false;
};

// The reflector as heights on a lattice of the problem's border (a heights or profile CSV, or
// one of the problem's shapes): what a form error can be drawn on.
struct LatticeHeights {
  Lattice lattice;
  std::vector<double> heights;
};

// "36x37": 36 C angles over [0°, 360°), 37 γ angles over [0°, 180°].
CGammaMatrix parseGridOption(const std::string& text) {
  unsigned cCount = 0, gammaCount = 0;
  char separator = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%u%c%u%c", &cCount, &separator, &gammaCount, &extra) != 3 ||
      (separator != 'x' && separator != 'X') || cCount < 1 || cCount > 3600 || gammaCount < 2 || gammaCount > 1801) {
    throw errorAtKey("simulate", "--grid", "expected CxG with 1 <= C <= 3600 and 2 <= G <= 1801, e.g. 36x37; got '" + text + "'");
  }
  return makeGridMatrix(cCount, gammaCount, 0.0, 180.0);
}

std::string number(double value, const char* format = "%.6g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// With the fast method, a mesh whose triangles are long and thin: each of its sub-triangles is
// deposited as one square footprint about its centre's reflection, so a sliver's light lands
// in a few rings (a flat disc built as a fan of 256 triangles from its centre: row means 80 to
// 347 cd where the tracer and the closed form give 143 everywhere). Slender: the longest edge
// more than 10 × the height onto it; said when such triangles hold 5 % of the area or more.
std::optional<std::string> slenderTrianglesWarning(const TriangleMeshView& mesh, const std::string& description) {
  double slender = 0.0, total = 0.0, worst = 0.0;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Vec3 a = mesh.vertex(mesh.indices[t]), b = mesh.vertex(mesh.indices[t + 1]), c = mesh.vertex(mesh.indices[t + 2]);
    const double twiceArea = glm::length(glm::cross(b - a, c - a));
    if (!(twiceArea > 0.0)) continue;
    const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    const double ratio = longest * longest / twiceArea;  // the longest edge over the height onto it
    total += twiceArea;
    if (ratio > 10.0) slender += twiceArea;
    worst = std::max(worst, ratio);
  }
  if (!(total > 0.0) || slender < 0.05 * total) return std::nullopt;
  char text[320];
  std::snprintf(text, sizeof text,
                "%s: %.0f %% of its area is in slender triangles (longest edge over 10 x its height, up to %.0f x): the "
                "fast method deposits each of their pieces as one square footprint, so their light may ring; "
                "--method trace follows it exactly",
                description.c_str(), 100.0 * slender / total, worst);
  return std::string(text);
}

// A reflector of the user's with faces steeper than the problem's max_slope_deg, which the
// start and every design keep (the target shape need not: targetSteeperWarning); simulated as
// given (an 82° mesh against a 60° problem went without a word). What float32 vertices can
// make of a face's slope is not reported: each vertex is off by up to an ulp of its largest
// coordinate, which tilts a face by about that over its plan's altitude (a 45°-limited design's
// own reflector.obj read 45.00019° on a 1 mm² rim triangle, and its heights.csv, meshed in
// floats, alike); at least 1e-4°.
std::optional<std::string> steeperThanLimitWarning(const TriangleMeshView& mesh, double maxSlopeDeg,
                                                   const std::string& description) {
  if (!(maxSlopeDeg > 0.0)) return std::nullopt;
  double steepest = 0.0, steepArea = 0.0, total = 0.0;
  bool beyond = false;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Vec3 a = mesh.vertex(mesh.indices[t]), b = mesh.vertex(mesh.indices[t + 1]), c = mesh.vertex(mesh.indices[t + 2]);
    const Vec3 normal = glm::cross(b - a, c - a);
    const double twiceArea = glm::length(normal);
    if (!(twiceArea > 0.0)) continue;
    const double slope = degrees(std::acos(std::min(1.0, std::abs(static_cast<double>(normal.z)) / twiceArea)));
    total += twiceArea;
    steepest = std::max(steepest, slope);
    if (!(slope > maxSlopeDeg + 1e-4)) continue;
    // The float rounding's reach: δ (1 + tan) over the plan's altitudes (the barycentric
    // gradients' lengths, the plan's edges over twice its area), in degrees.
    double largest = 0.0;
    for (const Vec3& p : {a, b, c}) largest = std::max({largest, std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    const double ulp = largest * std::ldexp(1.0, -23);
    const double planTwice = std::abs(static_cast<double>(normal.z));
    auto plan = [](const Vec3& p, const Vec3& q) { return std::hypot(static_cast<double>(p.x - q.x), static_cast<double>(p.y - q.y)); };
    const double tangent = std::tan(radians(slope));
    const double cosine = std::cos(radians(slope));
    // (At most 1°; a wall with no plan at all is vertical whatever the rounding.)
    const double tolerance =
        planTwice > 0.0
            ? std::clamp(degrees(ulp * (1.0 + tangent) * (plan(a, b) + plan(b, c) + plan(c, a)) / planTwice * cosine * cosine), 1e-4, 1.0)
            : 1e-4;
    if (slope > maxSlopeDeg + tolerance) {
      beyond = true;
      steepArea += twiceArea;
    }
  }
  if (!beyond) return std::nullopt;
  char text[320];
  std::snprintf(text, sizeof text,
                "%s: faces up to %.3g deg (%.3g %% of its area) are steeper than the problem's max_slope_deg %g, which "
                "the start and every design keep: simulated as given",
                description.c_str(), steepest, 100.0 * steepArea / total, maxSlopeDeg);
  return std::string(text);
}

// A user's mesh as its heights CSV would be: a vertex beyond 10000 mm is refused (at 1e30 mm the
// tracer's floats missed the surface, "absorbed 0", and the lamp read as not under it), one
// outside the case [0, case height] in z is warned of, and so is a mesh with no area (helper-72:
// a 10 km spike and a zero-area mesh were simulated without a word).
void checkMeshInCase(const TriangleMesh& mesh, const Problem& problem, const std::string& source,
                     std::vector<std::string>& warnings) {
  std::size_t below = 0, above = 0, lowest = 0, highest = 0;
  for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
    const Vec3 p = mesh.position(v);
    if (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) > 1e4) {
      throw errorInFile(source, "vertex " + std::to_string(v + 1) + " at (" + number(p.x) + ", " + number(p.y) + ", " +
                                    number(p.z) + ") mm lies beyond 10000 mm");
    }
    // (1e-4 mm: a float mesh's rounding, ~4e-6 mm at 60 mm, as the symmetry note's.)
    if (p.z < -1e-4) {
      if (below++ == 0 || p.z < mesh.position(lowest).z) lowest = v;
    } else if (p.z > problem.caseHeightMm + 1e-4) {
      if (above++ == 0 || p.z > mesh.position(highest).z) highest = v;
    }
  }
  if (below + above > 0) {
    auto worst = [&](std::size_t count, const std::string& side, const char* which, std::size_t v) {
      const Vec3 p = mesh.position(v);
      return std::to_string(count) + " " + side + ", the " + which + " at z = " + number(p.z) + " mm (vertex " +
             std::to_string(v + 1) + ")";
    };
    std::string sides;
    if (below > 0) sides = worst(below, "below 0", "lowest", lowest);
    if (above > 0) sides += (sides.empty() ? "" : "; ") + worst(above, "above " + number(problem.caseHeightMm), "highest", highest);
    warnings.push_back(source + ": " + std::to_string(below + above) + (below + above == 1 ? " vertex lies" : " vertices lie") +
                       " outside the case [0, " + number(problem.caseHeightMm) + "] mm in z (" + sides + "): simulated as given");
  }
  if (!(mesh.area() > 0.0)) warnings.push_back(source + ": its triangles have no area: the reflector reflects nothing");
}

// The reflector to simulate: a user's mesh or heights CSV, else the problem's start or target shape.
TriangleMeshView reflectorMesh(const Problem& problem, const SimulateOptions& options, std::string& description,
                               std::vector<std::string>& warnings, std::optional<LatticeHeights>& onLattice) {
  if (!options.lattice.empty() && options.reflector.empty()) {
    throw errorAtKey("simulate", "--lattice", "applies to a profile .csv given as --reflector; the problem's shapes are built at "
                                              "its grid (the start) or max grid (the target)");
  }
  if (!options.reflector.empty()) {
    std::filesystem::path path(options.reflector);
    if (!options.lattice.empty() && lowerExtension(path) != ".csv") {
      throw errorAtKey("simulate", "--lattice", "applies to a profile .csv ('# reflector profile ...'), not to '" +
                                                   options.reflector + "'");
    }
    if (isMeshExtension(path)) {
      TriangleMesh mesh = readMesh(path, &warnings);
      checkMeshInCase(mesh, problem, path.string(), warnings);
      description = path.string() + " (" + std::to_string(mesh.faceCount()) + " triangles)";
      return meshView(mesh);
    }
    if (lowerExtension(path) == ".csv") {
      const std::string text = readFile(path);
      const bool profileFile = isProfileCsvText(text);
      Lattice lattice = problem.lattice(1, 1);
      std::vector<double> heights;
      if (profileFile) {
        const ProfileTable profile = parseProfileCsv(text, path.string());
        const LatticeSize size = options.lattice.empty() ? LatticeSize{profile.nx, profile.ny} : parseLatticeOption(options.lattice, "simulate");
        lattice = problem.lattice(size.nx, size.ny);
        const Vec2 lampAxis(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
        if (glm::length(profile.axis - lampAxis) > 1e-6) {
          warnings.push_back(path.string() + ":1: the profile's axis (" + number(profile.axis.x) + ", " + number(profile.axis.y) +
                             ") mm is not under the problem's lamp (" + number(lampAxis.x) + ", " + number(lampAxis.y) +
                             "): simulated about its own axis");
        }
        if (problem.symmetry != SymmetryKind::Rotational) {
          // (A profile on a rectangle's problem ran without a word.)
          warnings.push_back(path.string() + ":1: a rotational design's profile, and the problem's symmetry is " +
                             symmetryKindName(problem.symmetry) + ", not rotational: spun about its axis onto the problem's lattice as given");
        }
        // A profile that stops short of the lattice's outermost points by more than a cell of its own
        // lattice (another border's, or one cut short): its last height holds out to the border.
        // (The cell's longer side: its diagonal let a profile of the 8 x 8 circle end 26 mm short
        // without a word, its last height a 30 mm wall at the rim.)
        double farthest = 0.0;
        for (std::size_t i : lattice.freeIndices()) farthest = std::max(farthest, glm::length(lattice.point(i) - profile.axis));
        const Bounds2& box = lattice.border().bounds();
        const double ownCell = std::max(box.width() / profile.nx, box.depth() / profile.ny);
        if (profile.radiusMm.back() + ownCell < farthest) {
          warnings.push_back(path.string() + ":" + std::to_string(profile.lines.back()) + ": the profile ends at r = " +
                             number(profile.radiusMm.back()) + " mm, the lattice's points reach " + number(farthest) +
                             " mm from its axis: its last height, " + number(profile.heightMm.back()) + " mm, holds out to the border");
        }
        heights = heightsOnLattice(profile, lattice);
        description = path.string() + " (a profile of " + std::to_string(profile.radiusMm.size()) +
                      (profile.radiusMm.size() == 1 ? " row" : " rows") + " on a " +
                      std::to_string(size.nx) + " x " + std::to_string(size.ny) + " lattice)";
      } else {
        // (Which kind first: an empty file given with --lattice was called "a heights CSV"; helper-72.)
        if (!looksBinary(text) && skipByteOrderMark(text).rfind("# reflector heights", 0) != 0) {
          throw errorAtLine(path.string(), 1, "expected a heights CSV ('# reflector heights nx=.. ny=.. xmin=.. ...') or a profile "
                                              "CSV ('# reflector profile axis_x=.. axis_y=.. nx=.. ny=..') first line");
        }
        HeightsGrid grid = parseHeightsCsv(text, path.string());
        if (!options.lattice.empty()) {
          throw errorAtKey("simulate", "--lattice", "applies to a profile .csv ('# reflector profile ...'); '" + options.reflector +
                                                       "' is a heights CSV, whose lattice is its own");
        }
        lattice = problem.lattice(grid.nx, grid.ny);
        if (auto warning = boundsMismatchWarning(grid, lattice, path.string())) warnings.push_back(*warning);
        if (auto warning = dashAtFreePointWarning(grid, lattice, path.string())) warnings.push_back(*warning);
        heights = heightsOnLattice(grid, lattice);
        description = path.string() + " (" + std::to_string(grid.nx) + " x " + std::to_string(grid.ny) + " heights)";
        for (std::size_t i : lattice.freeIndices()) {
          if (std::abs(heights[i]) > 1e4) {  // (1e300 made the mesh non-finite: "mesh has a non-finite vertex")
            throw errorInFile(path.string(), "the height " + number(heights[i]) + " mm at column " +
                                                 std::to_string(lattice.column(i)) + ", row " + std::to_string(lattice.row(i)) +
                                                 " lies beyond 10000 mm");
          }
        }
      }
      // The heights outside the case, each side with its worst and where it is (the range of all
      // the heights was given, the good ones' with the bad).
      std::size_t below = 0, above = 0, lowest = 0, highest = 0;
      for (std::size_t i : lattice.freeIndices()) {
        if (heights[i] < -1e-6) {  // (files to the nanometre)
          if (below++ == 0 || heights[i] < heights[lowest]) lowest = i;
        } else if (heights[i] > problem.caseHeightMm + 1e-6) {
          if (above++ == 0 || heights[i] > heights[highest]) highest = i;
        }
      }
      if (below + above > 0) {
        auto worst = [&](std::size_t count, const char* side, const char* which, std::size_t i) {
          const Vec2 at = lattice.point(i);
          return std::to_string(count) + " " + side + ", the " + which + " " + number(heights[i]) + " mm at (" + number(at.x) +
                 ", " + number(at.y) + ") mm";
        };
        std::string sides;
        if (below > 0) sides = worst(below, "below 0", "lowest", lowest);
        if (above > 0) sides += (sides.empty() ? "" : "; ") + worst(above, ("above " + number(problem.caseHeightMm)).c_str(), "highest", highest);
        warnings.push_back(path.string() + ": " + std::to_string(below + above) + (below + above == 1 ? " height lies" : " heights lie") +
                           " outside the case [0, " + number(problem.caseHeightMm) + "] mm (" + sides + "): simulated as given");
      }
      ReflectorSurface surface(lattice);
      surface.setHeights(heights);
      onLattice = LatticeHeights{lattice, heights};
      return meshView(surface.mesh());
    }
    throw errorAtKey("simulate", "--reflector", "expected an .obj, .ply or .stl mesh or a heights or profile .csv, got '" +
                                                   options.reflector + "'");
  }
  if (options.shape == "target" && problem.target.fromFile) {
    throw errorAtKey(problem.source.string(), "target",
                     "is a distribution file, not a shape: there is no target reflector to simulate");
  }
  const bool target = options.shape == "target";
  LatticeSize size = target ? targetLatticeSize(problem) : startLatticeSize(problem);
  // The start as a design measures its initial error: symmetric, in the case, and no face
  // steeper than max_slope_deg (a 67° start was simulated as given, 696.7 where design said 768.8).
  ReflectorSurface surface = target ? surfaceFromShape(problem, problem.target.shape, size, warnings)
                                    : measuredStartSurface(problem, &warnings);
  if (target) {
    if (auto steeper = targetSteeperWarning(problem, surface)) warnings.push_back(*steeper);
  }
  description = std::string(target ? "target" : "start") + " shape " +
                (target ? problem.target.shape : problem.start).toString() + " on a " + std::to_string(size.nx) +
                " x " + std::to_string(size.ny) + " lattice";
  if (!target && problem.maxSlopeDeg > 0.0) description += ", no face steeper than max_slope_deg " + number(problem.maxSlopeDeg, "%g");
  onLattice = LatticeHeights{surface.lattice(), surface.heights()};
  return meshView(surface.mesh());
}

void runSimulate(const SimulateOptions& options) {
  Problem problem = loadProblem(options.problem);
  if (!options.method.empty() && options.method != "trace" && options.method != "fast") {
    throw errorAtKey("simulate", "--method", "expected trace or fast, got '" + options.method + "'");
  }
  formatForExtension(options.out);  // refuse an unknown output format, or a place it cannot go, before any work
  checkWritable(options.out);
  // (A target or lamp file of the problem's was overwritten by its own simulation, exit 0.)
  refuseProblemInputAsOutput(problem, options.out, "simulate", "--out");
  const bool fast = options.method.empty() ? problem.simulation.method == SimulationMethod::Fast
                                           : options.method == "fast";
  // Options that would not act are refused, not ignored.
  if (!options.reflector.empty() && options.shapeSet) {
    throw errorAtKey("simulate", "--shape", "names one of the problem's shapes, and --reflector gives the reflector: give one of them");
  }
  std::vector<std::string> notes;  // (also in --json's "notes")
  if (fast && (options.raysSet || options.seedSet)) {
    // A note, not a refusal: a script may loop over both methods with the same options.
    const std::string which = options.method.empty() ? "the problem's simulation.method is fast" : "--method fast";
    notes.push_back(std::string(options.raysSet && options.seedSet ? "--rays and --seed do" : options.raysSet ? "--rays does" : "--seed does") +
                    " not act here: " + which + " (deterministic, no rays)");
    std::cerr << "note: " << notes.back() << "\n";
  }

  CGammaMatrix grid = options.grid.empty() ? targetGridFromProblem(problem) : parseGridOption(options.grid);
  std::vector<std::string> warnings = problem.warnings;
  std::string description;
  std::optional<LatticeHeights> onLattice;
  TriangleMeshView mesh = reflectorMesh(problem, options, description, warnings, onLattice);
  validateMesh(mesh, description);
  // --form-error-mm: drawn on the reflector's lattice, so a mesh (no lattice) is refused, as is a
  // form lattice finer than the reflector's; --copies and --form-lattice act only with it.
  LatticeSize formLattice{1, 1};
  if (!options.formSet && (options.copiesSet || !options.formLattice.empty())) {
    throw errorAtKey("simulate", options.copiesSet ? "--copies" : "--form-lattice", "applies with --form-error-mm");
  }
  if (options.formSet) {
    if (!(options.formErrorMm > 0.0)) throw errorAtKey("simulate", "--form-error-mm", "must be above 0 mm");
    if (!onLattice) {
      throw errorAtKey("simulate", "--form-error-mm",
                       "draws the form error on the reflector's lattice, and '" + options.reflector +
                           "' is a mesh: give its heights .csv (design writes heights.csv beside reflector.obj) or a profile .csv");
    }
    const Lattice& lattice = onLattice->lattice;
    formLattice = options.formLattice.empty() ? defaultFormLattice(problem, lattice)
                                              : parseLatticeOption(options.formLattice, "simulate", "--form-lattice");
    if (formLattice.nx > lattice.nx() || formLattice.ny > lattice.ny()) {
      throw errorAtKey("simulate", "--form-lattice", options.formLattice + " is finer than the reflector's " +
                                                         std::to_string(lattice.nx()) + " x " + std::to_string(lattice.ny()) +
                                                         " lattice: a form error is drawn on it or a coarser one");
    }
    // (An L-shape's 1 x 1 has its one point outside the border: "internal error", exit 1, after
    // the reflector was simulated; helper-70.)
    if ((formLattice.nx != lattice.nx() || formLattice.ny != lattice.ny()) &&
        problem.lattice(formLattice.nx, formLattice.ny).freeIndices().empty()) {
      throw errorAtKey("simulate", "--form-lattice", options.formLattice + " has no point inside the border: give a finer one");
    }
  }
  Lamp lamp = lampFromProblem(problem);
  if (auto warning = lampAboveReflectorWarning(mesh, lamp, "the reflector")) warnings.push_back(*warning);
  if (fast && !options.reflector.empty()) {
    if (auto warning = slenderTrianglesWarning(mesh, options.reflector)) warnings.push_back(*warning);
  }
  if (!options.reflector.empty()) {
    if (auto warning = steeperThanLimitWarning(mesh, problem.maxSlopeDeg, options.reflector)) warnings.push_back(*warning);
  }
  Material material = materialFromProblem(problem);
  for (const auto& warning : warnings) std::cerr << "warning: " << warning << "\n";

  TraceOptions trace = traceOptionsFromProblem(problem, grid, options.threads);
  if (options.raysSet) trace.rays = options.rays;
  if (options.seedSet) trace.seed = options.seed;
  if (!fast) {
    // The error bars need at least two batches, and a batch at least one ray.
    if (trace.rays < 2) {
      // (--rays 1 is refused by its range; the problem's simulation.rays may be 1.)
      throw errorAtKey(options.problem, "simulation.rays", "must be at least 2 for the tracer (two batches for the error bars)");
    }
    trace.batches = static_cast<int>(
        std::clamp<std::uint64_t>(static_cast<std::uint64_t>(trace.batches), 2, trace.rays));
    // (The problem file's grid is checked when it is read; --grid 3600x1801 took 5.2 GB.)
    const std::uint64_t cells = static_cast<std::uint64_t>(grid.cCount()) * grid.gammaCount();
    if (static_cast<std::uint64_t>(trace.batches) * cells > kMaxBatchCells) {
      throw errorAtKey(options.grid.empty() ? options.problem : std::string("simulate"),
                       options.grid.empty() ? "simulation.batches" : "--grid",
                       std::to_string(cells) + " cells x " + std::to_string(trace.batches) + " batches: at most " +
                           std::to_string(kMaxBatchCells) + " for the tracer (each batch keeps a far field of its own): a "
                           "coarser grid or fewer batches");
    }
    validateTraceOptions(trace, "simulate");
  }

  // Ray k of a trace draws from stream (seed, k): under the target's own seed the trace's paths
  // are the first of the target's, and Error_2 reads low (the coarse paper-A target under its seed
  // 7: 11.5 where seeds 5, 6, 8 and 9 gave 14.2-15.7). design's evaluations use seeds of their
  // own; simulate takes the problem's or --seed's as given, and says so.
  if (!fast && !problem.target.fromFile && trace.seed == problem.target.seed) {
    warnings.push_back(std::string(options.seedSet ? "--seed " : "simulation.seed ") + std::to_string(trace.seed) +
                       " is the target's own seed (target.seed): this trace's paths are the first of the target's, so "
                       "Error_2 reads low (correlated noise, below its bar); give --seed another value");
    std::cerr << "warning: " << warnings.back() << "\n";
  }

  // Error_2 against the problem's target on the output grid, a target shape simulated by the
  // same method: read (a target file that cannot be, refused) before the simulation.
  std::vector<std::string> targetWarnings;
  const CGammaMatrix target = targetDistribution(problem, grid, options.threads,
                                                 fast ? SimulationMethod::Fast : SimulationMethod::Trace, &targetWarnings);
  // (The target shape simulated itself has said its warnings already.)
  if (!(options.reflector.empty() && options.shape == "target"))
    for (const auto& warning : targetWarnings) std::cerr << "warning: " << warning << "\n";

  // --json: the same facts as one JSON object at the end instead of these lines (warnings stay on
  // stderr and are in it too).
  std::ostream nowhere(nullptr);
  std::ostream& out = options.json ? nowhere : std::cout;
  nlohmann::ordered_json report;
  report["problem"] = options.problem;
  report["reflector"] = description;
  report["lamp"] = lamp.toString();
  report["material"] = material.toString();
  report["method"] = fast ? "fast" : "trace";
  out << "reflector  " << description << "\n";
  out << "lamp       " << lamp.toString() << "\n";
  out << "material   " << material.toString() << "\n";

  PhotometricFile output;
  output.format = formatForExtension(options.out);
  output.source = options.problem;
  output.version = "reflector simulate";
  output.lampLumens = lamp.fluxLm;
  output.lampCount = 1;
  output.manufacturer = "reflector";
  output.luminaireName = problem.name;
  output.metadata = luminaireMetadata(problem, fast);

  std::optional<TraceResult> traced;
  if (fast) {
    if (material.model == MaterialModel::Phong && material.diffuse > 0) {
      warnings.push_back("the fast method is perfectly specular: the Phong diffuse part is ignored");
      std::cerr << "warning: " << warnings.back() << "\n";
    }
    auto start = std::chrono::steady_clock::now();
    FastOptions fastOptions = fastOptionsFromProblem(problem);
    if (options.threads > 0) fastOptions.threads = options.threads;  // (--threads 1: on this thread only)
    FastResult result = fastFarField(mesh, lamp, fastReflectance(material), grid, fastOptions);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    output.matrix = result.farField;
    FluxSplit split = fluxSplit(result.farField);
    report["fast_bounces"] = problem.simulation.fastBounces;
    if (problem.simulation.fastBounces == 0) {
      out << "method     fast (the paper's approximation: one specular bounce, no visibility)\n";
    } else {
      out << "method     fast (specular, the reflector's visibility and up to " << problem.simulation.fastBounces
                << " further bounces: simulation.fast_bounces)\n";
    }
    // (The direct light is counted on the grid's cells, the reflected light wherever it goes: a
    // grid short of the horizon showed direct 69.7 + reflected 541.8 against 201 downward.)
    const bool wholeSphere = grid.gammaAngles.front() <= 0.0 && grid.gammaAngles.back() >= 180.0;
    const double reflectedBeyond = result.reflectedFlux - (split.total - result.directFlux);
    report["flux_lm"] = {{"emitted", lamp.fluxLm}, {"direct", result.directFlux}, {"reflected", result.reflectedFlux},
                         {"intercepted", result.interceptedFlux},
                         {"reflected_beyond_grid", reflectedBeyond > 1e-6 * lamp.fluxLm ? reflectedBeyond : 0.0},
                         {"downward", split.downward}, {"upward", split.upward}, {"on_whole_sphere", wholeSphere}};
    report["seconds"] = seconds;
    out << "flux       emitted " << number(lamp.fluxLm) << " lm: direct " << number(result.directFlux)
              << (wholeSphere ? "" : " on the grid") << ", reflected " << number(result.reflectedFlux) << " of "
              << number(result.interceptedFlux) << " intercepted";
    if (reflectedBeyond > 1e-6 * lamp.fluxLm) out << " (" << number(reflectedBeyond) << " of it beyond the grid)";
    out << "; " << (wholeSphere ? "" : "on the grid ") << "downward " << number(split.downward) << ", upward "
              << number(split.upward) << "\n";
    out << "time       " << number(seconds * 1e3, "%.3g") << " ms\n";
    // The lamp's light is either direct or intercepted: more than it sends means the fast
    // method's hypothesis (a lamp under a height field) fails here, its far field overcounts
    // (882 lm written from an 800 lm lamp beside an L-shaped reflector, unsaid; the tracer closes).
    const double accounted = result.directFlux + result.interceptedFlux;
    if (accounted > lamp.fluxLm * (1.0 + 1e-3)) {
      char text[320];
      std::snprintf(text, sizeof text,
                    "the fast method's balance does not close: direct %.6g + intercepted %.6g = %.6g lm of the lamp's "
                    "%.6g (%+.1f %%): its hypothesis, a lamp under the reflector, does not hold here; the tracer's far "
                    "field does not depend on it (--method trace)",
                    result.directFlux, result.interceptedFlux, accounted, lamp.fluxLm, 100.0 * (accounted / lamp.fluxLm - 1.0));
      warnings.push_back(text);
      std::cerr << "warning: " << warnings.back() << "\n";
    }
    // The split checked against a finer one (fastSplitWarning: a 4 x 4 plane mirror's nadir had
    // no reflected light; helper-79).
    const FastSplitCheck check = checkFastSplit(mesh, lamp, fastReflectance(material), grid, fastOptions, result.farField);
    if (check.checked || !check.skipped.empty()) report["fast_split_check"] = fastSplitCheckJson(check);
    if (const std::string warning = fastSplitWarning(check); !warning.empty()) {
      warnings.push_back(warning);
      std::cerr << "warning: " << warnings.back() << "\n";
    }
    if (const std::string note = fastSplitNote(check); !note.empty()) {
      notes.push_back(note);
      std::cerr << "note: " << note << "\n";
    }
    if (check.checked) out << "check      the split against a finer one: " << number(check.seconds * 1e3, "%.3g") << " ms\n";
  } else {
    traced = traceFarField(mesh, lamp, material, trace);
    const TraceResult& result = *traced;
    output.matrix = result.farField;
    const FluxBalance& b = result.balance;
    report["paths"] = result.paths;
    report["batches"] = trace.batches;
    report["seed"] = trace.seed;
    report["max_bounces"] = trace.maxBounces;
    report["flux_lm"] = {{"emitted", b.emitted},         {"escaped_downward", b.escapedDownward}, {"escaped_upward", b.escapedUpward},
                         {"absorbed", b.absorbed},       {"cut_at_max_bounces", b.cutAtMaxBounces}, {"roulette", b.rouletteNet}};
    report["seconds"] = result.wallSeconds;
    report["paths_per_second"] = static_cast<double>(result.paths) / result.wallSeconds;
    report["ray_casts_per_second"] = static_cast<double>(result.raysCast) / result.wallSeconds;
    out << "method     trace (" << result.paths << " paths, " << trace.batches << " batches, seed " << trace.seed
              << ", max " << trace.maxBounces << " bounces)\n";
    out << "flux       emitted " << number(b.emitted) << " lm: escaped downward " << number(b.escapedDownward)
              << ", upward " << number(b.escapedUpward) << ", absorbed " << number(b.absorbed)
              << ", cut at max bounces " << number(b.cutAtMaxBounces) << ", roulette " << number(b.rouletteNet) << "\n";
    out << "speed      " << number(static_cast<double>(result.paths) / result.wallSeconds, "%.3g")
              << " paths/s, " << number(static_cast<double>(result.raysCast) / result.wallSeconds, "%.3g")
              << " ray casts/s, " << number(result.wallSeconds, "%.3g") << " s\n";
  }

  if (traced) {
    Error2WithBar e = error2Estimate(*traced, target);
    report["error2"] = {{"value", e.error2}, {"bar", e.error2Bar}, {"relative", e.relative}, {"relative_bar", e.relativeBar}};
    out << "Error_2    " << number(e.error2) << " +- " << number(e.error2Bar, "%.2g") << " cd sr^0.5, relative "
              << number(e.relative, "%.4f") << " +- " << number(e.relativeBar, "%.2g") << "\n";
  } else {
    report["error2"] = {{"value", error2(output.matrix, target)}, {"bar", nullptr},
                        {"relative", relativeError2(output.matrix, target)}, {"relative_bar", nullptr}};
    out << "Error_2    " << number(error2(output.matrix, target)) << " cd sr^0.5, relative "
              << number(relativeError2(output.matrix, target), "%.4f")
              << " (the fast method is deterministic: no Monte Carlo bar)\n";
  }
  // Under rotational symmetry: how much of it a profile can move, and how much is C pattern.
  if (problem.symmetry == SymmetryKind::Rotational && output.matrix.cCount() > 1) {
    const Error2Split split = error2Split(output.matrix, target);
    report["error2_split"] = {{"c_average", split.cAverage}, {"c_ripple", split.ripple}};
    out << "           C average " << number(split.cAverage, "%.4g") << ", C ripple " << number(split.ripple, "%.4g")
              << " (Error_2 in quadrature: the C-averaged distribution's error and the C pattern about it)\n";
  }
  // The reflector as made: copies with a form error of σ, each simulated as the reflector was
  // (traced under the same seed: common random numbers, so that their spread is the form
  // error's, not the noise's), their Error_2 against the same target.
  if (options.formSet) {
    const double nominal = traced ? error2Estimate(*traced, target).error2 : error2(output.matrix, target);
    std::vector<double> errors, bars;
    out << "form error sigma " << number(options.formErrorMm) << " mm on a " << formLattice.nx << " x " << formLattice.ny
        << " lattice, " << options.copies << " copies" << (fast ? "" : " (each traced under the same seed)") << ":\n";
    for (std::uint64_t copy = 1; copy <= options.copies; ++copy) {
      ReflectorSurface made(onLattice->lattice);
      made.setHeights(formErrorHeights(problem, onLattice->lattice, onLattice->heights, options.formErrorMm, copy, formLattice));
      const TriangleMeshView madeMesh = meshView(made.mesh());
      double e = 0, bar = 0;
      if (fast) {
        FastOptions fastOptions = fastOptionsFromProblem(problem);
        if (options.threads > 0) fastOptions.threads = options.threads;
        e = error2(fastFarField(madeMesh, lamp, fastReflectance(material), grid, fastOptions).farField, target);
      } else {
        const Error2WithBar estimate = error2Estimate(traceFarField(madeMesh, lamp, material, trace), target);
        e = estimate.error2;
        bar = estimate.error2Bar;
      }
      errors.push_back(e);
      bars.push_back(bar);
      out << "  copy " << copy << "  Error_2 " << number(e) << (fast ? "" : " +- " + number(bar, "%.2g")) << "\n" << std::flush;
    }
    const double count = static_cast<double>(errors.size());
    double mean = 0, spread = 0;
    for (double e : errors) mean += e / count;
    for (double e : errors) spread += (e - mean) * (e - mean) / (count - 1);
    const double sd = std::sqrt(spread);
    const auto [low, high] = std::minmax_element(errors.begin(), errors.end());
    report["form_error"] = {{"sigma_mm", options.formErrorMm},
                            {"lattice", {{"nx", formLattice.nx}, {"ny", formLattice.ny}}},
                            {"copies", options.copies},
                            {"error2", errors},
                            {"bars", fast ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(bars)},
                            {"mean", mean},
                            {"sd", sd},
                            {"min", *low},
                            {"max", *high},
                            {"nominal", nominal}};
    out << "           mean " << number(mean) << ", sd " << number(sd, "%.3g") << " over the copies, from " << number(*low)
        << " to " << number(*high) << " cd sr^0.5 (the reflector as given " << number(nominal) << ")\n";
  }
  if (!options.grid.empty() && !grid.sameGrid(targetGridFromProblem(problem))) {
    // (Also in --json's notes: it was on the terminal only.)
    notes.push_back("on the --grid " + options.grid +
                    " cells, the target moved onto them: design and its reports measure on the problem's target_grid");
    out << "           (" << notes.back() << ")\n";
  }
  // An IES or EULUMDAT file ending at 90° holds one hemisphere: said as convert says it (the
  // grid's cells past the horizon were dropped unsaid, 939.02 lm read back as 932.68).
  if (const std::optional<std::string> flux = fluxKeptPastHorizon(output.matrix, output.format)) {
    warnings.push_back(options.out + ": the grid's gamma cells reach past 90 deg, where an IES or EULUMDAT file ending there "
                       "holds one hemisphere: it reads back " + *flux + ", the light past the horizon dropped (a .cgamma "
                       "output keeps it)");
    std::cerr << "warning: " << warnings.back() << "\n";
  }
  std::vector<std::string> written;  // what the file's text could not hold as it was (a name beyond ASCII in an IES file)
  writePhotometricFile(options.out, output, &written);
  for (const std::string& warning : written) {
    warnings.push_back(options.out + ": " + warning);
    std::cerr << "warning: " << warnings.back() << "\n";
  }
  report["grid"] = {{"c_count", grid.cCount()}, {"gamma_count", grid.gammaCount()}};
  report["out"] = options.out;
  nlohmann::ordered_json warningList = nlohmann::ordered_json::array();
  for (const auto& warning : warnings) warningList.push_back(warning);
  if (!(options.reflector.empty() && options.shape == "target"))
    for (const auto& warning : targetWarnings) warningList.push_back(warning);
  report["warnings"] = warningList;
  report["notes"] = notes;
  if (options.json) std::cout << report.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
  out << "wrote      " << options.out << " (" << grid.cCount() << " C x " << grid.gammaCount() << " gamma)\n";
}

}  // namespace

void addSimulateCommand(CLI::App& app) {
  auto* command = app.add_subcommand("simulate", "Simulate the far field of a reflector and its lamp");
  command->footer(
      "Example:\n  reflector simulate assets/problems/example.json --out start.cgamma\n"
      "  reflector simulate assets/problems/example.json --shape target --rays 2000000 --grid 36x37 --out t.ies\n"
      "  reflector simulate assets/problems/example.json --reflector my_reflector.obj --method fast --out mine.ldt\n\n"
      "Prints the flux balance, the rays per second and Error_2 against the problem's target with its\n"
      "bar (its standard deviation over seeds, estimated from the batches).\n"
      "--grid CxG: C angles evenly over [0, 360), G gamma angles evenly over [0, 180];\n"
      "default: the problem's target_grid. Error_2 is measured on the output grid (a target shape\n"
      "simulated there, a target file resampled onto it): another --grid gives another figure.\n"
      "The start shape is built at grid.nx x grid.ny, a target shape at grid.max_nx x grid.max_ny.\n"
      "--form-error-mm S: the reflector as a shop makes it. --copies K (8) copies, each with its heights\n"
      "moved by S x a normal deviate per parameter of --form-lattice (default: grid.nx x grid.ny doubled,\n"
      "at most the reflector's lattice; the reflector's own lattice: a tooth at every point or ring),\n"
      "interpolated as the optimizer does and clamped into the case (a height outside it: no further out),\n"
      "each simulated as the reflector (traced under the same seed): their Error_2, mean and spread.\n"
      "Needs a reflector on a lattice: a heights or profile .csv (design writes heights.csv beside\n"
      "reflector.obj) or the problem's shapes.");
  auto options = std::make_shared<SimulateOptions>();
  command->add_option("PROBLEM", options->problem, "Problem file (.json)")->required()->check(nonEmptyPath("a problem file (.json)"));
  command->add_option("--reflector", options->reflector, "A reflector of your own: .obj/.ply/.stl mesh, heights .csv or profile .csv")
      ->check(nonEmptyPath("a mesh (.obj, .ply, .stl) or a heights or profile .csv"));
  command->add_option("--shape", options->shape, "Which problem shape to simulate: start or target (default start)")
      ->check(CLI::IsMember({"start", "target"}));
  command->add_option("--method", options->method, "trace (Monte Carlo light tracing) or fast (default: the problem's)");
  command->add_option("--rays", options->rays, "Paths to trace (default: simulation.rays)")->transform(wholeNumber(2, 1000000000000ull));
  // (CLI11 reads -1 and 1e23 into an unsigned as 2^64 - 1: the problem file's range is checked.)
  command->add_option("--seed", options->seed, "Random seed (default: simulation.seed)")
      ->transform(wholeNumber(0, ~0ull >> 1));
  command->add_option("--threads", options->threads, "Threads (default: all cores)")->transform(wholeNumber(0, 1024));
  command->add_option("--grid", options->grid, "Output grid CxG, e.g. 36x37");
  command->add_option("--lattice", options->lattice,
                      "With a profile .csv: the lattice NXxNY it is read onto (default: its header's, the design's)");
  command->add_option("--out", options->out, "Output distribution (.cgamma, .ies, .ldt)")->required()->check(nonEmptyPath("a file (.cgamma, .ies or .ldt)"));
  command->add_flag("--json", options->json, "Print the results as one JSON object instead of text (warnings also on stderr)");
  command->add_option("--form-error-mm", options->formErrorMm,
                      "Also simulate copies of the reflector as made to a form error of this sigma (mm)")
      ->check(finiteRange(0.0, 100.0));
  command->add_option("--copies", options->copies, "With --form-error-mm: how many copies (default 8)")
      ->transform(wholeNumber(2, 1000));
  command->add_option("--form-lattice", options->formLattice,
                      "With --form-error-mm: the lattice NXxNY the error is drawn on (default: the start lattice doubled)");
  command->callback([options, command] {
    options->raysSet = command->count("--rays") > 0;
    options->seedSet = command->count("--seed") > 0;
    options->shapeSet = command->count("--shape") > 0;
    options->formSet = command->count("--form-error-mm") > 0;
    options->copiesSet = command->count("--copies") > 0;
    runSimulate(*options);
  });
}

}  // namespace reflector
