#include "simulation/optical_set.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "core/text_scanner.h"
#include "geometry/slope_limit.h"
#include "photometry/eulumdat.h"
#include "photometry/ies.h"
#include "photometry/photometric_io.h"
#include "trace/fast_method.h"

namespace reflector {

Lamp lampFromProblem(const Problem& problem) {
  Lamp lamp;
  lamp.positionMm = problem.lamp.positionMm;
  lamp.fluxLm = problem.lamp.fluxLm;
  lamp.radiusMm = problem.lamp.radiusMm;
  if (!problem.lamp.isotropic) {
    const std::string source = problem.lamp.distributionFile.string();
    PhotometricFile file = readPhotometricFile(problem.lamp.distributionFile);
    if (file.matrix.unit != IntensityUnit::Candela) {
      throw errorInFile(source, "a lamp distribution must be in candela, not cd/klm");
    }
    // (Said as "p.json: lamp: the lamp distribution emits no flux", naming neither file nor key.)
    if (!(luminousFlux(file.matrix) > 0.0)) {
      throw errorAtKey(problem.source.string(), "lamp.distribution",
                       "'" + source + "' emits no flux (its intensities are all 0): a lamp must send light");
    }
    lamp.distribution = file.matrix;
  }
  validateLamp(lamp, problem.source.string() + ": lamp");
  // No flux_lm: the file's own flux, integrated as the sampler emits it (its candela unscaled).
  if (lamp.distribution && lamp.fluxLm == 0.0) lamp.fluxLm = LampSampler(lamp).emittedFlux();
  return lamp;
}

Material materialFromProblem(const Problem& problem) {
  Material material;
  const MaterialSpec& spec = problem.material;
  if (spec.kind == MaterialKind::Mirror) {
    material.model = MaterialModel::Mirror;
    material.reflectance = spec.reflectance;
  } else {
    material.model = MaterialModel::Phong;
    material.diffuse = spec.diffuse;
    material.specular = spec.specular;
    material.exponent = spec.exponent;
  }
  validateMaterial(material, problem.source.string() + ": material");
  return material;
}

CGammaMatrix targetGridFromProblem(const Problem& problem) {
  const TargetGridSpec& grid = problem.targetGrid;
  return makeGridMatrix(static_cast<std::size_t>(grid.cCount), static_cast<std::size_t>(grid.gammaCount), 0.0,
                        grid.gammaMaxDeg);
}

TraceOptions traceOptionsFromProblem(const Problem& problem, const CGammaMatrix& grid, int threads) {
  TraceOptions options;
  options.rays = problem.simulation.rays;
  options.maxBounces = problem.simulation.maxBounces;
  options.seed = problem.simulation.seed;
  options.batches = problem.simulation.batches;
  options.threads = threads;
  options.grid = grid;
  return options;
}

FastOptions fastOptionsFromProblem(const Problem& problem) {
  FastOptions options;
  options.bounces = problem.simulation.fastBounces;
  options.poleDisc = problem.simulation.fastPoleDisc;
  options.maxSubtriangleDeg = problem.simulation.fastSubtriangleDeg;
  return options;
}

bool rotationallySymmetric(const Problem& problem, const Lamp& lamp) {
  if (!roundAboutLamp(problem)) return false;
  if (lamp.distribution) {
    const CGammaMatrix& d = *lamp.distribution;
    double peak = 0.0;
    for (double value : d.values) peak = std::max(peak, std::abs(value));
    for (std::size_t i = 1; i < d.cCount(); ++i) {
      for (std::size_t j = 0; j < d.gammaCount(); ++j) {
        if (std::abs(d.at(i, j) - d.at(0, j)) > 1e-9 * peak) return false;
      }
    }
  }
  return true;
}

LatticeSize startLatticeSize(const Problem& problem) { return {problem.grid.nx, problem.grid.ny}; }
LatticeSize targetLatticeSize(const Problem& problem) { return {problem.grid.maxNx, problem.grid.maxNy}; }

ReflectorSurface surfaceFromShape(const Problem& problem, const ShapeSpec& shape, LatticeSize size,
                                  std::vector<std::string>& warnings) {
  Lattice lattice = problem.lattice(size.nx, size.ny);
  ShapeSample sample = sampleShape(shape, lattice, problem.caseHeightMm);
  warnings.insert(warnings.end(), sample.warnings.begin(), sample.warnings.end());
  ReflectorSurface surface(std::move(lattice));
  surface.setHeights(sample.heights);
  return surface;
}

std::optional<std::string> targetSteeperWarning(const Problem& problem, const ReflectorSurface& target) {
  if (!(problem.maxSlopeDeg > 0.0)) return std::nullopt;
  const double steepest = steepestFaceDeg(target, target.heights());
  if (!(steepest > problem.maxSlopeDeg + 1e-4)) return std::nullopt;
  char text[320];
  std::snprintf(text, sizeof text,
                "the target shape has faces up to %.3g deg, steeper than max_slope_deg %g, which the start and every design "
                "keep but the target does not: no design reproduces it exactly",
                steepest, problem.maxSlopeDeg);
  return std::string(text);
}

std::optional<std::string> lampAboveReflectorWarning(const TriangleMeshView& mesh, const Lamp& lamp, const std::string& what) {
  if (mesh.triangleCount() == 0) return std::nullopt;
  const Scene scene(mesh, SceneOptions{.dynamic = false});
  SurfaceHit hit;
  char position[96];
  // Straight up from the centre, or from one of three points 0.001 mm beside it off the lattice's
  // axes and diagonals: a ray through a vertex or along an edge may slip between the triangles
  // that share it (a paraboloid over the lamp on an even 16 x 16 lattice, its apex straight
  // above, was warned of: helper-79).
  auto under = [&] {
    constexpr double kBeside = 1e-3;  // mm
    const Vec3 offsets[] = {{0.0, 0.0, 0.0}, {kBeside, 0.3 * kBeside, 0.0}, {-0.4 * kBeside, kBeside, 0.0},
                            {-0.7 * kBeside, -0.8 * kBeside, 0.0}};
    for (const Vec3& offset : offsets) {
      if (scene.intersect(lamp.positionMm + offset, Vec3(0.0, 0.0, 1.0), 0.0, std::numeric_limits<double>::infinity(), hit))
        return true;
    }
    return false;
  };
  if (under()) {
    // An extended lamp's sphere must stay under the reflector too: from its centre, 256
    // directions over the sphere (a Fibonacci spiral, ~13° apart) look for a surface nearer
    // than its radius. (A 10 mm bulb 5 mm under a plane sent a quarter of its light out above.)
    if (!(lamp.radiusMm > 0.0)) return std::nullopt;
    constexpr int kDirections = 256;
    double nearest = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kDirections; ++k) {
      const double z = 1.0 - (2.0 * k + 1.0) / kDirections, r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = k * 2.399963229728653;  // the golden angle
      SurfaceHit near;
      if (scene.intersect(lamp.positionMm, Vec3(r * std::cos(phi), r * std::sin(phi), z), 0.0, lamp.radiusMm, near))
        nearest = std::min(nearest, near.distanceMm);
    }
    if (!(nearest < lamp.radiusMm)) return std::nullopt;
    std::snprintf(position, sizeof position, "(%g, %g, %g) mm", lamp.positionMm.x, lamp.positionMm.y, lamp.positionMm.z);
    char reach[160];
    std::snprintf(reach, sizeof reach, " reaches through %s: its sphere of radius %g mm meets it %.3g mm from the centre",
                  what.c_str(), lamp.radiusMm, nearest);
    return "the lamp at " + std::string(position) + reach +
           ", so part of its light starts beyond the reflector (lower the lamp or raise the shape above it)";
  }
  std::snprintf(position, sizeof position, "(%g, %g, %g) mm", lamp.positionMm.x, lamp.positionMm.y, lamp.positionMm.z);
  return "the lamp at " + std::string(position) + " is not under " + what +
         " (straight up from it there is no reflector): its light above escapes upward, and the fast method's "
         "hypotheses (a lamp under a height field) do not hold";
}

std::vector<std::pair<std::string, std::string>> luminaireMetadata(const Problem& problem) {
  namespace key = eulumdat_key;
  std::vector<std::pair<std::string, std::string>> metadata;
  auto number = [&](std::string_view name, double value) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", value);
    metadata.emplace_back(std::string(name), text);
  };
  const Bounds2& box = problem.border->bounds();
  const double lengthMm = box.max.x - box.min.x, widthMm = box.max.y - box.min.y;
  const bool round = problem.borderSpec.kind == BorderKind::Circle;
  number(ies_key::kWidth, (round ? -lengthMm : widthMm) / 1000.0);
  number(ies_key::kLength, (round ? -lengthMm : lengthMm) / 1000.0);
  number(ies_key::kHeight, 0.0);
  number(key::kLuminaireLength, lengthMm);
  number(key::kLuminaireWidth, round ? 0.0 : widthMm);
  number(key::kLuminaireHeight, problem.caseHeightMm);
  number(key::kLuminousLength, lengthMm);
  number(key::kLuminousWidth, round ? 0.0 : widthMm);
  for (const char* side : {key::kLuminousHeightC0, key::kLuminousHeightC90, key::kLuminousHeightC180, key::kLuminousHeightC270})
    number(side, 0.0);
  // A measured lamp's own description, as the luminaire's lamp (its file read as an LDT reads it:
  // an IES [LAMP] or [LAMPCAT] as the lamp type, its input watts as the wattage). A planning tool
  // takes the wattage for its energy figures; they were "unknown" and 0 W.
  // A lamp scaled to flux_lm draws its wattage scaled alike (the same efficacy: photon-v2_9's
  // 5 000 lm at 94 W as a 1 000 lm lamp kept 94 W, a fifth of its lm/W in a planning tool).
  if (!problem.lamp.isotropic && !problem.lamp.distributionFile.empty()) {
    const PhotometricFile lampFile = carryMetadata(readPhotometricFile(problem.lamp.distributionFile), PhotometricFormat::Eulumdat);
    double fluxScale = 1.0;
    if (problem.lamp.fluxLm > 0.0) {
      Lamp own = lampFromProblem(problem);
      own.fluxLm = 0.0;  // (the sampler then emits the file's candela as they are)
      const double ownFlux = LampSampler(own).emittedFlux();
      if (ownFlux > 0.0) fluxScale = problem.lamp.fluxLm / ownFlux;
    }
    bool described = false;
    for (const char* field : {key::kLampType, key::kColourTemperature, key::kColourRendering, key::kWattage}) {
      const std::string name = key::lampSet(0, field);
      for (const auto& [fileKey, value] : lampFile.metadata) {
        if (fileKey != name) continue;
        std::string kept(trim(value));
        if (kept.empty() || kept == "0") break;  // ("0": not stated)
        if (field == key::kWattage) {
          const std::optional<double> watts = parseFiniteDouble(kept);
          if (!watts || !(*watts > 0.0)) break;
          char text[48];
          std::snprintf(text, sizeof text, "%.2f", *watts * fluxScale);  // (fixed: 10 kW was 1e+04)
          kept = text;
          while (kept.back() == '0') kept.pop_back();
          if (kept.back() == '.') kept.pop_back();
          metadata.emplace_back(std::string(ies_key::kInputWatts), kept);
        }
        metadata.emplace_back(name, kept);
        described = true;
        break;
      }
    }
    // (One lamp set: an IES file then says so, and a conversion of it back to EULUMDAT keeps the fields.)
    if (described) metadata.emplace_back(key::kLampSetCount, "1");
  }
  metadata.emplace_back(key::kDateUser, todayUtc());
  metadata.emplace_back(key::kMeasurementReport, "computed by reflector, not measured");
  metadata.emplace_back("TESTLAB", "reflector (computed, not measured)");
  return metadata;
}

std::vector<std::pair<std::string, std::string>> luminaireMetadata(const Problem& problem, bool fastMethod) {
  std::vector<std::pair<std::string, std::string>> metadata = luminaireMetadata(problem);
  if (fastMethod)
    for (auto& [name, value] : metadata)
      if (name == eulumdat_key::kMeasurementReport) value = kFastMethodReport;
  return metadata;
}

std::optional<std::string> cellSplitWarning(const Problem& problem, LatticeSize size) {
  if (!problem.grid.mirroredCells) return std::nullopt;
  std::string unmirrored;
  for (int nx = size.nx, ny = size.ny; nx <= std::max(size.nx, problem.grid.maxNx) && ny <= std::max(size.ny, problem.grid.maxNy);
       nx *= 2, ny *= 2) {
    if (ReflectorSurface(problem.lattice(nx, ny)).mirrored()) continue;
    unmirrored += (unmirrored.empty() ? "" : ", ") + std::to_string(nx) + " x " + std::to_string(ny);
  }
  if (unmirrored.empty()) return std::nullopt;
  return "grid.tessellation 'mirrored': the border region is not symmetric about the symmetry's axes on the " + unmirrored +
         " lattice(s), whose cells keep the paper's split (one diagonal each): their far fields are not mirror images";
}

TriangleMeshView meshView(const TriangleMesh& mesh) { return {mesh.vertexPositions(), mesh.triangleIndices()}; }

double fastReflectance(const Material& material) {
  return material.model == MaterialModel::Mirror ? material.reflectance : material.specular;
}

std::vector<std::string> targetFileWarnings(const Problem& problem, const CGammaMatrix& file, const CGammaMatrix& onGrid) {
  std::vector<std::string> warnings;
  if (file.unit != IntensityUnit::Candela || onGrid.unit != IntensityUnit::Candela) return warnings;
  const std::string source = problem.target.file.string();
  char text[512];
  const double fileFlux = luminousFlux(file), gridFlux = luminousFlux(onGrid);
  if (fileFlux > 0.0 && gridFlux < (1.0 - kTargetFluxOutsideShare) * fileFlux) {
    std::snprintf(text, sizeof text,
                  "%s: %.3g %% of the target's flux (%.4g of %.4g lm) lies outside target_grid (gamma %g..%g deg): the "
                  "design neither sees nor is judged by it; widen target_grid.gamma_max_deg (up to 180) to keep it",
                  source.c_str(), 100.0 * (1.0 - gridFlux / fileFlux), fileFlux - gridFlux, fileFlux,
                  cellBounds(onGrid, 0, 0).gammaLoDeg, cellBounds(onGrid, 0, onGrid.gammaCount() - 1).gammaHiDeg);
    warnings.emplace_back(text);
  }
  const double lampFlux = lampFromProblem(problem).fluxLm;
  if (lampFlux > 0.0 && gridFlux > (1.0 + kTargetFluxOverLamp) * lampFlux) {
    std::snprintf(text, sizeof text,
                  "%s: the target sends %.4g lm on target_grid, %.0f %% more than the lamp's %.4g lm (lamp.flux_lm): a "
                  "reflector only redirects and absorbs light, so no design reaches it; scale the target or the lamp",
                  source.c_str(), gridFlux, 100.0 * (gridFlux / lampFlux - 1.0), lampFlux);
    warnings.emplace_back(text);
  }
  return warnings;
}

std::vector<std::string> targetShapeWarnings(const Problem& problem) {
  std::vector<std::string> warnings;
  if (problem.target.fromFile) return warnings;
  const ReflectorSurface surface = surfaceFromShape(problem, problem.target.shape, targetLatticeSize(problem), warnings);
  if (auto steeper = targetSteeperWarning(problem, surface)) warnings.push_back(*steeper);
  return warnings;
}

CGammaMatrix targetDistribution(const Problem& problem, const CGammaMatrix& grid, int threads,
                                SimulationMethod method, std::vector<std::string>* warnings,
                                const std::function<bool()>& stopRequested) {
  if (problem.target.fromFile) {
    PhotometricFile file = readPhotometricFile(problem.target.file);
    CGammaMatrix target = resample(file.matrix, grid.cAngles, grid.gammaAngles);
    if (std::all_of(target.values.begin(), target.values.end(), [](double value) { return value == 0.0; })) {
      throw errorInFile(problem.target.file.string(), "the target distribution is zero everywhere on the target grid: "
                                                      "nothing to design towards");
    }
    if (warnings) {
      const std::vector<std::string> found = targetFileWarnings(problem, file.matrix, target);
      warnings->insert(warnings->end(), found.begin(), found.end());
    }
    return target;
  }
  std::vector<std::string> ignored;
  ReflectorSurface surface =
      surfaceFromShape(problem, problem.target.shape, targetLatticeSize(problem), warnings ? *warnings : ignored);
  if (warnings) {
    if (auto steeper = targetSteeperWarning(problem, surface)) warnings->push_back(*steeper);
  }
  // A target shape that sends no light into the grid is refused as a file that holds none there is
  // (it ran, Error_used 0 against a zero target, then "tolerance reached"; helper-77).
  auto nonZero = [&](CGammaMatrix target) {
    if (std::all_of(target.values.begin(), target.values.end(), [](double value) { return value == 0.0; })) {
      char range[160];
      std::snprintf(range, sizeof range, "gamma %g..%g deg", cellBounds(target, 0, 0).gammaLoDeg,
                    cellBounds(target, 0, target.gammaCount() - 1).gammaHiDeg);
      throw errorAtKey(problem.source.string(), "target.shape",
                       std::string("its far field is zero everywhere on the target grid (") + range +
                           (method == SimulationMethod::Trace ? ", " + std::to_string(problem.target.rays) + " rays" : "") +
                           "): nothing to design towards");
    }
    return target;
  };
  if (method == SimulationMethod::Fast) {
    FastOptions fast = fastOptionsFromProblem(problem);
    if (threads > 0) fast.threads = threads;  // (0: the caller's arena)
    return nonZero(fastFarField(meshView(surface.mesh()), lampFromProblem(problem), fastReflectance(materialFromProblem(problem)),
                                grid, fast)
                       .farField);
  }
  TraceOptions options = traceOptionsFromProblem(problem, grid, threads);
  options.rays = problem.target.rays;
  options.seed = problem.target.seed;
  // (16 batches, but within kMaxBatchCells on a fine grid: its bars are not used, and 16 far
  // fields of a 3600 x 1801 grid took 1.7 GB. No design's grid comes near, so its targets are as
  // they were; a simulate --grid beyond 2^20 cells sums its target's batches otherwise, the
  // same to rounding.)
  const std::uint64_t cells = std::max<std::uint64_t>(grid.values.size(), 1);
  options.batches = static_cast<int>(std::min<std::uint64_t>({options.rays, 16, std::max<std::uint64_t>(2, kMaxBatchCells / cells)}));
  options.stopRequested = stopRequested;
  return nonZero(traceFarField(meshView(surface.mesh()), lampFromProblem(problem), materialFromProblem(problem), options)
                     .farField);
}

FarFieldWrapError farFieldWrapError(const Problem& problem, const Lattice& lattice,
                                    const std::vector<double>& unwrappedHeights,
                                    const std::vector<double>& wrappedHeights, const CGammaMatrix& grid) {
  ReflectorSurface surface(lattice);
  surface.setHeights(unwrappedHeights);
  const Lamp lamp = lampFromProblem(problem);
  FastSimulator simulator(meshView(surface.mesh()), lamp, fastReflectance(materialFromProblem(problem)), grid,
                          fastOptionsFromProblem(problem));
  CGammaMatrix unwrapped = simulator.evaluate().farField;
  // Same topology: only the vertex heights change, so the simulator updates in place.
  surface.setHeights(wrappedHeights);
  simulator.updatePositions(surface.vertexPositions());
  CGammaMatrix wrapped = simulator.evaluate().farField;
  return {error2(wrapped, unwrapped), relativeError2(wrapped, unwrapped)};
}

}  // namespace reflector
