#include "app/design_run.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <sys/wait.h>
#include <unistd.h>

#include "core/file_io.h"
#include "geometry/slope_limit.h"
#include "geometry/symmetry_map.h"
#include "photometry/photometric_io.h"
#include "simulation/optical_set.h"
#include "test_support.h"

using namespace reflector;

namespace {
// The paper's rectangle with a 2 × 4 start doubling to 4 × 8, a mirror, a paraboloid target;
// traced with few rays so a two-stage run takes a few seconds.
Problem smallTracedProblem(const std::string& optimizer) {
  return parseProblem(R"({"name": "small", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4, "max_nx": 4, "max_ny": 8}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 48}, "rays": 100000, "seed": 3},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "trace", "rays": 2000, "batches": 4},
    "optimizer": )" + test::paperUnlessNamed(optimizer) + "}",
                      "small.json", ".");
}
}  // namespace

TEST_CASE("the fast stage runs only for two-stage traced runs") {
  Problem problem = smallTracedProblem(R"({"max_evaluations": 200})");
  DesignSettings settings = designSettingsFromProblem(problem);
  CHECK_FALSE(runFastStage(problem, settings).has_value());  // two_stage off
  settings.optimizer.twoStage = true;
  settings.method = SimulationMethod::Fast;
  CHECK_FALSE(runFastStage(problem, settings).has_value());  // nothing to do before a fast run
  CHECK_FALSE(settings.startLattice.has_value());
  // With a clock the fast stage gets a quarter and the traced stage what is left. A search that
  // only a clock ends (continuation hops on, no tolerance) so the quarter is seen: 0.5 of 2 s.
  Problem unending = smallTracedProblem(
      R"({"algorithm": "continuation", "two_stage": true, "max_evaluations": 100000000, "tolerance_relative": 0})");
  DesignSettings clocked = designSettingsFromProblem(unending);
  clocked.optimizer.maxSeconds = 2.0;
  std::optional<FastStage> stage = runFastStage(unending, clocked);
  REQUIRE(stage.has_value());
  CAPTURE(stage->record.searchSeconds);
  CAPTURE(stage->record.wallSeconds);
  CHECK(stage->record.finishReason.rfind("time budget spent", 0) == 0);
  CHECK(stage->record.searchSeconds >= 0.35);  // the designer's own clock (a pass cut at it is dropped)
  CHECK(stage->record.searchSeconds <= 0.9);
  CHECK(clocked.optimizer.maxSeconds <= 2.0 - stage->record.searchSeconds);
  CHECK(clocked.optimizer.maxSeconds >= 1.0);
  CHECK(clocked.startLattice.has_value());
}

TEST_CASE("a two-stage run traces from the fast stage's design and is measured against the problem's start") {
  Problem problem = smallTracedProblem(
      R"({"algorithm": "continuation", "two_stage": true, "max_evaluations": 20000, "max_rays": 4000000, "rays": {"start": 2000, "max": 20000}})");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  REQUIRE(settings.optimizer.twoStage);
  DesignSettings traced = settings;
  std::optional<FastStage> stage = runFastStage(problem, traced);
  REQUIRE(stage.has_value());
  INFO(stage->record.finishReason);
  // The traced stage starts on the fast design's lattice and heights, plain (budgets by count here).
  REQUIRE(traced.startLattice.has_value());
  CHECK(traced.startLattice->nx() == 4);
  CHECK(traced.startHeights.size() == traced.startLattice->pointCount());
  CHECK(traced.startPlain);
  CHECK(traced.optimizer.maxSeconds == 0.0);  // unlimited stays unlimited
  CHECK(stage->record.finalFastError < 0.7 * stage->record.initialFastError);

  // The whole run: the traced designer's first entry is on the fast lattice with no smoothing,
  // and the initial error is the plane's, so the relative error shows both stages' work.
  DesignRun run = runMeasuredDesign(problem, settings);
  REQUIRE(run.fastStage.has_value());
  REQUIRE_FALSE(run.snapshot.history.empty());
  CHECK(run.snapshot.history.front().nx == 4);
  CHECK(run.snapshot.history.front().smoothingDeg == 0.0);
  const DesignMeasurement& m = run.measurement;
  CAPTURE(m.initial.errorUsed);
  CAPTURE(m.final.errorUsed);
  CHECK(m.final.errorUsed + 3.0 * m.final.bar < 0.5 * (m.initial.errorUsed - 3.0 * m.initial.bar));
}

TEST_CASE("a two-stage run keeps the fast design when it beats the traced stage's at the final accuracy") {
  // The designer's best after a few traced evaluations from the plane, against a start design
  // that is the target shape itself (the better one) or the 10 mm plane (the worse one).
  Problem problem = smallTracedProblem(R"({"max_evaluations": 30, "rays": {"start": 2000, "max": 40000}})");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 2, SimulationMethod::Trace);
  Designer designer(problem, target, settings);
  designer.run();
  const Lattice lattice = problem.lattice(4, 8);
  std::vector<std::string> warnings;
  ReflectorSurface exact = surfaceFromShape(problem, problem.target.shape, {4, 8}, warnings);

  DesignSettings better = settings;
  better.startLattice = lattice;
  better.startHeights = exact.heights();
  DesignMeasurement kept = measureDesign(problem, target, designer, better);
  CHECK(kept.keptStart);
  CHECK(kept.lattice.nx() == 4);
  CHECK(kept.heights == exact.heights());
  DesignMeasurement plain = measureDesign(problem, target, designer, settings);  // no start design
  CHECK_FALSE(plain.keptStart);
  CHECK(kept.final.errorUsed < plain.final.errorUsed);
  CHECK(kept.initial.errorUsed == doctest::Approx(plain.initial.errorUsed));  // the same start, seed and rays

  DesignSettings worse = settings;
  worse.startLattice = lattice;
  worse.startHeights.assign(lattice.pointCount(), 0.0);
  for (std::size_t index : lattice.freeIndices()) worse.startHeights[index] = 10.0;
  DesignMeasurement notKept = measureDesign(problem, target, designer, worse);
  CHECK_FALSE(notKept.keptStart);
  CHECK(notKept.heights == plain.heights);
  CHECK(notKept.final.errorUsed == plain.final.errorUsed);
}

namespace {
// The small problem with a glossy Phong material, whose diffuse part the fast method (a mirror
// of the specular reflectance) leaves out, and a target distribution read from a file: the
// traced far field of the paraboloid, as a measured or desired distribution would be given.
Problem glossyFileProblem(const std::string& optimizer, const std::filesystem::path& dir, bool writeTarget = true) {
  const std::string material = R"({"type": "phong", "diffuse": 0.3, "specular": 0.6, "exponent": 100})";
  const std::string head = R"({"name": "glossy", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4, "max_nx": 4, "max_ny": 8}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": )" + material + R"(, "start": {"shape": "plane", "height_mm": 30},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "trace", "rays": 2000, "batches": 4}, )";
  if (writeTarget) {  // (false: the file as it is)
    const Problem shaped = parseProblem(head + R"("target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10],
      "focal_length_mm": 48}, "rays": 400000, "seed": 3}})", "glossy.json", dir);
    PhotometricFile file;
    file.matrix = targetDistribution(shaped, targetGridFromProblem(shaped), 2, SimulationMethod::Trace);
    file.format = PhotometricFormat::CGamma;
    writePhotometricFile(dir / "glossy.cgamma", file);
  }
  return parseProblem(head + R"("target": {"file": "glossy.cgamma"}, "optimizer": )" + optimizer + "}", "glossy.json", dir);
}
}  // namespace

TEST_CASE("against the corrected target the fast error at the measured design is the traced error") {
  const std::filesystem::path dir = test::freshTempDir("corrected_target");
  const Problem problem = glossyFileProblem("{}", dir);
  const CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 2, SimulationMethod::Trace);
  const Lattice lattice = problem.lattice(4, 8);
  std::vector<std::string> warnings;
  const ReflectorSurface plane = surfaceFromShape(problem, problem.start, {4, 8}, warnings);
  EvaluatorOptions options;
  options.method = SimulationMethod::Trace;
  options.threads = 2;
  Evaluator traced(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  traced.setLattice(lattice);
  const Evaluation measured = traced.evaluateHeights(plane.heights(), 100000, 7);
  options.method = SimulationMethod::Fast;
  Evaluator model(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  model.setLattice(lattice);
  const Evaluation modelled = model.evaluateHeights(plane.heights(), 0, 0);
  const CGammaMatrix corrected = correctedTarget(target, measured.farField, modelled.farField);
  CHECK(std::any_of(corrected.values.begin(), corrected.values.end(), [](double v) { return v < 0; }));
  Evaluator correctedModel(lampFromProblem(problem), materialFromProblem(problem), corrected, problem.caseHeightMm, options);
  correctedModel.setLattice(lattice);
  const Evaluation atDesign = correctedModel.evaluateHeights(plane.heights(), 0, 0);
  CHECK(atDesign.error2 == doctest::Approx(measured.error2).epsilon(1e-9));
  CHECK(std::abs(modelled.error2 - measured.error2) > 0.1 * measured.error2);  // the model's own error is not small
  CHECK_THROWS_AS(correctedTarget(target, measured.farField, makeGridMatrix(4, 4)), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a correction round kept by less than the two traces' bars is kept within the bars") {
  CorrectionRound round;
  round.tracedBefore = 32.05;
  round.barBefore = 0.75;
  round.tracedAfter = 31.94;
  round.barAfter = 0.75;
  round.kept = true;
  CHECK(round.keptWithinBars());  // 0.11 against 1.06
  round.tracedAfter = 30.9;
  CHECK_FALSE(round.keptWithinBars());  // 1.15 against 1.06
  round.tracedAfter = 33.0;
  round.kept = false;
  CHECK_FALSE(round.keptWithinBars());  // not kept at all
}

TEST_CASE("correction rounds bring a glossy design's traced error below the fast stage's") {
  const std::filesystem::path dir = test::freshTempDir("correction_rounds");
  const std::string budgets = R"("algorithm": "continuation", "two_stage": true, "max_evaluations": 20000, "rays": {"start": 2000, "max": 400000})";
  const Problem plain = glossyFileProblem("{" + budgets + "}", dir);
  const Problem corrected = glossyFileProblem("{" + budgets + R"(, "trace_corrections": 3})", dir);
  DesignSettings fastOnly = designSettingsFromProblem(plain);
  fastOnly.threads = 2;
  std::optional<FastStage> fastStage = runFastStage(plain, fastOnly);
  REQUIRE(fastStage.has_value());
  CHECK(fastStage->corrections.empty());
  DesignSettings settings = designSettingsFromProblem(corrected);
  settings.threads = 2;
  std::optional<FastStage> stage = runFastStage(corrected, settings);
  REQUIRE(stage.has_value());
  REQUIRE(stage->corrections.size() == 3);
  // Each round starts from the best traced design so far.
  double best = stage->corrections.front().tracedBefore;
  for (const CorrectionRound& round : stage->corrections) {
    CAPTURE(round.tracedBefore);
    CAPTURE(round.fastAfter);
    CAPTURE(round.tracedAfter);
    CHECK(round.tracedBefore == best);
    CHECK(round.kept == (round.tracedAfter < round.tracedBefore));
    if (round.kept) best = round.tracedAfter;
  }
  CHECK(stage->correctionRays == 4 * 400000);
  CHECK(settings.startPlain);
  CHECK(settings.optimizer.maxSeconds == 1e-3);  // the rounds were the traced stage
  CHECK(stage->correctionsFinish == "3 correction rounds done");
  // The design handed on is the last kept round's (or the fast stage's when none was kept):
  // traced again with that round's seed and rays it measures what the round measured, exactly.
  int lastKept = 0;
  for (std::size_t k = 0; k < stage->corrections.size(); ++k) {
    if (stage->corrections[k].kept) lastKept = static_cast<int>(k) + 1;
  }
  CHECK(lastKept > 0);
  {
    EvaluatorOptions roundOptions;
    roundOptions.method = SimulationMethod::Trace;
    roundOptions.maxBounces = corrected.simulation.maxBounces;
    roundOptions.batches = std::max(2, corrected.simulation.batches);
    roundOptions.threads = 2;
    const CGammaMatrix roundTarget = targetDistribution(corrected, targetGridFromProblem(corrected), 2, SimulationMethod::Trace);
    Evaluator again(lampFromProblem(corrected), materialFromProblem(corrected), roundTarget, corrected.caseHeightMm, roundOptions);
    again.setLattice(*settings.startLattice);
    const Evaluation handedOn = again.evaluateHeights(
        settings.startHeights, corrected.optimizerSpec.raysMax, correctionSeed(corrected.optimizerSpec.seed, lastKept, CorrectionSeed::Trace));
    CHECK(handedOn.errorUsed == best);
  }

  // Both designs traced afresh (another seed, more rays).
  const CGammaMatrix target = targetDistribution(plain, targetGridFromProblem(plain), 2, SimulationMethod::Trace);
  EvaluatorOptions options;
  options.method = SimulationMethod::Trace;
  options.threads = 2;
  Evaluator traced(lampFromProblem(plain), materialFromProblem(plain), target, plain.caseHeightMm, options);
  traced.setLattice(*fastOnly.startLattice);
  const Evaluation before = traced.evaluateHeights(fastOnly.startHeights, 1000000, 11);
  traced.setLattice(*settings.startLattice);
  const Evaluation after = traced.evaluateHeights(settings.startHeights, 1000000, 11);
  CAPTURE(before.errorUsed);
  CAPTURE(after.errorUsed);
  CHECK(after.errorUsed + 3 * after.bar < 0.8 * (before.errorUsed - 3 * before.bar));
  std::filesystem::remove_all(dir);
}

TEST_CASE("correction rounds share the clock: the fast stage 1 - K/8 of it, each round an equal part of the rest") {
  const std::filesystem::path dir = test::freshTempDir("correction_clock");
  const Problem problem = glossyFileProblem(
      R"({"algorithm": "continuation", "trace_corrections": 2, "rays": {"start": 2000, "max": 200000},
          "max_evaluations": 100000000, "tolerance_relative": 0})",
      dir);
  REQUIRE(problem.optimizerSpec.twoStage);  // implied
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  settings.optimizer.maxSeconds = 4.0;
  std::optional<FastStage> stage = runFastStage(problem, settings);
  REQUIRE(stage.has_value());
  CAPTURE(stage->record.searchSeconds);
  CAPTURE(stage->record.wallSeconds);
  // The searches end only at their clocks (no tolerance, hops on): the fast stage 1 − 2/8 of 4 s.
  CHECK(stage->record.searchSeconds >= 0.75 * 4.0 - 0.4);
  CHECK(stage->record.searchSeconds <= 0.75 * 4.0 + 0.5);
  REQUIRE(stage->corrections.size() == 2);
  const double first = stage->corrections[0].seconds, second = stage->corrections[1].seconds;
  CAPTURE(first);
  CAPTURE(second);
  CHECK(first > 0.1);
  CHECK(second > 0.1);
  CHECK(std::abs(first - second) < 0.5 * std::max(first, second));  // an equal share each
  CHECK(stage->record.wallSeconds <= 4.0 + 1.0);
  CHECK(stage->correctionsFinish == "2 correction rounds done");
  std::filesystem::remove_all(dir);
}

TEST_CASE("correction rounds' seeds differ between runs with neighbouring seeds, between rounds and between uses") {
  std::set<std::uint64_t> seen;
  for (std::uint64_t run = 0; run <= 20; ++run) {
    for (int round = 0; round <= 8; ++round) {
      CHECK(seen.insert(correctionSeed(run, round, CorrectionSeed::Trace)).second);
      CHECK(seen.insert(correctionSeed(run, round, CorrectionSeed::Search)).second);
    }
  }
}

TEST_CASE("correction rounds stop where their next trace would pass max_rays") {
  const std::filesystem::path dir = test::freshTempDir("correction_rays");
  // Every trace of the rounds is rays.max = 200 000 rays: the start's, then one per round.
  const Problem problem = glossyFileProblem(
      R"({"algorithm": "continuation", "trace_corrections": 3, "rays": {"start": 2000, "max": 200000}, "max_rays": 500000})",
      dir);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  settings.optimizer.maxSeconds = 3.0;
  std::optional<FastStage> stage = runFastStage(problem, settings);
  REQUIRE(stage.has_value());
  CHECK(stage->corrections.size() == 1);  // 200 000 + 200 000; a third trace would make 600 000
  CHECK(stage->correctionRays == 400000);
  CHECK(stage->correctionsFinish == "ray budget spent after 1 of 3 correction rounds");
  // A budget below one trace: no round, the fast stage's design as it was.
  DesignSettings tight = designSettingsFromProblem(problem);
  tight.threads = 2;
  tight.optimizer.maxSeconds = 1.0;
  tight.optimizer.maxRays = 100000;
  std::optional<FastStage> none = runFastStage(problem, tight);
  REQUIRE(none.has_value());
  CHECK(none->corrections.empty());
  CHECK(none->correctionRays == 0);
  CHECK(none->correctionsFinish == "ray budget spent after 0 of 3 correction rounds");
  std::filesystem::remove_all(dir);
}

TEST_CASE("a stage checkpoint records the files the problem refers to and is refused once one changed, or with an absurd clock") {
  const std::filesystem::path dir = test::freshTempDir("stage_inputs");
  const std::string optimizer = R"({"algorithm": "paper", "two_stage": true, "max_evaluations": 200})";
  const Problem problem = glossyFileProblem(optimizer, dir);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 2;
  StageCheckpointing checkpointing;
  checkpointing.path = dir / "checkpoint.json";
  REQUIRE(runFastStage(problem, settings, {}, checkpointing).has_value());
  const nlohmann::json saved = nlohmann::json::parse(readFile(checkpointing.path));
  REQUIRE(saved["stage"] == "fast");
  const DesignSettings resumed = designSettingsFromProblem(problem);
  CHECK_NOTHROW(checkStageCheckpoint(saved, problem, resumed, "checkpoint.json"));
  nlohmann::json slow = saved;
  slow["wall_seconds"] = 1e12;
  CHECK_THROWS_WITH(checkStageCheckpoint(slow, problem, resumed, "checkpoint.json"),
                    doctest::Contains("checkpoint.json: key 'wall_seconds': must be at most 1e+08 s"));
  // The target file changed under its name (the problem's text the same).
  std::ofstream(dir / "glossy.cgamma", std::ios::app) << "\n";
  const Problem changed = glossyFileProblem(optimizer, dir, false);
  CHECK_THROWS_WITH(checkStageCheckpoint(saved, changed, resumed, "checkpoint.json"),
                    doctest::Contains("checkpoint.json: key 'inputs_digest': a file the problem refers to changed since "
                                      "the run this checkpoint continues (target.file 'glossy.cgamma')"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("with the rotational average the corrected target holds the C-averaged traced error at the design") {
  // The rounds take F_fast(x) from the search's own evaluator options: one triangle per orbit
  // and C averages. Against the corrected target, averaged over C as that evaluator keeps it,
  // the fast error at x is the traced error of the C averages.
  const Problem problem = parseProblem(R"({"name": "round", "border": {"type": "circle", "radius_mm": 80, "segments": 48},
    "case_height_mm": 60, "grid": {"nx": 8, "ny": 8, "max_nx": 8, "max_ny": 8}, "symmetry": "rotational",
    "lamp": {"position_mm": [0, 0, 15]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "sphere", "centre_mm": [0, 0, 0], "radius_mm": 60},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 15], "focal_length_mm": 25}, "rays": 200000, "seed": 3},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "trace", "rays": 2000, "batches": 4, "fast_rotational_average": true}})",
                                       "round.json", ".");
  const CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 2, SimulationMethod::Trace);
  const Lamp lamp = lampFromProblem(problem);
  const Material material = materialFromProblem(problem);
  std::vector<std::string> warnings;
  const ReflectorSurface sphere = surfaceFromShape(problem, problem.start, {8, 8}, warnings);
  EvaluatorOptions tracedOptions;
  tracedOptions.method = SimulationMethod::Trace;
  tracedOptions.threads = 2;
  Evaluator traced(lamp, material, target, problem.caseHeightMm, tracedOptions);
  traced.setLattice(sphere.lattice());
  const Evaluation measured = traced.evaluateHeights(sphere.heights(), 200000, 5);
  DesignSettings fast = designSettingsFromProblem(problem);
  fast.method = SimulationMethod::Fast;
  const EvaluatorOptions options = designEvaluatorOptions(problem, fast, lamp);
  REQUIRE(options.fast.rotationalSymmetry);
  Evaluator model(lamp, material, target, problem.caseHeightMm, options);
  model.setLattice(sphere.lattice());
  const Evaluation modelled = model.evaluateHeights(sphere.heights(), 0, 0);
  Evaluator search(lamp, material, correctedTarget(target, measured.farField, modelled.farField), problem.caseHeightMm, options);
  search.setLattice(sphere.lattice());
  const double atDesign = search.evaluateHeights(sphere.heights(), 0, 0).error2;
  const double averagedTraced = error2(averagedOverC(measured.farField), averagedOverC(target));
  // (Up to the small C ripple the one-orbit far field keeps, 3 cd of ~10⁴ here: its average,
  // not itself, is what the search's target is.)
  CHECK(atDesign == doctest::Approx(averagedTraced).epsilon(1e-4));
  CHECK(averagedTraced < measured.error2);  // the C ripple of the trace is not in it
}

TEST_CASE("the start as measured is the start shape symmetrized within the case and, under max_slope_deg, limited") {
  // The 30 mm plane meets the border at 0 over half a cell: its edge faces stand at 31-50 deg.
  Problem problem = smallTracedProblem("{}");
  std::vector<std::string> warnings;
  const ReflectorSurface shape = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
  const ParameterMap map(shape.lattice(), problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
  const std::vector<double> symmetric = map.symmetrizeWithin(shape.heights(), 0.0, problem.caseHeightMm);
  const ReflectorSurface unlimited = measuredStartSurface(problem);
  CHECK(unlimited.heights() == symmetric);
  REQUIRE(steepestFaceDeg(unlimited, unlimited.heights()) > 20.0);

  problem.maxSlopeDeg = 20.0;
  const ReflectorSurface limited = measuredStartSurface(problem);
  CHECK(limited.heights() == limitSlopes(shape, symmetric, 20.0, map.equalHeightGroups()));
  // … and still the symmetry's: mirror images at one height (the repair alone, face by face, is not).
  for (const auto& group : map.equalHeightGroups())
    for (std::size_t i : group) CHECK(limited.heights()[i] == limited.heights()[group.front()]);
  CHECK(steepestFaceDeg(limited, limited.heights()) <= 20.0 + 1e-9);
  // What the design's report calls its initial error is that surface's.
  const CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 2, SimulationMethod::Fast);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Fast;
  settings.optimizer.maxEvaluations = 1;
  Designer designer(problem, target, settings);
  runDesignerToEnd(designer);
  const DesignMeasurement measured = measureDesign(problem, target, designer, settings);
  EvaluatorOptions options;  // as measureDesign's, without the limit: the heights are limited already
  options.method = SimulationMethod::Fast;
  options.fast = fastOptionsFromProblem(problem);
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, options);
  evaluator.setLattice(limited.lattice());
  CHECK(measured.initial.errorUsed == doctest::Approx(evaluator.evaluateHeights(limited.heights(), 0, 1).errorUsed).epsilon(1e-12));
  CHECK(measured.initial.errorUsed != doctest::Approx(evaluator.evaluateHeights(unlimited.heights(), 0, 1).errorUsed).epsilon(1e-3));
}

TEST_CASE("a stop signal is recorded under the guard; a second one ends the process at once with 128 + its number") {
  // In a child process: raise() runs the handler before it returns.
  auto child = [](int signals, int signal) {
    const pid_t pid = fork();
    if (pid == 0) {
      StopSignalGuard guard;
      for (int k = 0; k < signals; ++k) {
        if (k > 0) usleep(600'000);  // (sooner it is the first delivered twice, as GNU timeout does)
        std::raise(signal);
      }
      // One signal: recorded, the process goes on (the command exits 128 + it after its outputs).
      std::_Exit(stopSignalReceived() && stopSignalNumber() == signal ? 7 : 8);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  CHECK(child(1, SIGINT) == 7);
  CHECK(child(1, SIGTERM) == 7);
  CHECK(child(2, SIGINT) == 130);  // (the second was ignored: a stuck stop could not be interrupted)
  CHECK(child(2, SIGTERM) == 143);
  // Twice at once (timeout signals the command and its process group): one request.
  const pid_t pid = fork();
  if (pid == 0) {
    StopSignalGuard guard;
    std::raise(SIGTERM);
    std::raise(SIGTERM);
    std::_Exit(stopSignalNumber() == SIGTERM ? 7 : 8);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 7);
  // Without a guard the number is the last guarded run's: a new guard starts at 0.
  { StopSignalGuard guard; CHECK(stopSignalNumber() == 0); }
}

TEST_CASE("the optimizer keys a run's algorithm and method do not act on are named, and only those") {
  auto spec = [](const std::string& block) {
    Problem problem = smallTracedProblem(block);
    return std::make_pair(problem.optimizer, problem.optimizerSpec);
  };
  {
    // Continuation's fast-search keys under the paper's search: named, in the order listed.
    auto [block, s] = spec(R"({"algorithm": "paper", "scan_mm": 4, "hop_mm": 3})");
    const std::optional<std::string> note = optimizerKeysNotActing(block, s, SimulationMethod::Fast);
    REQUIRE(note);
    CHECK(*note == "keys 'optimizer.hop_mm' and 'optimizer.scan_mm' act in continuation's fast search only (a fast run, "
                   "or a two-stage run's fast stage): this paper fast run ignores them");
    CHECK_FALSE(optimizerKeysNotActing(block, s, SimulationMethod::Trace) == std::nullopt);
  }
  {
    // Under continuation: fast, or traced in two stages, they act; one-stage traced they do not.
    auto [block, s] = spec(R"({"algorithm": "continuation", "restart_hops": 2, "fast_search": "cmaes"})");
    CHECK(optimizerKeysNotActing(block, s, SimulationMethod::Fast) == std::nullopt);
    CHECK(optimizerKeysNotActing(block, s, SimulationMethod::Trace) == std::nullopt);  // (two stages by default)
    s.twoStage = false;
    const std::optional<std::string> note = optimizerKeysNotActing(block, s, SimulationMethod::Trace);
    REQUIRE(note);
    CHECK(note->find("keys 'optimizer.restart_hops' and 'optimizer.fast_search' act") == 0);
    CHECK(note->find("this continuation one-stage traced run ignores them") != std::string::npos);
  }
  {
    // The brute force's keys under another algorithm, beside a continuation key: both groups, one note.
    auto [block, s] = spec(R"({"algorithm": "lm", "family_budget": 30, "max_steps": 1, "common_random_numbers": false, "scan_mm": 0})");
    const std::optional<std::string> note = optimizerKeysNotActing(block, s, SimulationMethod::Fast);
    REQUIRE(note);
    CHECK(*note == "key 'optimizer.scan_mm' acts in continuation's fast search only (a fast run, or a two-stage run's fast "
                   "stage): this lm fast run ignores it; keys 'optimizer.max_steps', 'optimizer.family_budget' and "
                   "'optimizer.common_random_numbers' act in the paper's brute-force passes only (algorithm \"paper\"): "
                   "this lm fast run ignores them");
  }
  {
    // The paper's own keys under the paper's search, and keys every algorithm reads: nothing to say.
    auto [block, s] = spec(R"({"algorithm": "paper", "family_budget": 30, "step_mm": 1, "epsilon_mm": 4, "vertices_added": 1})");
    CHECK(optimizerKeysNotActing(block, s, SimulationMethod::Trace) == std::nullopt);
    auto [plain, p] = spec(R"({"algorithm": "cmaes"})");
    CHECK(optimizerKeysNotActing(plain, p, SimulationMethod::Fast) == std::nullopt);
  }
}
