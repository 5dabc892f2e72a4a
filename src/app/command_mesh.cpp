// `reflector mesh PROBLEM.json [--shape start|target] [--nx N --ny N] --out R.obj|.ply|.stl|.csv`:
// builds the lattice reflector of a problem's start (or target) shape and writes it.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "app/cli.h"
#include "app/design_run.h"
#include "app/cli_validators.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/heights_csv.h"
#include "geometry/mesh_io.h"
#include "geometry/reflector_surface.h"
#include "geometry/shapes.h"
#include "geometry/slope_limit.h"
#include "geometry/symmetry_map.h"
#include "problem/problem.h"
#include "simulation/optical_set.h"

namespace reflector {

void addMeshCommand(CLI::App& app) {
  auto* command = app.add_subcommand("mesh", "Build a problem's start or target reflector on its lattice and write it");
  command->footer(
      "Example:\n  reflector mesh assets/problems/example.json --out start.obj\n"
      "  reflector mesh assets/problems/example.json --shape target --out target.ply\n\n"
      "The shape is sampled at the free lattice points (clamped into [0, case_height_mm]), the border\n"
      "region is tessellated as the paper's Fig. 10 (border at z = 0, normals towards the lamp below;\n"
      "or, with grid.tessellation mirrored, its cells mirrored about the symmetry's axes),\n"
      "and the result is written by extension: .obj, .ply, .stl (mesh, mm) or .csv (lattice heights).\n"
      "The lattice: grid.nx x grid.ny for the start (where the optimizer starts), grid.max_nx x\n"
      "grid.max_ny for the target (the surface simulate and design trace the target from); --nx/--ny\n"
      "replace either.");
  struct Options {
    std::string problem, shape = "start", out;
    int nx = 0, ny = 0;
  };
  auto options = std::make_shared<Options>();
  command->add_option("PROBLEM", options->problem, "Problem file (.json)")->required()->check(nonEmptyPath("a problem file (.json)"));
  command->add_option("--shape", options->shape, "Which shape: start (default) or target")->check(CLI::IsMember({"start", "target"}));
  command->add_option("--nx", options->nx, "Lattice points along x (default: grid.nx for the start, grid.max_nx for the target)")->transform(wholeNumber(1, 1024));
  command->add_option("--ny", options->ny, "Lattice points along y (default: grid.ny for the start, grid.max_ny for the target)")->transform(wholeNumber(1, 1024));
  command->add_option("--out", options->out, "Output .obj, .ply, .stl or .csv")->required()->check(nonEmptyPath("a file (.obj, .ply, .stl or .csv)"));
  command->callback([options] {
    const std::filesystem::path out = options->out;
    const std::string extension = lowerExtension(out);
    if (!out.has_filename()) {  // ("ro.obj/": the message said "got ''")
      throw errorAtKey("mesh", "--out", quoteForMessage(out.string()) + " ends in a separator: name a file (.obj, .ply, .stl or .csv)");
    }
    if (!isMeshExtension(out) && extension != ".csv") {
      throw errorAtKey("mesh", "--out", "must end in .obj, .ply, .stl or .csv, got " + quoteForMessage(out.filename().string()));
    }
    checkWritable(out);
    Problem problem = loadProblem(options->problem);
    // (A heights or mesh start file of the problem's was overwritten by its own mesh, exit 0.)
    refuseProblemInputAsOutput(problem, out, "mesh", "--out");
    for (const auto& warning : problem.warnings) std::cerr << "warning: " << warning << "\n";
    const ShapeSpec* shape = &problem.start;
    if (options->shape == "target") {
      if (problem.target.fromFile) {
        throw errorAtKey(problem.source.string(), "target", "is a distribution file, not a shape: --shape target needs target.shape");
      }
      shape = &problem.target.shape;
    }
    // The lattice simulate and design build the shape on.
    const LatticeSize size = options->shape == "target" ? targetLatticeSize(problem) : startLatticeSize(problem);
    const int nx = options->nx > 0 ? options->nx : size.nx;
    const int ny = options->ny > 0 ? options->ny : size.ny;

    auto started = std::chrono::steady_clock::now();
    Lattice lattice = problem.lattice(nx, ny);
    ShapeSample sample = sampleShape(*shape, lattice, problem.caseHeightMm);
    for (const auto& warning : sample.warnings) std::cerr << "warning: " << warning << "\n";
    if (problem.grid.mirroredCells && !ReflectorSurface(lattice).mirrored()) {
      std::cerr << "warning: " << *cellSplitWarning(problem, {nx, ny}) << "\n";
    }
    if (options->shape == "start" && problem.symmetry != SymmetryKind::None) {
      // The start is what the optimizer's parameters describe: make it obey the symmetry.
      ParameterMap map(lattice, problem.symmetry, Vec2(problem.lamp.positionMm));
      if (auto warning = map.unmatchedWarning()) std::cerr << "warning: " << *warning << "\n";
      // Parameters clamped into the case keep every height there (as design_run's start).
      std::vector<double> symmetric = map.symmetrizeWithin(sample.heights, 0.0, problem.caseHeightMm);
      double moved = 0.0;
      for (std::size_t i = 0; i < symmetric.size(); ++i) moved = std::max(moved, std::abs(symmetric[i] - sample.heights[i]));
      // (1e-4 mm: a mesh read from floats is symmetric to its rounding, ~4e-6 mm at 60 mm.)
      if (moved > kSymmetrizedNoteMm) std::cerr << "warning: " << symmetrizedShapeWarning(map, moved) << "\n";
      sample.heights = std::move(symmetric);
    }
    if (options->shape == "start" && problem.maxSlopeDeg > 0.0) {
      // The start a design begins from has no face steeper than max_slope_deg (a manufacturing
      // constraint on every surface it simulates and writes): so has the one written here.
      const ParameterMap map(lattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
      const std::vector<double> limited =
          limitSlopes(ReflectorSurface(lattice), sample.heights, problem.maxSlopeDeg, slopeSymmetry(map, lattice));
      double lowered = 0.0;
      for (std::size_t i = 0; i < limited.size(); ++i) lowered = std::max(lowered, sample.heights[i] - limited[i]);
      if (lowered > 0.0) {
        std::cerr << "reflector: note: heights lowered by up to " << lowered << " mm so that no face is steeper than max_slope_deg "
                  << problem.maxSlopeDeg << "\n";
      }
      sample.heights = limited;
    }
    if (options->shape == "target") {
      // (Built as given: the limit binds the start and the designs.)
      ReflectorSurface target(lattice);
      target.setHeights(sample.heights);
      if (auto steeper = targetSteeperWarning(problem, target)) std::cerr << "warning: " << *steeper << "\n";
    }
    if (extension == ".csv") {
      writeHeightsCsv(out, lattice, sample.heights);
      std::cout << "wrote " << out.string() << ": " << nx << " x " << ny << " lattice heights, " << lattice.freeCount()
                << " free, " << shape->toString() << "\n";
      return;
    }
    ReflectorSurface surface(lattice);
    surface.setHeights(sample.heights);
    writeMesh(out, surface.mesh());
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::cout << "wrote " << out.string() << ": " << nx << " x " << ny << " lattice, " << lattice.freeCount() << (lattice.freeCount() == 1 ? " free vertex, " : " free vertices, ")
              << surface.mesh().vertexCount() << " vertices, " << surface.mesh().faceCount() << " triangles, " << shape->toString()
              << " (" << seconds << " s)\n";
  });
}

}  // namespace reflector
