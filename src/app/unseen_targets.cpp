#include "app/unseen_targets.h"

#include <algorithm>
#include <cmath>

#include "app/form_error.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/math.h"
#include "core/rng.h"
#include "geometry/heights_csv.h"
#include "geometry/resolution.h"
#include "geometry/symmetry_map.h"
#include "optimize/design.h"
#include "optimize/objective.h"

namespace reflector {

namespace {

using Json = nlohmann::json;

// A relative file name in object[key] made absolute against directory (left alone when it is
// no file name: "isotropic", absent, or not a string).
void absolutize(Json& object, const char* key, const std::filesystem::path& directory) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_string()) return;
  const std::string text = object[key].get<std::string>();
  if (text.empty() || text == "isotropic") return;
  std::filesystem::path path(text);
  if (path.is_relative()) object[key] = std::filesystem::absolute(directory / path).lexically_normal().string();
}

// Stream 0x756e7365656e ("unseen") of the index's seed: every draw of target `index`.
constexpr std::uint64_t kUnseenStream = 0x756e7365656eull;

}  // namespace

Json portableProblemJson(const std::filesystem::path& problemFile, std::optional<LatticeSize> finest) {
  const std::string text = readFile(problemFile, 16u << 20);
  Json json = Json::parse(text, nullptr, false);
  if (json.is_discarded() || !json.is_object()) {
    // Parsing it as a problem names the line of the defect.
    (void)loadProblem(problemFile);
    throw errorAtKey(problemFile.string(), "", "is no JSON object");
  }
  std::filesystem::path directory = problemFile.parent_path();
  if (directory.empty()) directory = ".";
  if (json.contains("lamp")) absolutize(json["lamp"], "distribution", directory);
  for (const char* key : {"start", "target"}) {
    if (!json.contains(key)) continue;
    Json& object = json[key];
    absolutize(object, "file", directory);
    if (object.is_object() && object.contains("shape")) absolutize(object["shape"], "file", directory);
  }
  if (finest) {
    if (!json.contains("grid") || !json["grid"].is_object()) json["grid"] = Json::object();
    json["grid"]["max_nx"] = finest->nx;
    json["grid"]["max_ny"] = finest->ny;
  }
  return json;
}

ShapeSpec unseenBaseShape(const Problem& problem) {
  return problem.target.fromFile ? problem.start : problem.target.shape;
}

UnseenTarget makeUnseenTarget(const Problem& problem, int index, const UnseenRecipe& recipe) {
  if (index < 1) throw std::invalid_argument("makeUnseenTarget: index must be at least 1");
  std::vector<std::string> warnings;
  ReflectorSurface base = surfaceFromShape(problem, unseenBaseShape(problem), targetLatticeSize(problem), warnings);
  UnseenTarget target{index, base.lattice(), {}, 0, 0, 0};
  const Vec2 axis(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
  ParameterMap map(target.lattice, problem.symmetry, axis);
  std::vector<double> parameters = map.parametersFromHeights(map.symmetrize(base.heights()));

  Rng rng(static_cast<std::uint64_t>(index), kUnseenStream);
  auto between = [&rng](double low, double high) { return low + (high - low) * rng.uniform(); };
  target.lowerMm = between(recipe.lowerMinMm, recipe.lowerMaxMm);
  target.bumpMm = between(recipe.bumpMinMm, recipe.bumpMaxMm);
  std::vector<double> bumps(parameters.size());
  if (recipe.bumpLattice) {
    // Drawn on the coarser lattice, interpolated onto the finest, read back as its parameters.
    const Lattice coarse = problem.lattice(recipe.bumpLattice->nx, recipe.bumpLattice->ny);
    ParameterMap coarseMap(coarse, problem.symmetry, axis);
    std::vector<double> coarseBumps(coarseMap.parameterCount());
    for (double& b : coarseBumps) b = between(-target.bumpMm, target.bumpMm);
    bumps = map.parametersFromHeights(
        map.symmetrize(resampleHeights(coarse, coarseMap.heightsFromParameters(coarseBumps), target.lattice)));
  } else {
    for (double& b : bumps) b = between(-target.bumpMm, target.bumpMm);
  }
  for (std::size_t k = 0; k < parameters.size(); ++k) {
    const double moved = parameters[k] - target.lowerMm + bumps[k];
    const double clamped = std::clamp(moved, 0.0, problem.caseHeightMm);
    if (clamped != moved) ++target.clampedCount;
    parameters[k] = clamped;
  }
  target.heights = map.heightsFromParameters(parameters);
  // Rotational symmetry interpolates between its knots: keep every point inside the case too.
  for (std::size_t i = 0; i < target.heights.size(); ++i) {
    if (target.lattice.isFree(i)) target.heights[i] = std::clamp(target.heights[i], 0.0, problem.caseHeightMm);
  }
  return target;
}

std::filesystem::path writeUnseenProblem(const Json& base, const Problem& baseProblem, const UnseenTarget& target,
                                         const std::filesystem::path& dir, const std::string& name) {
  const std::filesystem::path csv = dir / (name + ".csv"), problemPath = dir / (name + ".json");
  Json json = base;
  json["name"] = name;
  json["target"] = Json{{"shape", Json{{"shape", "heights"}, {"file", name + ".csv"}}},
                        {"rays", baseProblem.target.rays},
                        {"seed", baseProblem.target.seed}};
  writeFileAtomic(csv, heightsCsvText(target.lattice, target.heights));
  writeFileAtomic(problemPath, json.dump(2) + "\n");
  return problemPath;
}

std::vector<double> manufacturedHeights(const Problem& problem, const UnseenTarget& target, double sigmaMm,
                                        std::uint64_t draw, LatticeSize deviationLattice) {
  return formErrorHeights(problem, target.lattice, target.heights, sigmaMm, draw, deviationLattice);
}

double BasinPath::peak() const {
  return errors.empty() ? 0.0 : *std::max_element(errors.begin(), errors.end());
}

double BasinPath::rise() const {
  if (errors.empty() || !(errors.front() > 0.0)) return 0.0;
  return std::max(0.0, peak() / errors.front() - 1.0);
}

BasinPath basinPath(const Problem& problem, const UnseenTarget& target, const Lattice& designLattice,
                    const std::vector<double>& designHeights, int steps) {
  if (steps < 1) throw std::invalid_argument("basinPath: steps must be at least 1");
  if (designHeights.size() != designLattice.pointCount()) {
    throw std::invalid_argument("basinPath: " + std::to_string(designHeights.size()) + " heights for a lattice of " +
                                std::to_string(designLattice.pointCount()) + " points");
  }
  const Lattice& lattice = target.lattice;
  std::vector<double> design = designLattice.nx() == lattice.nx() && designLattice.ny() == lattice.ny()
                                   ? designHeights
                                   : resampleHeights(designLattice, designHeights, lattice);
  // (The interpolation may overshoot the case between a coarse design's points.)
  for (std::size_t i = 0; i < design.size(); ++i) {
    if (lattice.isFree(i)) design[i] = std::clamp(design[i], 0.0, problem.caseHeightMm);
  }
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Fast;
  const Lamp lamp = lampFromProblem(problem);
  const Material material = materialFromProblem(problem);
  const EvaluatorOptions options = designEvaluatorOptions(problem, settings, lamp);
  // The target's fast far field by the same model (tallied against a zero target on its grid).
  CGammaMatrix grid = targetGridFromProblem(problem);
  std::fill(grid.values.begin(), grid.values.end(), 0.0);
  Evaluator tally(lamp, material, grid, problem.caseHeightMm, options);
  tally.setLattice(lattice);
  Evaluator evaluator(lamp, material, tally.evaluateHeights(target.heights, 0, 1).farField, problem.caseHeightMm,
                      options);
  evaluator.setLattice(lattice);
  BasinPath path;
  std::vector<double> heights(design.size());
  for (int k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = (1.0 - t) * design[i] + t * target.heights[i];
    path.errors.push_back(evaluator.evaluateHeights(heights, 0, 1).errorUsed);
  }
  return path;
}

}  // namespace reflector
