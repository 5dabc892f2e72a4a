#include "optimize/design.h"

#include <doctest/doctest.h>

#include <limits>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <set>
#include <thread>

#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/file_io.h"
#include "optimize/mapped_start.h"
#include "photometry/cgamma_format.h"
#include "test_problem.h"
#include "test_support.h"
#include "trace/light_tracer.h"

using namespace reflector;

namespace {
const std::vector<double> kKnown{36, 28, 33, 25};

// A resumed run ended where the uninterrupted one did.
void checkSameEnd(const Designer& whole, const Designer& resumed) {
  DesignSnapshot a = whole.snapshot(), b = resumed.snapshot();
  CHECK(a.finishReason == b.finishReason);
  CHECK(a.pass == b.pass);
  CHECK(a.evaluations == b.evaluations);
  CHECK(a.rays == b.rays);
  CHECK(a.nx == b.nx);
  CHECK(a.errorUsed == b.errorUsed);
  CHECK(a.levels.size() == b.levels.size());
  CHECK(whole.bestErrorUsed() == resumed.bestErrorUsed());
  CHECK(whole.heights() == resumed.heights());
}

// The paraboloid several tests design for: focus at (0, 0, 10) mm, focal length 48 mm.
ShapeSpec paraboloidShape() { return test::paraboloid48(); }

// Continuation on 4 × 8 towards the paper-B trough, 3 000 evaluations: the conic start's grid
// and part of its heats (a deterministic cut), then passes.
std::pair<Problem, CGammaMatrix> troughContinuation() {
  Problem problem =
      test::smallProblem(R"({"algorithm": "continuation", "max_evaluations": 3000, "tolerance_relative": 0})", 4, 8);
  CGammaMatrix target = test::farFieldOfShape(problem, test::paperBTrough(), {4, 8});
  return {std::move(problem), std::move(target)};
}

std::vector<double> parametersOf(const Problem& problem, const Designer& designer) {
  Lattice lattice = designer.lattice();
  return ParameterMap(lattice, problem.symmetry).parametersFromHeights(designer.heights());
}

// The far field of the lattice reflector with these parameters as the paper makes a target:
// traced with 2 M rays (seed 77).
CGammaMatrix tracedFarFieldOf(const Problem& problem, const std::vector<double>& parameters, const EvaluatorOptions& traced) {
  const Lattice lattice = problem.lattice();
  const ParameterMap map(lattice, problem.symmetry);
  Evaluator maker(lampFromProblem(problem), materialFromProblem(problem), test::farFieldOfParameters(problem, kKnown),
                  problem.caseHeightMm, traced);
  maker.setLattice(lattice);
  return maker.evaluateHeights(map.heightsFromParameters(parameters), 2000000, 77).farField;
}

// A rotational problem: an 80 mm circle, the lamp 10 mm up on its axis, a 40 mm paraboloid
// target, fast method; lattices 4 × 4 up to maxN × maxN; optimizer: the block's JSON members.
Problem roundProblem(int maxN, const std::string& optimizer) {
  const std::string n = std::to_string(maxN);
  return parseProblem(R"({"name": "round", "border": {"type": "circle", "radius_mm": 80, "segments": 32},
    "case_height_mm": 50, "grid": {"nx": 4, "ny": 4, "max_nx": )" + n + R"(, "max_ny": )" + n + R"(}, "symmetry": "rotational",
    "lamp": {"position_mm": [0, 0, 10]}, "start": {"shape": "plane", "height_mm": 25},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 40}},
    "target_grid": {"c_count": 8, "gamma_count": 13}, "simulation": {"method": "fast"},
    "optimizer": )" + test::paperUnlessNamed("{" + optimizer + "}") + R"(})",
                      "round.json", ".");
}
}  // namespace

TEST_CASE("the paper's optimizer recovers a 4-parameter target from a nearby start") {
  // Start 30 mm everywhere: 6, 2, 3 and 5 mm from the known parameters.
  Problem problem = test::smallProblem(R"({"step_mm": 2, "max_steps": 2, "family_budget": 625, "tolerance_relative": 1e-3})");
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.state == DesignSnapshot::State::Finished);
  CHECK(snapshot.errorUsed <= 1e-3 * snapshot.initialError);
  std::vector<double> found = parametersOf(problem, designer);
  for (std::size_t j = 0; j < kKnown.size(); ++j) CHECK(found[j] == doctest::Approx(kKnown[j]).epsilon(0.03));
  // The history records the initial evaluation and every pass, Error_used never rising.
  REQUIRE(snapshot.history.size() >= 2);
  for (std::size_t k = 1; k < snapshot.history.size(); ++k) {
    CHECK(snapshot.history[k].errorUsed <= snapshot.history[k - 1].errorUsed);
  }
}

TEST_CASE("traced, a pass is judged against its base at one ray count: the noise's bias at few rays is no gain") {
  // The start is the target's own reflector (the target traced with 2 M rays), so no pass can
  // gain beyond the noise. Error_2 reads high at few rays: the start measured at rays.start
  // against a pass measured at rays.max (16 x) read as a gain (and doubled the step).
  Problem problem = test::smallProblem(
      R"({"step_mm": 2, "max_steps": 1, "family_budget": 81, "max_evaluations": 400, "rays": {"start": 2000, "max": 32000}, "seed": 3, "tolerance_relative": 0})");
  EvaluatorOptions traced;
  traced.method = SimulationMethod::Trace;
  traced.threads = 2;
  const CGammaMatrix target = tracedFarFieldOf(problem, {30, 30, 30, 30}, traced);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Trace;
  settings.threads = 2;
  Designer designer(problem, target, settings);
  REQUIRE(designer.step());  // the initial evaluation, at rays.start
  designer.step();           // pass 1, its survivors filtered up to rays.max
  const DesignSnapshot snapshot = designer.snapshot();
  REQUIRE(snapshot.history.size() >= 2);
  const DesignHistoryEntry& pass = snapshot.history[1];
  INFO(pass.event << ": " << snapshot.history[0].errorUsed << " +- " << snapshot.history[0].bar << " -> " << pass.errorUsed
                  << " +- " << pass.bar);
  CHECK(pass.event != "improved");
  CHECK(pass.event != "step doubled");
}

TEST_CASE("traced, the comparison at one ray count keeps to the evaluation and ray budgets") {
  // The measurement again at the other's ray count is one more evaluation: at a budget's end it
  // is not made (a pass the evaluation budget cut ended 2 past it, helper-70).
  for (const char* budget : {R"("max_evaluations": 60)", R"("max_evaluations": 125)", R"("max_rays": 600000, "max_evaluations": 100000)"}) {
    CAPTURE(budget);
    Problem problem = test::smallProblem(std::string(R"({"family_budget": 25, "rays": {"start": 2000, "max": 32000}, "seed": 4, "tolerance_relative": 0, )") +
                                         budget + "}", 4, 8);
    DesignSettings settings = designSettingsFromProblem(problem);
    settings.method = SimulationMethod::Trace;
    settings.threads = 2;
    Designer designer(problem, test::farFieldOfParameters(problem, kKnown), settings);
    designer.run();
    const DesignSnapshot snapshot = designer.snapshot();
    INFO(snapshot.finishReason << ", " << snapshot.evaluations << " evaluations, " << snapshot.rays << " rays");
    if (settings.optimizer.maxRays > 0) {
      CHECK(snapshot.rays <= settings.optimizer.maxRays + 32000);  // a filtering round's last evaluation may pass it
    } else {
      CHECK(snapshot.evaluations <= settings.optimizer.maxEvaluations);
    }
  }
}

TEST_CASE("traced, the paper's optimizer recovers a 4-parameter target to within the noise from a nearby start") {
  // The target as the paper makes it: the known reflector traced with many rays. The search
  // sees it through 4 000–64 000-ray evaluations (bars of a few per cent): the noise-aware
  // filter, the survivors' mean and "gained beyond the noise" all take part. Done means the
  // design's traced error is the known reflector's own to within their bars, and its
  // parameters near the known ones.
  Problem problem = test::smallProblem(
      R"({"step_mm": 2, "max_steps": 2, "family_budget": 81, "max_evaluations": 2500, "rays": {"start": 8000, "max": 128000}, "seed": 5, "tolerance_relative": 0})");
  EvaluatorOptions traced;
  traced.method = SimulationMethod::Trace;
  traced.batches = 8;
  traced.threads = 2;
  const Lattice lattice = problem.lattice();
  const ParameterMap map(lattice, problem.symmetry);
  const CGammaMatrix target = tracedFarFieldOf(problem, kKnown, traced);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Trace;
  settings.threads = 2;
  Designer designer(problem, target, settings);
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  // Both judged alike, with fresh seeds: the design and the known reflector at 256 000 rays.
  Evaluator judge(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, traced);
  judge.setLattice(lattice);
  const Evaluation atKnown = judge.evaluateHeights(map.heightsFromParameters(kKnown), 256000, 901);
  const Evaluation atDesign = judge.evaluateHeights(designer.heights(), 256000, 901);
  const Evaluation atStart = judge.evaluateHeights(map.heightsFromParameters({30, 30, 30, 30}), 256000, 901);
  MESSAGE("traced 4-parameter recovery: start " << atStart.errorUsed << ", design " << atDesign.errorUsed << " +- " << atDesign.bar
                                               << ", known " << atKnown.errorUsed << " +- " << atKnown.bar);
  CHECK(atDesign.errorUsed <= atKnown.errorUsed + 3.0 * (atDesign.bar + atKnown.bar));
  CHECK(atDesign.errorUsed < 0.2 * atStart.errorUsed);
  const std::vector<double> found = parametersOf(problem, designer);
  MESSAGE("found " << found[0] << " " << found[1] << " " << found[2] << " " << found[3] << " evaluations " << snapshot.evaluations << " rays " << snapshot.rays);
  for (std::size_t j = 0; j < kKnown.size(); ++j) CHECK(std::abs(found[j] - kKnown[j]) < 1.5);
}

TEST_CASE("lm, Levenberg–Marquardt on the residuals, recovers the 4-parameter target in far fewer evaluations than the paper's") {
  Problem paper = test::smallProblem(R"({"step_mm": 2, "max_steps": 2, "family_budget": 625, "tolerance_relative": 1e-3})");
  Problem lm = test::smallProblem(R"({"algorithm": "lm", "tolerance_relative": 1e-3})");
  Designer a(paper, test::farFieldOfParameters(paper, kKnown), designSettingsFromProblem(paper));
  Designer b(lm, test::farFieldOfParameters(lm, kKnown), designSettingsFromProblem(lm));
  a.run();
  b.run();
  const DesignSnapshot sa = a.snapshot(), sb = b.snapshot();
  INFO(sb.finishReason);
  CHECK(sb.finishReason == "tolerance reached");
  CHECK(sb.errorUsed <= 1e-3 * sb.initialError);
  std::vector<double> found = parametersOf(lm, b);
  for (std::size_t j = 0; j < kKnown.size(); ++j) CHECK(found[j] == doctest::Approx(kKnown[j]).epsilon(0.03));
  CHECK(5 * sb.evaluations < sa.evaluations);
  MESSAGE("4-parameter target: lm " << sb.evaluations << " evaluations, paper " << sa.evaluations);
  // Traced, its differences step by the pass's step under the pass's seed: it gains about what
  // the paper's brute force gains with the same budget (0.86 and 0.85 of the start).
  Problem traced = test::smallProblem(R"({"algorithm": "lm", "max_evaluations": 300, "tolerance_relative": 0})");
  DesignSettings settings = designSettingsFromProblem(traced);
  settings.method = SimulationMethod::Trace;
  Designer c(traced, test::farFieldOfParameters(traced, kKnown), settings);
  c.run();
  CHECK(c.snapshot().errorUsed < 0.9 * c.snapshot().initialError);
  CHECK(c.snapshot().evaluations <= 300 + 64);
}

TEST_CASE("every optimizer keeps the surface in the case through the penalty") {
  // The target reflector touches the case top. Heights above it simulate as the top (the
  // simulator clamps them), so nothing but the penalty keeps an unbounded method (paper, praxis,
  // sbplx, annealing, cmaes) from drifting past it on that plateau; bobyqa, lbfgs and lm hold
  // bounds themselves, and so does continuation here (the fast method: its Levenberg–Marquardt
  // passes; traced it runs CMA-ES, unbounded). (alternatives_test.cpp shows the penalty is what
  // holds the unbounded ones, traced continuation's CMA-ES included, with a control run without it.)
  for (const char* algorithm : {"paper", "praxis", "sbplx", "bobyqa", "annealing", "cmaes", "lbfgs", "lm", "continuation"}) {
    CAPTURE(algorithm);
    Problem problem = test::smallProblem(std::string(R"({"algorithm": ")") + algorithm +
                                         R"(", "max_evaluations": 400, "step_mm": 4, "tolerance_relative": 0})");
    Designer designer(problem, test::farFieldOfParameters(problem, {60, 60, 60, 60}), designSettingsFromProblem(problem));
    designer.run();
    DesignSnapshot snapshot = designer.snapshot();
    CHECK(snapshot.errorUsed < snapshot.initialError);
    CHECK(snapshot.evaluations <= 400 + 64);  // a pass ends at the budget (its Status moves may pass it)
    for (double h : designer.heights()) {
      CHECK(h >= -0.05);
      CHECK(h <= 60.05);
    }
  }
}

TEST_CASE("a run resumed from its checkpoint ends where the uninterrupted run ends") {
  // Traced, so seeds matter; a 4 × 8 finest lattice so vertices are added and resolution doubles.
  std::string optimizer =
      R"({"max_evaluations": 220, "family_budget": 30, "rays": {"start": 2000, "max": 8000}, "seed": 11, "smoothing_deg": 6})";
  Problem problem = test::smallProblem(optimizer, 4, 8);
  CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Trace;
  settings.threads = 2;

  Designer whole(problem, target, settings);
  const auto wholeBegin = std::chrono::steady_clock::now();
  whole.run();
  const double wholeMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wholeBegin).count();

  Designer first(problem, target, settings);
  REQUIRE(first.step());  // the initial evaluation
  REQUIRE(first.step());  // pass 1
  nlohmann::json checkpoint = nlohmann::json::parse(first.checkpoint().dump());
  Designer resumed(problem, target, settings);
  resumed.restore(checkpoint, "checkpoint.json");
  resumed.run();

  checkSameEnd(whole, resumed);

  // Resumed after each pass of a longer run, and so after vertex additions (whose base is
  // measured at rays.start, the next pass's result at up to rays.max: the checkpoint keeps the
  // base's ray count, which the comparison reads; without it the resumed run skipped a
  // measurement the uninterrupted one did, helper-70).
  {
    Problem longer = test::smallProblem(
        R"({"max_evaluations": 700, "family_budget": 30, "rays": {"start": 2000, "max": 8000}, "seed": 11, "smoothing_deg": 6})", 4, 8);
    DesignSettings longSettings = designSettingsFromProblem(longer);
    longSettings.method = SimulationMethod::Trace;
    longSettings.threads = 2;
    Designer long_(longer, target, longSettings);
    long_.run();
    int added = 0;
    for (const auto& entry : long_.snapshot().history) added += entry.event == "vertices added" || entry.event == "resolution doubled";
    REQUIRE(added >= 1);
    const int passes = long_.snapshot().pass;
    for (int resumeAfter = 1; resumeAfter < passes; ++resumeAfter) {
      CAPTURE(resumeAfter);
      Designer part(longer, target, longSettings);
      for (int k = 0; k <= resumeAfter; ++k) REQUIRE(part.step());
      Designer again(longer, target, longSettings);
      again.restore(nlohmann::json::parse(part.checkpoint().dump()), "checkpoint.json");
      again.run();
      checkSameEnd(long_, again);
    }
  }

  // Stopped while its passes run (as Ctrl-C stops it), at 10 %, 35 % and 70 % of the
  // uninterrupted run's time (~120 ms here; relative, so a faster or a loaded machine stops it
  // alike): a pass the stop cuts is dropped with its evaluations and rays, and the run resumed
  // from the checkpoint the stop left ends where the uninterrupted one does (its rays included).
  // (A stop that comes after the run has ended by itself stops nothing; the early ones do.)
  int stoppedEarly = 0;
  for (double share : {0.1, 0.35, 0.7}) {
    CAPTURE(share);
    Designer cut(problem, target, settings);
    REQUIRE(cut.step());  // the initial evaluation
    const std::uint64_t raysAtStart = cut.snapshot().rays;
    const auto delay = std::chrono::microseconds(static_cast<long>(1000.0 * share * wholeMs));
    std::thread stopper([&cut, delay] {
      std::this_thread::sleep_for(delay);
      cut.stop();
    });
    while (cut.step()) {
    }
    stopper.join();
    const DesignSnapshot stopped = cut.snapshot();
    if (stopped.finishReason == "stopped") {
      CHECK(stopped.pass < whole.snapshot().pass);
      ++stoppedEarly;
    }
    const nlohmann::json left = nlohmann::json::parse(cut.checkpoint().dump());
    // The checkpoint's counters are the kept passes': the initial evaluation's rays at least.
    CHECK(left.at("rays").get<std::uint64_t>() >= raysAtStart);
    Designer again(problem, target, settings);
    again.restore(left, "checkpoint.json");
    again.run();
    checkSameEnd(whole, again);
  }
  CHECK(stoppedEarly >= 2);
}

TEST_CASE("a designer's passes run in an arena of its threads: --threads N uses at most N") {
  // The fast evaluations spread their triangle blocks over the caller's arena and the parallel
  // evaluations over its threads: without an arena of their own, --threads 2 on a 64-core
  // machine would use 64. What the passes see (their listener runs inside the step):
  for (int threads : {0, 1, 3}) {
    CAPTURE(threads);
    Problem problem = test::smallProblem(R"({"algorithm": "continuation", "conic_start": false, "max_evaluations": 300})");
    DesignSettings settings = designSettingsFromProblem(problem);
    settings.threads = threads;
    Designer designer(problem, test::farFieldOfParameters(problem, kKnown), settings);
    std::set<int> seen;
    designer.setPassListener([&seen](const DesignSnapshot&) { seen.insert(tbb::this_task_arena::max_concurrency()); });
    designer.run();
    REQUIRE(seen.size() == 1);
    CHECK(*seen.begin() == (threads > 0 ? threads : defaultThreadCount()));
  }
}

TEST_CASE("the designer hands optimizer.common_random_numbers to the paper's search") {
  // Traced, one pass each: with common random numbers the family is judged under one seed,
  // without under one per member, so the same pass measures other errors (deterministic runs:
  // equal figures would mean the option never reached the search). One ray count throughout,
  // so that the pass's own measurement is the one the history shows (at two, the designer
  // measures base and result again under one seed to compare them).
  auto firstPass = [](const char* common) {
    Problem problem = test::smallProblem(std::string(R"({"max_evaluations": 100, "family_budget": 25, "rays": {"start": 2000, "max": 2000}, "seed": 4, "common_random_numbers": )") +
                                         common + "}");
    DesignSettings settings = designSettingsFromProblem(problem);
    settings.method = SimulationMethod::Trace;
    settings.threads = 2;
    Designer designer(problem, test::farFieldOfParameters(problem, kKnown), settings);
    REQUIRE(designer.step());  // the initial evaluation (one seed either way)
    designer.step();           // pass 1
    const DesignSnapshot snapshot = designer.snapshot();
    REQUIRE(snapshot.history.size() >= 2);
    return std::pair{snapshot.history.front().errorUsed, snapshot.history[1].errorUsed};
  };
  const auto [initialCommon, passCommon] = firstPass("true");
  const auto [initialOwn, passOwn] = firstPass("false");
  CHECK(initialCommon == initialOwn);
  CHECK(passCommon != passOwn);
}

TEST_CASE("a run that ended on its evaluation budget, resumed with a larger one, goes on; with the same one it ends at once") {
  Problem problem = test::smallProblem(R"({"max_evaluations": 150, "family_budget": 30, "tolerance_relative": 0})", 4, 8);
  CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  DesignSettings settings = designSettingsFromProblem(problem);
  Designer first(problem, target, settings);
  first.run();
  REQUIRE(first.snapshot().finishReason == "evaluation budget spent");
  const nlohmann::json checkpoint = nlohmann::json::parse(first.checkpoint().dump());
  const std::uint64_t spent = first.snapshot().evaluations;

  Designer same(problem, target, settings);
  same.restore(checkpoint, "checkpoint.json");
  same.run();
  CHECK(same.snapshot().finishReason == "evaluation budget spent");
  CHECK(same.snapshot().evaluations == spent);
  CHECK(same.snapshot().errorUsed == first.snapshot().errorUsed);

  // (It read "evaluation budget spent" at the first run's count and did nothing.)
  DesignSettings more = settings;
  more.optimizer.maxEvaluations = 600;
  Designer longer(problem, target, more);
  longer.restore(checkpoint, "checkpoint.json");
  longer.run();
  CHECK(longer.snapshot().evaluations > spent + 100);
  CHECK(longer.snapshot().errorUsed < first.snapshot().errorUsed);
}

TEST_CASE("a resumed run that does the cut stage whole drops the cut stage's best and ends where the uninterrupted run ends") {
  // The checkpoint of a run the clock cut in a pass holds that pass's best candidate (the cut
  // run's design). Resumed with time to spare, the pass is redone whole, and what the
  // uninterrupted run hands out never held that surface (a pass goes on from its survivors'
  // mean): the resumed run must not hand it out either. (CI: 234.6 against 247.0, heights
  // differing, in design_command_test's resume test.) Here the cut best is written into the
  // checkpoint of pass 1, with an error no surface of the run reaches.
  Problem problem = test::smallProblem(R"({"max_evaluations": 600, "family_budget": 30})", 4, 8);
  const CGammaMatrix target = test::farFieldOfShape(problem, test::paperBTrough(), {4, 8});
  Designer whole(problem, target, designSettingsFromProblem(problem));
  whole.run();
  REQUIRE(whole.bestErrorUsed() > 1e-6);  // (a target the run does not reach exactly)
  Designer first(problem, target, designSettingsFromProblem(problem));
  REQUIRE(first.step());  // the initial evaluation
  REQUIRE(first.step());  // pass 1
  nlohmann::json checkpoint = nlohmann::json::parse(first.checkpoint().dump());
  checkpoint["cut_best"]["nx"] = first.lattice().nx();
  checkpoint["cut_best"]["ny"] = first.lattice().ny();
  checkpoint["cut_best"]["heights"] = first.heights();
  checkpoint["cut_best"]["error_used"] = 1e-9;
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(nlohmann::json::parse(checkpoint.dump()), "checkpoint.json");
  REQUIRE(resumed.bestErrorUsed() == 1e-9);  // restored: the cut run's design
  resumed.run();
  checkSameEnd(whole, resumed);
  CHECK(resumed.heights() == whole.heights());
  CHECK(resumed.bestErrorUsed() == whole.bestErrorUsed());
}

TEST_CASE("a damaged checkpoint is refused naming its key and what is wrong with it") {
  Problem problem = test::smallProblem(R"({"max_evaluations": 400, "family_budget": 30})", 4, 8);
  const CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  Designer first(problem, target, designSettingsFromProblem(problem));
  REQUIRE(first.step());  // the initial evaluation
  REQUIRE(first.step());  // pass 1
  // A two-stage run's traced stage carries its fast stage: kept through a restore.
  FastStageRecord fast;
  fast.nx = 2;
  fast.ny = 4;
  fast.heights = std::vector<double>(problem.lattice(2, 4).pointCount(), 12.5);
  fast.finishReason = "time budget spent";
  fast.passes = 3;
  fast.evaluations = 1234;
  fast.wallSeconds = 2.5;
  fast.initialFastError = 700.0;
  fast.finalFastError = 14.5;
  fast.searchSeconds = 2.0;
  first.setFastStageRecord(fast);
  const nlohmann::json good = nlohmann::json::parse(first.checkpoint().dump());
  {
    Designer fine(problem, target, designSettingsFromProblem(problem));
    fine.restore(good, "checkpoint.json");
    CHECK(fine.heights() == first.heights());
    const nlohmann::json again = nlohmann::json::parse(fine.checkpoint().dump());
    CHECK(again["fast_stage"] == good["fast_stage"]);
    const std::optional<FastStageRecord> read = Designer::fastStageIn(good, problem, "checkpoint.json");
    REQUIRE(read);
    CHECK(read->heights == fast.heights);
    CHECK(read->evaluations == 1234);
    CHECK(read->finalFastError == 14.5);
    CHECK(read->finishReason == "time budget spent");
    // Another problem's checkpoint is named so before its fast stage is read (its heights, out of
    // this case, were the message).
    nlohmann::json other = good;
    other["problem"] = "other";
    other["fast_stage"]["heights"][0] = 1000.0;
    CHECK_THROWS_WITH(Designer::fastStageIn(other, problem, "checkpoint.json"),
                      doctest::Contains("checkpoint.json: key 'problem': belongs to problem 'other'"));
  }
  struct Damage {
    const char* pointer;  // a JSON pointer into the checkpoint
    nlohmann::json value;
    const char* message;  // what the message says after "checkpoint.json: "
  };
  const nlohmann::json removed = "(removed)";
  for (const Damage& damage : {
           Damage{"/step_mm", -2.0, "key 'step_mm': must be > 0"},
           Damage{"/step_mm", 0.0, "key 'step_mm': must be > 0"},
           Damage{"/evaluations", -1, "key 'evaluations': must be a whole number >= 0"},
           Damage{"/rays", "many", "key 'rays': must be a whole number >= 0"},
           Damage{"/seconds", nullptr, "key 'seconds': must be a number"},
           Damage{"/pass", 1.5, "key 'pass': must be a whole number"},
           Damage{"/nx", 5000, "key 'nx': must be in [1, 1024]"},
           Damage{"/initialized", 1, "key 'initialized': must be true or false"},
           Damage{"/surface_heights/3", "x", "key 'surface_heights[3]': must be a number"},
           Damage{"/surface_heights", nlohmann::json::array({1.0}), "key 'surface_heights': holds 1 heights for a "},
           Damage{"/exposed/0", 100000, "key 'exposed': names vertex 100000"},
           Damage{"/parameters", nlohmann::json::array(), "key 'parameters': holds 0 values for"},
           Damage{"/best/heights", nlohmann::json::array({1.0, 2.0}), "key 'best.heights': holds 2 heights"},
           Damage{"/best/error_used", "low", "key 'best.error_used': must be a number"},
           Damage{"/cut_best/error_used", -1.0, "key 'cut_best.error_used': must be at least 0"},
           Damage{"/far_field/0", std::numeric_limits<double>::infinity(), "key 'far_field[0]': must be a number"},  // (written as null)
           Damage{"/history/0/evaluations", -5, "key 'history[0].evaluations': must be a whole number >= 0"},
           Damage{"/history/1/event", 7, "key 'history[1].event': must be a string"},
           Damage{"/levels/0/nx", 0, "key 'levels[0].nx': must be in [1, 1024]"},
           Damage{"/levels/0/exposed/0", 5000, "key 'levels[0].exposed': names vertex 5000"},
           Damage{"/levels", 3, "key 'levels': must be an array"},
           Damage{"/format", "reflector design checkpoint 1", "key 'format': 'reflector design checkpoint 1' was written by another version"},
           Damage{"/problem", "other", "key 'problem': belongs to problem 'other'"},
           Damage{"/history", removed, "key 'history': is missing"},
           Damage{"/chains/best_parameters/0", nlohmann::json::array({1.0, "x"}), "key 'chains.best_parameters[0][1]': must be a number"},
           Damage{"/best/nx", 0, "key 'best.nx': must be in [1, 1024]"},
           Damage{"/history/0/ny", 0, "key 'history[0].ny': must be in [1, 1024]"},
           Damage{"/levels", nlohmann::json::array(), "key 'levels': is empty"},
           Damage{"/pass", 4000000000u, "key 'pass': must be in [0, 1000000000]"},
           Damage{"/exposed/0", 18446744073709551615u, "key 'exposed': names vertex 18446744073709551615"},
           Damage{"/fast_stage/heights", nlohmann::json::array({1.0}), "key 'fast_stage.heights': holds 1 heights for a 2 x 4 lattice"},
           Damage{"/fast_stage/heights/0", 1000.0, "key 'fast_stage.heights': holds a height outside the case"},
           Damage{"/fast_stage/nx", 0, "key 'fast_stage.nx': must be in [1, 1024]"},
           Damage{"/fast_stage/evaluations", -3, "key 'fast_stage.evaluations': must be a whole number"},
           Damage{"/fast_stage/final_fast_error", "x", "key 'fast_stage.final_fast_error': must be a number"},
           // Values no run writes (a run's heights stay within a fraction of a mm of the case
           // [0, 60], its clock below three years): once read as they stood.
           Damage{"/parameters/0", 1e9, "key 'parameters[0]': is 1e+09 mm, more than the case height outside the case [0, 60] mm"},
           Damage{"/surface_heights/2", -1e9, "key 'surface_heights[2]': is -1e+09 mm, more than the case height outside"},
           Damage{"/best/heights/1", 121.0, "key 'best.heights[1]': is 121 mm, more than the case height outside"},
           Damage{"/best/parameters/0", 1e9, "key 'best.parameters[0]': is 1e+09 mm"},
           Damage{"/chains/best_parameters/1/0", -61.0, "key 'chains.best_parameters[1][0]': is -61 mm"},
           Damage{"/seconds", 1e12, "key 'seconds': must be at most 1e+08 s"},
           Damage{"/history/1/seconds", 1e12, "key 'history[1].seconds': must be at most 1e+08 s"},
           Damage{"/fast_stage/wall_seconds", 1e9, "key 'fast_stage.wall_seconds': must be at most 1e+08 s"},
           // A history that does not count what the run did: restored as it stood until 2026-12-25.
           Damage{"/history/0/evaluations", 1000000000, "key 'history[0].evaluations': is 1000000000, more than the run's"},
           Damage{"/history/0/rays", 1000000000000, "key 'history[0].rays': is 1000000000000, more than the run's"},
           Damage{"/history/1/evaluations", 0, "key 'history[1].evaluations': is 0, fewer than the entry before's"},
           // Candela below 0 and no history at all: carried into the next checkpoint (helper-72).
           Damage{"/far_field/0", -1e9, "key 'far_field[0]': must be at least 0"},
           Damage{"/history", nlohmann::json::array(), "key 'history': is empty, but the run was initialized"},
       }) {
    const std::string pointer = damage.pointer;
    CAPTURE(pointer);
    nlohmann::json bad = good;
    if (damage.value == removed) {
      bad.erase(std::string(damage.pointer).substr(1));
    } else {
      bad[nlohmann::json::json_pointer(damage.pointer)] = damage.value;
    }
    Designer resumed(problem, target, designSettingsFromProblem(problem));
    try {
      // Through text, as a file is read (a parsed file holds whole numbers >= 0 as unsigned).
      resumed.restore(nlohmann::json::parse(bad.dump()), "checkpoint.json");
      FAIL("accepted");
    } catch (const InputError& e) {
      const std::string message = e.what();
      CAPTURE(message);
      CHECK(message.rfind(std::string("checkpoint.json: ") + damage.message, 0) == 0);
    }
  }
}

TEST_CASE("a checkpoint's heights may stray a little past the case, as the penalty lets a search, but not to 1e9") {
  Problem problem = test::smallProblem(R"({"max_evaluations": 400, "family_budget": 30})", 4, 8);
  const CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  Designer first(problem, target, designSettingsFromProblem(problem));
  REQUIRE(first.step());
  REQUIRE(first.step());
  const nlohmann::json good = nlohmann::json::parse(first.checkpoint().dump());
  // (The paper's searches are held in the case by the penalty, not by bounds: a kept pass can
  // leave a parameter a little past it.)
  nlohmann::json strayed = good;
  strayed["parameters"][0] = 60.4;
  strayed["parameters"][1] = -0.3;
  Designer fine(problem, target, designSettingsFromProblem(problem));
  CHECK_NOTHROW(fine.restore(nlohmann::json::parse(strayed.dump()), "checkpoint.json"));
  // The reviewer's damage: every parameter 1e9.
  nlohmann::json far = good;
  for (auto& value : far["parameters"]) value = 1e9;
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  CHECK_THROWS_WITH(resumed.restore(nlohmann::json::parse(far.dump()), "checkpoint.json"),
                    doctest::Contains("checkpoint.json: key 'parameters[0]': is 1e+09 mm"));
}

TEST_CASE("a traced run's checkpoint with fewer rays than evaluations is refused naming 'rays'; a fast run's traces none") {
  Problem problem = test::smallProblem(R"({"max_evaluations": 400, "family_budget": 8, "rays": {"start": 2000, "max": 8000}})");
  const CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  DesignSettings traced = designSettingsFromProblem(problem);
  traced.method = SimulationMethod::Trace;
  traced.threads = 2;
  Designer first(problem, target, traced);
  REQUIRE(first.step());  // the initial evaluation: 2 000 rays
  const nlohmann::json good = nlohmann::json::parse(first.checkpoint().dump());
  REQUIRE(good["evaluations"] == 1);
  REQUIRE(good["rays"] == 2000);
  {
    Designer fine(problem, target, traced);
    CHECK_NOTHROW(fine.restore(good, "checkpoint.json"));
  }
  nlohmann::json none = good;
  none["rays"] = 0;
  Designer resumed(problem, target, traced);
  CHECK_THROWS_WITH(resumed.restore(nlohmann::json::parse(none.dump()), "checkpoint.json"),
                    "checkpoint.json: key 'rays': is 0, fewer than the 1 evaluations of a traced run (each traces at least 2)");
  // The fast method's checkpoints hold 0 rays.
  Designer fast(problem, target, designSettingsFromProblem(problem));
  REQUIRE(fast.step());
  const nlohmann::json fastCheckpoint = nlohmann::json::parse(fast.checkpoint().dump());
  REQUIRE(fastCheckpoint["rays"] == 0);
  REQUIRE(fastCheckpoint["evaluations"].get<int>() > 0);
  Designer fastResumed(problem, target, designSettingsFromProblem(problem));
  CHECK_NOTHROW(fastResumed.restore(fastCheckpoint, "checkpoint.json"));
}

TEST_CASE("a checkpoint is resumed only with the files its problem refers to as they were, or from before it recorded them") {
  const std::filesystem::path dir = test::freshTempDir("design-inputs");
  std::filesystem::copy_file(test::sourceDir() / "assets" / "samples" / "downlight.cgamma", dir / "t.cgamma");
  const std::string text = R"({"name": "filed", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4}, "symmetry": "bilateral", "lamp": {"position_mm": [0, 0, 10]},
    "start": {"shape": "plane", "height_mm": 30}, "target": {"file": "t.cgamma"},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90}, "simulation": {"method": "fast"},
    "optimizer": {"algorithm": "paper", "max_evaluations": 100}})";
  const Problem problem = parseProblem(text, dir / "filed.json", dir);
  const CGammaMatrix target = targetDistribution(problem, targetGridFromProblem(problem), 1, SimulationMethod::Fast);
  Designer first(problem, target, designSettingsFromProblem(problem));
  REQUIRE(first.step());
  const nlohmann::json saved = nlohmann::json::parse(first.checkpoint().dump());
  {
    // The same file, read again.
    const Problem same = parseProblem(text, dir / "filed.json", dir);
    Designer resumed(same, target, designSettingsFromProblem(same));
    CHECK_NOTHROW(resumed.restore(saved, "checkpoint.json"));
  }
  // Another target under the same name: the problem's own text is as it was.
  std::ofstream(dir / "t.cgamma", std::ios::app) << "\n";
  const Problem changed = parseProblem(text, dir / "filed.json", dir);
  {
    Designer resumed(changed, target, designSettingsFromProblem(changed));
    CHECK_THROWS_WITH(resumed.restore(saved, "checkpoint.json"),
                      doctest::Contains("checkpoint.json: key 'inputs_digest': a file the problem refers to changed since "
                                          "the run this checkpoint continues (target.file 't.cgamma')"));
    CHECK_THROWS_WITH(Designer::fastStageIn(saved, changed, "checkpoint.json"), doctest::Contains("key 'inputs_digest'"));
  }
  // A checkpoint written before the digests were recorded: not checked.
  nlohmann::json older = saved;
  older.erase("inputs_digest");
  older.erase("input_digests");
  Designer resumed(changed, target, designSettingsFromProblem(changed));
  CHECK_NOTHROW(resumed.restore(older, "checkpoint.json"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a run on a worker thread pauses, publishes snapshots and stops on request") {
  Problem problem = test::smallProblem(R"({"tolerance_relative": 0, "max_evaluations": 1000000})", 8, 16);
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), designSettingsFromProblem(problem));
  designer.start();
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (designer.snapshot().pass < 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  designer.pause();
  DesignSnapshot snapshot = designer.snapshot();
  CHECK(snapshot.state == DesignSnapshot::State::Paused);
  CHECK(snapshot.pass >= 1);
  CHECK(snapshot.nx >= 2);
  CHECK(snapshot.heights.size() == static_cast<std::size_t>(snapshot.nx * snapshot.ny));
  CHECK(snapshot.farField.values.size() == 16u * 13u);
  designer.resume();
  designer.stop();
  designer.wait();
  CHECK(designer.finished());
  CHECK(designer.snapshot().finishReason == "stopped");
}

TEST_CASE("a paused run wakes for every resume and every stop (no lost wake-up)") {
  // The worker parks on a condition while paused; resume() and stop() set their flags and wake
  // it. A flag set outside the worker's mutex could slip between its check and its sleep: the
  // run stayed parked for good. Many short cycles against the worker, each bounded in time.
  Problem problem = test::smallProblem(R"({"tolerance_relative": 0, "max_evaluations": 1000000})", 2, 4);
  const CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  for (int cycle = 0; cycle < 40; ++cycle) {
    CAPTURE(cycle);
    Designer designer(problem, target, designSettingsFromProblem(problem));
    designer.pause();  // parked before its first step
    designer.start();
    for (int k = 0; k < 5; ++k) {
      designer.resume();
      designer.pause();
    }
    designer.stop();
    // Stopped while paused: the worker must wake and end (wait() would block for good).
    std::thread waiter([&designer] { designer.wait(); });
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!designer.finished() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    REQUIRE(designer.finished());
    waiter.join();
    CHECK(designer.snapshot().finishReason == "stopped");
  }
}

TEST_CASE("the design handed out is the best of every level, and rotational problems run too") {
  Problem problem = test::smallProblem(R"({"max_evaluations": 3000, "family_budget": 81, "tolerance_relative": 0})", 8, 16);
  CGammaMatrix target = test::farFieldOfParameters(problem, kKnown);
  Designer designer(problem, target, designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  double lowest = snapshot.history.front().errorUsed;
  for (const auto& entry : snapshot.history) lowest = std::min(lowest, entry.errorUsed);
  CHECK(designer.bestErrorUsed() == lowest);
  // The fast method is deterministic: the best heights measure exactly what was recorded.
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  evaluator.setLattice(designer.lattice());
  CHECK(evaluator.evaluateHeights(designer.heights(), 0, 1).errorUsed == doctest::Approx(lowest).epsilon(1e-9));

  Problem circle = roundProblem(8, R"("max_evaluations": 600, "tolerance_relative": 0)");
  Designer round(circle, targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast),
                 designSettingsFromProblem(circle));
  round.run();
  CHECK(round.bestErrorUsed() < round.snapshot().initialError);
  for (double h : round.heights()) CHECK(h <= 50.05);
}

TEST_CASE("continuation on a rotational problem scans and hops its profile's knots") {
  // A profile's knots have no lattice points: scans pair neighbouring knots, hops move a knot
  // and its neighbours (this crashed on indexing the lattice points until 2026-12-18).
  Problem circle = roundProblem(8, R"("algorithm": "continuation", "max_evaluations": 120000, "tolerance_relative": 0)");
  Designer round(circle, targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast),
                 designSettingsFromProblem(circle));
  round.run();
  const DesignSnapshot snapshot = round.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.finishReason == "evaluation budget spent");
  bool scanned = false, hopped = false;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    scanned = scanned || entry.event.rfind("scan", 0) == 0;
    hopped = hopped || entry.event.find("hop") != std::string::npos;
  }
  CHECK(scanned);
  CHECK(hopped);
  CHECK(round.bestErrorUsed() < 0.5 * snapshot.initialError);
  for (double h : round.heights()) CHECK(h <= 50.05);
}

TEST_CASE("graduated smoothing halves at every doubling and at the finest lattice until it is off") {
  Problem problem = test::smallProblem(R"({"smoothing_deg": 12, "max_passes_per_level": 2, "family_budget": 20})", 4, 8);
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.finishReason == "no vertex left to add at the finest lattice");
  REQUIRE(snapshot.history.size() >= 3);
  CHECK(snapshot.history.front().smoothingDeg == 12.0);
  bool doubled = false, halvedAtFinest = false;
  for (std::size_t k = 1; k < snapshot.history.size(); ++k) {
    const DesignHistoryEntry& entry = snapshot.history[k];
    CHECK(entry.smoothingDeg <= snapshot.history[k - 1].smoothingDeg);
    if (entry.event == "resolution doubled") {
      doubled = true;
      CHECK(entry.smoothingDeg == snapshot.history[k - 1].smoothingDeg / 2.0);
    }
    if (entry.event == "smoothing halved") halvedAtFinest = true;
  }
  CHECK(doubled);
  CHECK(halvedAtFinest);
  // It ends on the plain Error_2, and what is reported is always the plain Error_used.
  CHECK(snapshot.smoothingDeg == 0.0);
  CHECK(snapshot.searchError == doctest::Approx(snapshot.errorUsed));
  CHECK(snapshot.errorUsed < snapshot.initialError);
}

TEST_CASE("continuation runs its smoothing schedule at every level, every vertex exposed") {
  Problem problem = test::smallProblem(R"({"algorithm": "continuation", "conic_start": false, "max_evaluations": 40000, "tolerance_relative": 0})", 4, 8);
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  // smoothing_deg 0 means 20° for continuation; each pass under smoothing halves it (off below 1°).
  const std::vector<double> schedule{20, 10, 5, 2.5, 1.25, 0};
  REQUIRE(snapshot.history.size() >= schedule.size() + 1);
  for (std::size_t k = 0; k < schedule.size(); ++k) CHECK(snapshot.history[k].smoothingDeg == schedule[k]);
  bool doubled = false;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    if (entry.event != "resolution doubled") continue;
    doubled = true;
    CHECK(entry.nx == 4);
    CHECK(entry.exposed == 16u);         // every vertex of the 4 × 8 level
    CHECK(entry.smoothingDeg == 20.0);  // the schedule starts again
  }
  CHECK(doubled);
  CHECK(snapshot.errorUsed < snapshot.initialError);
}

TEST_CASE("continuation recovers a 4 x 8 target from the plane, where the paper's search stalls") {
  // A paraboloid with the lamp at its focus, sampled on the 4 × 8 lattice: from the 30 mm plane
  // the first few millimetres towards it raise Error_2 (the far fields do not overlap), so a
  // local search stops far away; the smoothed schedule can find the basin. Whether one run does
  // depends on its seed (measured, seeds 1–6 at 40 000 evaluations: 1 to 3 of 6 reach 1 %, the
  // others stop at 0.1–0.7; the conic start is what makes it reliable), so: one of four seeds.
  const std::string budget = R"("max_evaluations": 40000, "tolerance_relative": 0.01)";
  Problem paper = test::smallProblem("{" + budget + "}", 4, 8);
  const ShapeSpec paraboloid = paraboloidShape();
  CGammaMatrix target = test::farFieldOfShape(paper, paraboloid, {4, 8});
  Designer a(paper, target, designSettingsFromProblem(paper));
  a.run();
  const double initial = a.snapshot().initialError;
  double best = initial;
  for (int seed = 1; seed <= 4 && best > 0.05 * initial; ++seed) {
    Problem continuation = test::smallProblem(R"({"algorithm": "continuation", "conic_start": false, "seed": )" +
                                                  std::to_string(seed) + ", " + budget + "}",
                                              4, 8);
    Designer b(continuation, target, designSettingsFromProblem(continuation));
    b.run();
    CHECK(b.snapshot().initialError == doctest::Approx(initial));
    best = std::min(best, b.bestErrorUsed());
  }
  INFO("paper " << a.bestErrorUsed() / initial << ", continuation (best of the seeds run) " << best / initial);
  CHECK(best <= 0.05 * initial);
  CHECK(a.bestErrorUsed() > 0.2 * initial);
}

TEST_CASE("fast continuation's passes are Levenberg–Marquardt on the residuals: the target in far fewer evaluations than CMA-ES") {
  const CGammaMatrix target = test::farFieldOfParameters(test::smallProblem(), {52, 18, 44, 9});
  std::uint64_t evaluations[2] = {0, 0};
  double relative[2] = {1, 1};
  for (int k = 0; k < 2; ++k) {
    const std::string search = k == 0 ? "lm" : "cmaes";
    Problem problem = test::smallProblem(R"({"algorithm": "continuation", "conic_start": false, "fast_search": ")" + search +
                                         R"(", "max_evaluations": 200000, "tolerance_relative": 1e-4})");
    Designer designer(problem, target, designSettingsFromProblem(problem));
    designer.run();
    const DesignSnapshot snapshot = designer.snapshot();
    evaluations[k] = snapshot.evaluations;
    relative[k] = designer.bestErrorUsed() / snapshot.initialError;
    INFO(search << ": " << snapshot.finishReason);
    CHECK(snapshot.finishReason == "tolerance reached");
  }
  MESSAGE("to 1e-4 of the start: lm " << evaluations[0] << " evaluations, cmaes " << evaluations[1]);
  CHECK(relative[0] <= 1e-4);
  CHECK(5 * evaluations[0] < evaluations[1]);
}

TEST_CASE("continuation at the finest lattice restarts its schedule while a round still gains (hops off)") {
  Problem problem = test::smallProblem(
      R"({"algorithm": "continuation", "conic_start": false, "hop_mm": 0, "scan_mm": 0, "max_evaluations": 80000, "tolerance_relative": 0})");
  Designer designer(problem, test::farFieldOfParameters(problem, {52, 18, 44, 9}), designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  // The fast method is deterministic, so a restart's re-measured base is the round's result.
  double roundStart = snapshot.history.front().errorUsed;
  int restarts = 0;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    if (entry.event != "schedule restarted") continue;
    ++restarts;
    CHECK(entry.smoothingDeg == 20.0);
    CHECK(entry.errorUsed < (1.0 - 1e-3) * roundStart);  // the round before it gained
    roundStart = entry.errorUsed;
  }
  CHECK(restarts >= 1);
  if (snapshot.finishReason == "converged at the finest lattice (its last schedule gained nothing)") {
    CHECK(snapshot.history.back().errorUsed >= (1.0 - 1e-3) * roundStart);  // the last round gained nothing
  } else {
    CHECK(snapshot.finishReason == "evaluation budget spent");
  }
}

TEST_CASE("with hops off, a scan that finds nothing restarts the schedule while the round gained, and ends the run only when it did not") {
  // Scans on, the 2 × 4 lattice, a target out of its reach (the paraboloid sampled on 8 × 16): a
  // scan that found nothing used to end the run even when the round before it had still gained
  // (1302 → 1199 here), where without scans the schedule starts again.
  Problem problem = test::smallProblem(
      R"({"algorithm": "continuation", "conic_start": false, "hop_mm": 0, "max_evaluations": 80000, "tolerance_relative": 0})");
  Designer designer(problem, test::farFieldOfShape(problem, paraboloidShape(), {8, 16}), designSettingsFromProblem(problem));
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  double roundStart = snapshot.history.front().errorUsed;
  int fruitless = 0, restartedThere = 0;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    if (entry.event.rfind("resolution doubled", 0) == 0) roundStart = entry.errorUsed;
    if (entry.event.find("scan: nothing better") != std::string::npos) ++fruitless;
    if (entry.event.find("schedule restarted") == std::string::npos) continue;
    restartedThere += entry.event == "scan: nothing better; schedule restarted";
    CHECK(entry.smoothingDeg == 20.0);
    CHECK(entry.errorUsed < (1.0 - 1e-3) * roundStart);  // the round before it gained
    roundStart = entry.errorUsed;
  }
  CHECK(fruitless >= 1);
  CHECK(restartedThere >= 1);
  if (snapshot.finishReason == "converged at the finest lattice (its last schedule gained nothing)") {
    CHECK(snapshot.history.back().errorUsed >= (1.0 - 1e-3) * roundStart);  // the last round gained nothing
  } else {
    CHECK(snapshot.finishReason == "evaluation budget spent");
  }
}

TEST_CASE("continuation at the finest lattice hops from the best design, a neighbourhood at a time, until a budget ends it") {
  // The fast method: when a schedule's plain pass no longer gains, the next schedule starts at
  // 20° from the best design with a 3 × 3 neighbourhood of lattice points moved by hop_mm
  // (basin hopping) and ends after its first plain pass. The target (a paraboloid sampled on
  // 8 × 16) is out of the 4 × 8 lattice's reach, so only the budget ends the run. (Scans off:
  // the next test has them.)
  const std::string optimizer =
      R"({"algorithm": "continuation", "conic_start": false, "scan_mm": 0, "max_evaluations": 40000, "tolerance_relative": 0, "seed": 3})";
  Problem problem = test::smallProblem(optimizer, 4, 8);
  const ShapeSpec paraboloid = paraboloidShape();
  const CGammaMatrix target = test::farFieldOfShape(problem, paraboloid, {8, 16});
  Designer designer(problem, target, designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  CHECK(snapshot.finishReason == "evaluation budget spent");
  int hops = 0, hopsAboveTheBest = 0;
  double lowest = snapshot.history.front().errorUsed;
  for (std::size_t k = 0; k < snapshot.history.size(); ++k) {
    const DesignHistoryEntry& entry = snapshot.history[k];
    if (entry.event == "hop") {
      ++hops;
      // Moved away from the best seen before it (a 6 mm move of a neighbourhood of a design
      // near its basin's floor lands higher; a lucky hop may not, so most, not all).
      hopsAboveTheBest += entry.errorUsed > lowest;
      CHECK(entry.smoothingDeg == 20.0);
      CHECK(entry.nx == 4);  // at the finest lattice only
    }
    lowest = std::min(lowest, entry.errorUsed);
    if (entry.event != "hop") continue;
    CHECK(std::none_of(snapshot.history.begin() + static_cast<long>(k), snapshot.history.end(),
                       [](const DesignHistoryEntry& later) { return later.event == "schedule restarted"; }));
  }
  CHECK(hops >= 2);
  CHECK(2 * hopsAboveTheBest > hops);
  // The design is the best surface seen, hops or not (a hop's entry shows the moved surface, so
  // the best can be a pass result the history does not list).
  CHECK(designer.bestErrorUsed() <= lowest);

  // A hop moves the best design's heights in one neighbourhood only: after folding the mirror
  // (bilateral: row l and row 7 − l share a parameter), the moved points span at most 3 columns
  // and 3 rows.
  Designer first(problem, target, designSettingsFromProblem(problem));
  DesignSnapshot hopped;
  while (first.step()) {
    const DesignSnapshot now = first.snapshot();
    if (!now.history.empty() && now.history.back().event == "hop") {
      hopped = now;
      break;
    }
  }
  // The design (the best surface, the hop's base) is still the one before the hop.
  const std::vector<double> bestHeights = first.heights();
  REQUIRE(!hopped.heights.empty());
  // The hop's entry is the moved surface re-measured plain (its schedule starts at 20°, the
  // entry's figure is Error_used without the blur), not the best design's figure.
  Evaluator plain(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm);
  plain.setLattice(problem.lattice(4, 8));
  const double hopError = plain.evaluateHeights(hopped.heights, 0, 1).errorUsed;
  CHECK(hopped.history.back().errorUsed == doctest::Approx(hopError).epsilon(1e-12));
  CHECK(hopError != doctest::Approx(first.bestErrorUsed()).epsilon(1e-6));
  REQUIRE(hopped.heights.size() == bestHeights.size());
  int moved = 0, kLow = 4, kHigh = -1, lLow = 8, lHigh = -1;
  for (std::size_t i = 0; i < bestHeights.size(); ++i) {
    if (hopped.heights[i] == bestHeights[i]) continue;
    ++moved;
    const int k = static_cast<int>(i) % 4, l = std::min(static_cast<int>(i) / 4, 7 - static_cast<int>(i) / 4);
    kLow = std::min(kLow, k);
    kHigh = std::max(kHigh, k);
    lLow = std::min(lLow, l);
    lHigh = std::max(lHigh, l);
  }
  CHECK(moved >= 1);
  CHECK(moved < 32);
  CHECK(kHigh - kLow <= 2);
  CHECK(lHigh - lLow <= 2);

  // Resumed from a checkpoint taken after the first hop, it ends where the uninterrupted run ends.
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(nlohmann::json::parse(first.checkpoint().dump()), "checkpoint.json");
  resumed.run();
  checkSameEnd(designer, resumed);
  // Off: the run ends when a schedule gains nothing.
  Problem off = test::smallProblem(
      R"({"algorithm": "continuation", "conic_start": false, "hop_mm": 0, "scan_mm": 0, "max_evaluations": 40000, "tolerance_relative": 0, "seed": 3})",
      4, 8);
  Designer stops(off, target, designSettingsFromProblem(off));
  stops.run();
  for (const DesignHistoryEntry& entry : stops.snapshot().history) CHECK(entry.event != "hop");
}

TEST_CASE("continuation scans the best design one and two heights at a time before it hops") {
  // A reachable 4 × 8 target (the paraboloid sampled on 4 × 8) and a start that is the target
  // but for two neighbouring central vertices 6 mm too high, the schedule from σ = 1°: it ends
  // with the two 5.4 mm high and the others leaning to them (Error_used 168 cd·sr^½; the target
  // is reachable: 0). Hops off, so that scans alone can find it; the tolerance 1 cd·sr^½.
  const std::string common =
      R"("algorithm": "continuation", "conic_start": false, "hop_mm": 0, "tolerance_relative": 0, "tolerance_absolute": 1, "smoothing_deg": 1)";
  Problem scans = test::smallProblem("{" + common + R"(, "max_evaluations": 200000})", 4, 8);
  Problem off = test::smallProblem("{" + common + R"(, "max_evaluations": 200000, "scan_mm": 0})", 4, 8);
  const ShapeSpec paraboloid = paraboloidShape();
  const CGammaMatrix target = test::farFieldOfShape(scans, paraboloid, {4, 8});
  std::vector<std::string> warnings;
  const ReflectorSurface exact = surfaceFromShape(scans, paraboloid, {4, 8}, warnings);
  const ParameterMap map(exact.lattice(), scans.symmetry);
  std::vector<double> start = map.parametersFromHeights(exact.heights());
  REQUIRE(start.size() == 16u);
  start[13] += 6.0;  // row 3 (and 4), columns 1 and 2
  start[14] += 6.0;
  auto settingsOf = [&](const Problem& problem) {
    DesignSettings settings = designSettingsFromProblem(problem);
    settings.startLattice = exact.lattice();
    settings.startHeights = map.heightsFromParameters(start);
    return settings;
  };
  Designer stuck(off, target, settingsOf(off));
  stuck.run();
  Designer found(scans, target, settingsOf(scans));
  found.run();
  const DesignSnapshot s = stuck.snapshot(), f = found.snapshot();
  MESSAGE("scans off: " << s.finishReason << " at " << stuck.bestErrorUsed() << " cd·sr^½; on: " << f.finishReason
                        << " at " << found.bestErrorUsed() << ", " << f.evaluations << " evaluations");
  CHECK(s.finishReason == "converged at the finest lattice (its last schedule gained nothing)");
  CHECK(stuck.bestErrorUsed() > 100.0);
  CHECK(f.finishReason == "tolerance reached");
  CHECK(found.bestErrorUsed() <= 1.0);
  // Every scan: the base, each height at 0, 1, … 60 mm, and each of the 42 neighbouring pairs
  // (4 × 4 points, within one cell) offset by ±1 … ±12 mm alike and opposite.
  const std::uint64_t moves = 1 + 16 * 61 + 42 * 12 * 2 * 2;
  int scansRun = 0, gained = 0;
  double bestBefore = f.history.front().errorUsed, lastFruitless = 0;
  for (std::size_t k = 0; k < f.history.size(); ++k) {
    const DesignHistoryEntry& entry = f.history[k];
    if (entry.event.rfind("scan: ", 0) == 0) {
      ++scansRun;
      CHECK(entry.familySize == moves);
      CHECK(entry.smoothingDeg == 0.0);
      REQUIRE(k > 0);
      CHECK(f.history[k - 1].event == "scan next");
      if (entry.event == "scan: nothing better") {
        // Not again until the best design has moved.
        CHECK((lastFruitless == 0 || bestBefore < lastFruitless));
        lastFruitless = bestBefore;
      } else {
        ++gained;
        CHECK(entry.errorUsed < bestBefore);
      }
    }
    bestBefore = std::min(bestBefore, entry.errorUsed);
  }
  CHECK(gained >= 1);
  // The scan's move is one of the two displaced vertices or both.
  bool pairFound = false;
  for (const DesignHistoryEntry& entry : f.history) pairFound = pairFound || entry.event.rfind("scan: vertices 13, 14", 0) == 0;
  CHECK(pairFound);
  // Resumed from the checkpoint before its first scan, it ends where the uninterrupted run ends.
  Designer first(scans, target, settingsOf(scans));
  while (first.step() && first.snapshot().history.back().event != "scan next") {
  }
  Designer resumed(scans, target, settingsOf(scans));
  resumed.restore(nlohmann::json::parse(first.checkpoint().dump()), "checkpoint.json");
  resumed.run();
  checkSameEnd(found, resumed);
  // An evaluation budget that ends inside the scan: the scan stops at it, not a batch later.
  const std::uint64_t budget = first.snapshot().evaluations + 500;
  Problem cut = test::smallProblem("{" + common + R"(, "max_evaluations": )" + std::to_string(budget) + "}", 4, 8);
  Designer short_(cut, target, settingsOf(cut));
  short_.run();
  CHECK(short_.snapshot().finishReason == "evaluation budget spent");
  CHECK(short_.snapshot().evaluations == budget);
}

TEST_CASE("after a conic start the first hop is a second start from the start shape, then the hops alternate between the two") {
  // A conic start can lead a free-form target into a basin its hops do not leave (README: one
  // target missed with all three seeds, found from the plane in 1–4 s). The target (the
  // paraboloid sampled on 8 × 16) is out of the 4 × 8 lattice's reach: only the budget ends it.
  const std::string optimizer =
      R"({"algorithm": "continuation", "max_evaluations": 160000, "tolerance_relative": 0, "seed": 2, "restart_hops": 0})";
  Problem problem = test::smallProblem(optimizer, 4, 8);
  const ShapeSpec paraboloid = paraboloidShape();
  const CGammaMatrix target = test::farFieldOfShape(problem, paraboloid, {8, 16});
  Designer designer(problem, target, designSettingsFromProblem(problem));
  DesignSnapshot atSecondStart;
  nlohmann::json checkpoint;
  while (designer.step()) {
    const DesignSnapshot now = designer.snapshot();
    if (atSecondStart.history.empty() && now.history.back().event.find("second start") != std::string::npos) {
      atSecondStart = now;
      checkpoint = nlohmann::json::parse(designer.checkpoint().dump());
    }
  }
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.finishReason == "evaluation budget spent");
  REQUIRE(snapshot.history.size() > 2);
  CHECK(snapshot.history[1].event == "conic start");
  // One second start, from the 30 mm plane on the 4 × 8 lattice under the schedule from 20°.
  int secondStarts = 0;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    if (entry.event.find("second start") == std::string::npos) continue;
    ++secondStarts;
    CHECK(entry.nx == 4);
    CHECK(entry.smoothingDeg == 20.0);
  }
  CHECK(secondStarts == 1);
  REQUIRE(!atSecondStart.heights.empty());
  for (double h : atSecondStart.heights) CHECK(h == doctest::Approx(30.0));
  // Then the hops alternate: chain 0 (from the conic start's best), chain 1, chain 0, …
  std::vector<int> chains;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    const std::size_t at = entry.event.find("hop (chain ");
    if (at != std::string::npos) chains.push_back(entry.event[at + 11] - '0');
    CHECK(entry.event != "hop");  // every hop names its chain
  }
  REQUIRE(chains.size() >= 2);
  for (std::size_t k = 0; k < chains.size(); ++k) CHECK(chains[k] == static_cast<int>(k % 2));
  // The design is the best of both chains.
  double lowest = snapshot.history.front().errorUsed;
  for (const DesignHistoryEntry& entry : snapshot.history) lowest = std::min(lowest, entry.errorUsed);
  CHECK(designer.bestErrorUsed() <= lowest);
  // Resumed from the checkpoint after the second start, it ends where the uninterrupted run ends.
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(checkpoint, "checkpoint.json");
  resumed.run();
  checkSameEnd(designer, resumed);
}

TEST_CASE("the second chain restarts from the start shape, moved at random, when its hops stop gaining") {
  // As above (the target out of the lattice's reach, so only the budget ends it), with a
  // restart after every chain-1 hop that does not gain.
  const std::string optimizer =
      R"({"algorithm": "continuation", "max_evaluations": 200000, "tolerance_relative": 0, "seed": 2, "restart_hops": 1})";
  Problem problem = test::smallProblem(optimizer, 4, 8);
  REQUIRE(problem.optimizerSpec.restartHops == 1);
  const CGammaMatrix target = test::farFieldOfShape(problem, paraboloidShape(), {8, 16});
  Designer designer(problem, target, designSettingsFromProblem(problem));
  DesignSnapshot atRestart;
  nlohmann::json checkpoint;
  while (designer.step()) {
    const DesignSnapshot now = designer.snapshot();
    if (atRestart.history.empty() && now.history.back().event == "restart (chain 1)") {
      atRestart = now;
      checkpoint = nlohmann::json::parse(designer.checkpoint().dump());
    }
  }
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.finishReason == "evaluation budget spent");
  // The turns alternate 0, 1, 0, …; chain 1's turn is a hop or a restart, and a restart comes
  // only after at least restart_hops (1) hops of chain 1 since its start or last restart.
  std::vector<int> turns;
  int restarts = 0, chainOneHops = 0;
  for (const DesignHistoryEntry& entry : snapshot.history) {
    if (entry.event.find("second start") != std::string::npos) chainOneHops = 0;
    if (entry.event == "restart (chain 1)") {
      ++restarts;
      CHECK(chainOneHops >= 1);
      chainOneHops = 0;
      turns.push_back(1);
      CHECK(entry.smoothingDeg == 20.0);
      CHECK(entry.nx == 4);
    }
    const std::size_t at = entry.event.find("hop (chain ");
    if (at == std::string::npos) continue;
    turns.push_back(entry.event[at + 11] - '0');
    if (turns.back() == 1) ++chainOneHops;
  }
  CHECK(restarts >= 1);
  REQUIRE(turns.size() >= 4);
  for (std::size_t k = 0; k < turns.size(); ++k) CHECK(turns[k] == static_cast<int>(k % 2));
  // A restart's surface is the 30 mm plane with every parameter moved by 8 mm × a normal deviate.
  REQUIRE(!atRestart.heights.empty());
  double deviation = 0;
  for (double h : atRestart.heights) {
    CHECK(h >= 0.0);
    CHECK(h <= 60.0);
    deviation += std::abs(h - 30.0);
  }
  deviation /= static_cast<double>(atRestart.heights.size());
  CHECK(deviation > 3.0);   // E|N(0, 8)| = 6.4 mm
  CHECK(deviation < 10.0);
  // Resumed from the checkpoint at the first restart, it ends where the uninterrupted run ends.
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(checkpoint, "checkpoint.json");
  resumed.run();
  checkSameEnd(designer, resumed);
}

TEST_CASE("continuation starts from the conic search on the finest lattice with at most 64 parameters") {
  // The paper-B trough sampled on 4 × 8: the conic search finds it; the start lattice is 2 × 4.
  const ShapeSpec trough = test::paperBTrough();
  Problem problem = test::smallProblem(R"({"algorithm": "continuation", "tolerance_relative": 0.001})", 4, 8);
  REQUIRE(conicStartEnabled(problem.optimizerSpec, SimulationMethod::Fast));
  CHECK_FALSE(conicStartEnabled(problem.optimizerSpec, SimulationMethod::Trace));  // traced: asked for only
  Designer designer(problem, test::farFieldOfShape(problem, trough, {4, 8}), designSettingsFromProblem(problem));
  designer.run();
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  REQUIRE(snapshot.history.size() >= 2);
  CHECK(snapshot.history[0].event == "initial");
  CHECK(snapshot.history[0].nx == 2);
  const DesignHistoryEntry& conic = snapshot.history[1];
  CHECK(conic.event == "conic start");
  CHECK(conic.nx == 4);
  CHECK(conic.exposed == 16u);
  CHECK(conic.familySize == 900u);  // the grid
  CHECK(snapshot.finishReason == "tolerance reached");
  CHECK(designer.bestErrorUsed() <= 1e-3 * snapshot.initialError);
  CHECK(designer.lattice().nx() == 4);
  REQUIRE(snapshot.levels.size() >= 2);
  CHECK(snapshot.levels[1].nx == 4);

  // Off unless asked for with the other algorithms; asked for, the paper's search starts there too.
  CHECK_FALSE(conicStartEnabled(test::smallProblem(R"({"algorithm": "cmaes"})").optimizerSpec, SimulationMethod::Fast));
  CHECK(conicStartEnabled(test::smallProblem(R"({"algorithm": "continuation", "conic_start": true})").optimizerSpec,
                          SimulationMethod::Trace));
  Problem paper = test::smallProblem(R"({"conic_start": true, "max_evaluations": 1500, "tolerance_relative": 0})", 4, 8);
  Designer withConic(paper, test::farFieldOfShape(paper, trough, {4, 8}), designSettingsFromProblem(paper));
  withConic.run();
  DesignSnapshot paperSnapshot = withConic.snapshot();
  REQUIRE(paperSnapshot.history.size() >= 2);
  CHECK(paperSnapshot.history[1].event == "conic start");
  CHECK(paperSnapshot.evaluations <= 1500u + 64u);
}

TEST_CASE("the conic start climbs to the problem's finest lattice (multiresolution) and the search goes on there") {
  // Max 16 × 32: the grid and heats run on 8 × 16 (the finest with at most 64 parameters), the
  // later stages on 16 × 32. A budget cuts the heats (deterministically); the result is still
  // on the finest lattice, where the lattice search continues.
  const ShapeSpec paraboloid = paraboloidShape();
  Problem problem =
      test::smallProblem(R"({"algorithm": "continuation", "max_evaluations": 2500, "tolerance_relative": 0})", 16, 32);
  Designer designer(problem, test::farFieldOfShape(problem, paraboloid, {16, 32}), designSettingsFromProblem(problem));
  std::vector<std::string> activity;
  designer.setActivityListener([&](const std::string& line) { activity.push_back(line); });
  designer.run();
  REQUIRE_FALSE(activity.empty());
  CHECK(activity.front().rfind("conic start: grid 900/900 on 8x16, best ", 0) == 0);
  DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  REQUIRE(snapshot.history.size() >= 2);
  const DesignHistoryEntry& conic = snapshot.history[1];
  CHECK(conic.event == "conic start");
  CHECK(conic.nx == 16);
  CHECK(conic.ny == 32);
  CHECK(conic.errorUsed < 0.5 * snapshot.initialError);  // the grid's best paraboloid-like surface at least
  CHECK(designer.lattice().nx() == 16);
  CHECK(designer.bestErrorUsed() <= conic.errorUsed);
  CHECK(snapshot.finishReason == "evaluation budget spent");
}

TEST_CASE("a rotational problem's conic start runs its grid and heats on a lattice bounded by its vertices") {
  // Max 32 × 32 under rotational symmetry: 17 parameters but 812 free vertices; the grid and
  // heats run on 8 × 8 (52 free vertices; 16 × 16 has 208 > 128), the later stages climb to
  // 32 × 32, where the search goes on.
  Problem circle = roundProblem(32, R"("algorithm": "continuation", "max_evaluations": 50000, "tolerance_relative": 0)");
  Designer round(circle, targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast),
                 designSettingsFromProblem(circle));
  std::vector<std::string> activity;
  round.setActivityListener([&](const std::string& line) { activity.push_back(line); });
  round.run();
  REQUIRE_FALSE(activity.empty());
  CHECK(activity.front().rfind("conic start: grid 60/60 on 8x8, best ", 0) == 0);
  const DesignSnapshot snapshot = round.snapshot();
  INFO(snapshot.finishReason);
  REQUIRE(snapshot.history.size() >= 2);
  CHECK(snapshot.history[1].event == "conic start");
  CHECK(snapshot.history[1].nx == 32);
  CHECK(round.lattice().nx() == 32);
}

TEST_CASE("under rotational symmetry the mapped start hands on a ray-mapping profile where it beats the conic start") {
  // The target: the far field of a ray-mapping profile itself — a reflector meeting the plane
  // at 80 % of the border's radius (flat beyond) that sends its light across the axis into two
  // lobes, γ ≤ 15° and 35–50° (on 5° rows): no biconic, and near one of the profiles the mapped
  // start tries (not one of them: the mapping reads the lattice surface's far field, whose
  // facets scatter; measured: start 309.5, conic start 136.8, mapped start 88.0).
  Problem circle = roundProblem(16, R"("algorithm": "continuation", "tolerance_relative": 1e-12)");
  circle.grid.nx = circle.grid.ny = 16;  // start and end on 16 × 16: the conic start's result lattice
  circle.targetGrid.gammaCount = 37;
  circle.caseHeightMm = 70;
  const Lattice lattice = circle.lattice(16, 16);
  const ParameterMap map(lattice, circle.symmetry);
  CGammaMatrix spread = targetGridFromProblem(circle);
  const LampSampler lamp(lampFromProblem(circle));
  for (std::size_t i = 0; i < spread.cCount(); ++i) {
    for (std::size_t j = 0; j < spread.gammaCount(); ++j) {
      const double gamma = spread.gammaAngles[j];
      const double lobes = gamma <= 15.0 ? 400.0 : gamma >= 35.0 && gamma <= 50.0 ? 150.0 : 0.0;
      spread.at(i, j) = lobes + (gamma < 82.0 ? lamp.intensity(directionFromCGamma(0.0, gamma)) : 0.0);
    }
  }
  const std::optional<MappedProfile> profile = mappedProfile(spread, lamp, 80.0, {64.0, true, false});
  REQUIRE(profile.has_value());
  EvaluatorOptions fast;
  fast.method = SimulationMethod::Fast;
  Evaluator evaluator(lampFromProblem(circle), materialFromProblem(circle), targetGridFromProblem(circle), circle.caseHeightMm, fast);
  evaluator.setLattice(lattice);
  const CGammaMatrix target =
      evaluator.evaluateHeights(mappedHeights(lattice, map, *profile, circle.caseHeightMm), 0, 1).farField;
  auto startOf = [&](bool mapped, std::vector<std::string>& activity) {
    Problem problem = circle;
    problem.optimizerSpec.mappedStart = mapped;
    Designer designer(problem, target, designSettingsFromProblem(problem));
    designer.setActivityListener([&](const std::string& line) { activity.push_back(line); });
    while (designer.step()) {
      const std::string event = designer.snapshot().history.back().event;  // a copy: the snapshot is a temporary
      if (event == "conic start" || event == "mapped start" || event == "conic start rejected") break;
    }
    return designer.snapshot();
  };
  std::vector<std::string> withMapping, without;
  const DesignSnapshot mapped = startOf(true, withMapping), conic = startOf(false, without);
  REQUIRE(conic.history.back().event == "conic start");
  REQUIRE(mapped.history.back().event == "mapped start");
  const double conicError = conic.history.back().errorUsed, mappedError = mapped.history.back().errorUsed;
  MESSAGE("initial ", mapped.initialError, ", conic start ", conicError, ", mapped start ", mappedError);
  CHECK(mappedError < 0.8 * conicError);
  CHECK(mappedError < 0.35 * mapped.initialError);
  const auto line = std::find_if(withMapping.begin(), withMapping.end(), [](const std::string& l) { return l.rfind("mapped start: ", 0) == 0; });
  REQUIRE(line != withMapping.end());
  CHECK(line->find("(taken)") != std::string::npos);
  CHECK(std::none_of(without.begin(), without.end(), [](const std::string& l) { return l.rfind("mapped start", 0) == 0; }));
}

TEST_CASE("with fast bounces or the pole disc the conic start searches with the paper's fast method, and its design is judged as the problem asks") {
  // Biconics cast little light between facets: the conic start runs without the bounces (4–5×
  // cheaper) and without the pole disc (about 2×), and what it hands the lattice search is
  // evaluated again as the problem asks. The target: a hemisphere about the lamp's foot, whose
  // light returns past the lamp to the far side; the disc needs a lamp with an extent.
  for (const bool disc : {false, true}) {
    CAPTURE(disc);
    Problem circle = roundProblem(8, R"("algorithm": "continuation", "tolerance_relative": 0.99)");
    circle.optimizerSpec.mappedStart = false;  // the conic start's own design (the hemisphere is a biconic)
    circle.simulation.fastBounces = disc ? 0 : 2;
    circle.simulation.fastPoleDisc = disc;
    if (disc) circle.lamp.radiusMm = 5;
    circle.target.shape.kind = ShapeKind::Sphere;
    circle.target.shape.centreMm = Vec3(0, 0, 0);
    circle.target.shape.radiusMm = 50;
    const CGammaMatrix target = targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast);
    // The search itself is the paper model's: the same biconic as the problem without the
    // bounces and the disc finds (a tolerance too tight to end either search early), handed on
    // with the error of the problem's own model.
    // (On the 4 × 4 lattice, to be quick.)
    auto conicOf = [&](Problem problem) {
      problem.optimizerSpec.toleranceRelative = 1e-12;
        problem.grid.maxNx = problem.grid.maxNy = 4;
      Designer designer(problem, target, designSettingsFromProblem(problem));
      while (designer.step() && designer.snapshot().history.back().event != "conic start") {
      }
      return designer.snapshot();
    };
    Problem paperModel = circle;
    paperModel.simulation.fastBounces = 0;
    paperModel.simulation.fastPoleDisc = false;
    const DesignSnapshot asked = conicOf(circle), paper = conicOf(paperModel);
    REQUIRE(asked.history.back().event == "conic start");
    REQUIRE(paper.history.back().event == "conic start");
    CHECK(asked.heights == paper.heights);
    MESSAGE("conic start's error as asked ", asked.history.back().errorUsed, ", in the paper's model ", paper.history.back().errorUsed);
    CHECK(asked.history.back().errorUsed != paper.history.back().errorUsed);

    Designer round(circle, target, designSettingsFromProblem(circle));
    round.run();
    const DesignSnapshot snapshot = round.snapshot();
    INFO(snapshot.finishReason);
    REQUIRE(snapshot.history.size() >= 2);
    CHECK(snapshot.history[1].event == "conic start");
    CHECK(snapshot.finishReason == "tolerance reached");
    auto judged = [&](int bounces, bool poleDisc) {
      EvaluatorOptions options;
      options.fast.bounces = bounces;
      options.fast.poleDisc = poleDisc;
      Evaluator evaluator(lampFromProblem(circle), materialFromProblem(circle), target, circle.caseHeightMm, options);
      evaluator.setLattice(round.lattice());
      return evaluator.evaluateHeights(round.heights(), 0, 1).rawErrorUsed;
    };
    CHECK(round.bestErrorUsed() == judged(circle.simulation.fastBounces, disc));
    CHECK(round.bestErrorUsed() != judged(0, false));
  }
}

TEST_CASE("with the rotational average the search compares C averages, and a lamp that differs between C planes is refused") {
  Problem circle = roundProblem(8, R"("algorithm": "continuation", "tolerance_relative": 0.99)");
  circle.simulation.fastRotationalAverage = true;
  const CGammaMatrix target = targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast);
  Designer round(circle, target, designSettingsFromProblem(circle));
  round.run();
  INFO(round.snapshot().finishReason);
  EvaluatorOptions options;
  options.fast.rotationalSymmetry = true;
  Evaluator averaged(lampFromProblem(circle), materialFromProblem(circle), target, circle.caseHeightMm, options);
  CHECK(averaged.target().values == averagedOverC(target).values);
  averaged.setLattice(round.lattice());
  CHECK(round.bestErrorUsed() == averaged.evaluateHeights(round.heights(), 0, 1).rawErrorUsed);

  auto dir = test::freshTempDir("rotational-average");
  CGammaMatrix lamp = makeGridMatrix(8, 19, 0, 180);
  for (std::size_t k = 0; k < lamp.values.size(); ++k) lamp.values[k] = 100.0 + static_cast<double>(k % 5);
  writeFileAtomic(dir / "lamp.cgamma", formatCGamma(lamp));
  Problem measured = circle;
  measured.lamp.isotropic = false;
  measured.lamp.distributionFile = dir / "lamp.cgamma";
  try {
    Designer refused(measured, target, designSettingsFromProblem(measured));
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("key 'simulation.fast_rotational_average'") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a conic start cut by the clock is dropped, and the resumed run ends where the uninterrupted one does") {
  const auto [problem, target] = troughContinuation();
  Designer whole(problem, target, designSettingsFromProblem(problem));
  whole.run();

  DesignSettings hurried = designSettingsFromProblem(problem);
  hurried.optimizer.maxSeconds = 0.02;  // inside the conic start's grid
  Designer cut(problem, target, hurried);
  cut.run();
  DesignSnapshot cutSnapshot = cut.snapshot();
  REQUIRE(cutSnapshot.history.size() == 1);  // the initial evaluation only: the cut conic start is dropped
  CHECK(cutSnapshot.evaluations > 1u);        // … though the snapshot counts what it spent
  CHECK(cut.checkpoint().at("evaluations") == 1u);  // and the checkpoint does not
  // … but the best surface it had evaluated (here the grid's best so far) is the cut run's design
  // when it beats the start.
  auto cutReason = [&](const Designer& run, const DesignSettings& settings) {
    const double tolerance = std::max(settings.optimizer.toleranceAbsolute,
                                      settings.optimizer.toleranceRelative * run.snapshot().initialError);
    return std::string("time budget spent (in the conic start: its best so far is the design") +
           (run.bestErrorUsed() <= tolerance ? ", within the tolerance)" : ")");
  };
  if (cut.bestErrorUsed() < cutSnapshot.initialError) {
    CHECK(cutSnapshot.finishReason == cutReason(cut, hurried));
    CHECK(cut.lattice().nx() == 4);
    Evaluator check(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm, {});
    check.setLattice(cut.lattice());
    CHECK(check.evaluateHeights(cut.heights(), 0, 1).rawErrorUsed == doctest::Approx(cut.bestErrorUsed()));
  } else {
    CHECK(cutSnapshot.finishReason == "time budget spent (in the conic start: nothing it tried beats the start)");
  }
  nlohmann::json checkpoint = nlohmann::json::parse(cut.checkpoint().dump());
  CHECK(checkpoint.at("conic_pending") == true);
  // Resumed with the same clock (already spent) the run ends at once with the same design: the
  // checkpoint holds the cut best (without it the resumed run handed out the start shape).
  Designer again(problem, target, hurried);
  again.restore(checkpoint, "checkpoint.json");
  again.run();
  // Nothing evaluated: the conic start is not begun again (it would count what it spent anew).
  CHECK(again.snapshot().evaluations == cutSnapshot.evaluations);
  CHECK(again.checkpoint().at("evaluations") == 1u);
  CHECK(again.snapshot().finishReason == cutSnapshot.finishReason);
  CHECK(again.bestErrorUsed() == cut.bestErrorUsed());
  CHECK(again.heights() == cut.heights());
  CHECK(again.lattice().nx() == cut.lattice().nx());
  // Given a little more time and cut in the conic start again, its best so far is still the
  // design (this run's or the restored one), and the reason says so.
  DesignSettings little = hurried;
  little.optimizer.maxSeconds = checkpoint.at("seconds").get<double>() + 0.02;
  Designer longer(problem, target, little);
  longer.restore(checkpoint, "checkpoint.json");
  longer.run();
  if (longer.snapshot().history.size() == 1 && cut.bestErrorUsed() < cutSnapshot.initialError) {
    CHECK(longer.snapshot().finishReason == cutReason(longer, little));
    CHECK(longer.bestErrorUsed() <= cut.bestErrorUsed());
  }

  // A best within the tolerance when the clock cut the conic start is said (its finals run
  // whole whatever the tolerance: a fast result must not depend on how many run at once).
  DesignSettings lax = hurried;
  lax.optimizer.toleranceRelative = 0.999;
  Designer laxRun(problem, target, lax);
  laxRun.run();
  if (laxRun.snapshot().history.size() == 1 && laxRun.bestErrorUsed() <= 0.999 * laxRun.snapshot().initialError) {
    CHECK(laxRun.snapshot().finishReason ==
          "time budget spent (in the conic start: its best so far is the design, within the tolerance)");
  }

  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(checkpoint, "checkpoint.json");
  resumed.run();
  checkSameEnd(whole, resumed);
  DesignSnapshot b = resumed.snapshot();
  REQUIRE(b.history.size() >= 2);
  CHECK(b.history[1].event == "conic start");
}

TEST_CASE("the conic start checkpoints each phase it ends, and a run resumed from any of them ends where the uninterrupted one does") {
  // (It was checkpointed only when it ended or was stopped: a crash in its first seconds, 31 s on
  // the 32 x 64 paper-A, lost it, and a run stopped and resumed again and again inside it got no
  // further; helper-78.)
  const auto [problem, target] = troughContinuation();
  Designer plain(problem, target, designSettingsFromProblem(problem));
  plain.run();
  std::vector<nlohmann::json> written;
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.checkpointWriter = [&](const nlohmann::json& checkpoint) { written.push_back(nlohmann::json::parse(checkpoint.dump())); };
  Designer whole(problem, target, settings);
  whole.run();
  checkSameEnd(plain, whole);  // (checkpointing changes nothing)
  std::vector<nlohmann::json> inConic;
  for (const nlohmann::json& checkpoint : written) {
    if (checkpoint.contains("conic_state")) inConic.push_back(checkpoint);
  }
  // The grid, then groups of heats (the budget of 3000 ends the conic start in them).
  REQUIRE(inConic.size() >= 2u);
  CHECK(inConic.front().at("conic_pending") == true);
  CHECK(inConic.front().at("evaluations") == 1u);  // the counters as before the conic start
  CHECK(inConic.front().at("conic_state").at("grid").at("done") == true);
  CHECK(inConic.front().at("conic_state").at("heats").empty());
  CHECK(inConic.back().at("conic_state").at("heats").size() > inConic.front().at("conic_state").at("heats").size());
  // The last checkpoint, written after the conic start, holds none.
  CHECK_FALSE(written.back().contains("conic_state"));
  for (const nlohmann::json& checkpoint : {inConic.front(), inConic[inConic.size() / 2], inConic.back()}) {
    Designer resumed(problem, target, designSettingsFromProblem(problem));
    resumed.restore(checkpoint, "checkpoint.json");
    resumed.run();
    checkSameEnd(whole, resumed);
    CHECK(resumed.snapshot().history.size() == whole.snapshot().history.size());
  }
  // A damaged state is refused naming its key.
  nlohmann::json damaged = inConic.back();
  damaged["conic_state"]["heats"][0]["parameters"].push_back(1.0);
  Designer refusing(problem, target, designSettingsFromProblem(problem));
  CHECK_THROWS_WITH_AS(refusing.restore(damaged, "checkpoint.json"),
                       doctest::Contains("checkpoint.json: key 'conic_state.heats[0].parameters': holds 7 values where an open biconic under this symmetry has 6"),
                       InputError);
  damaged = inConic.back();
  damaged["conic_state"]["grid"]["done"] = false;
  CHECK_THROWS_WITH_AS(refusing.restore(damaged, "checkpoint.json"), doctest::Contains("'conic_state.grid.done': is false, but later phases"),
                       InputError);
  // Values no run writes (helper-85: parameters of 1e300 won on their recorded error; a count of
  // 2^64 - 1 wrapped the budget).
  damaged = inConic.back();
  damaged["conic_state"]["heats"][0]["parameters"][1] = 1e300;
  CHECK_THROWS_WITH_AS(refusing.restore(damaged, "checkpoint.json"),
                       doctest::Contains("'conic_state.heats[0].parameters[1]': is 1e+300, beyond any biconic"), InputError);
  damaged = inConic.back();
  damaged["conic_state"]["heats"][0]["evaluations"] = ~0ull;
  CHECK_THROWS_WITH_AS(refusing.restore(damaged, "checkpoint.json"), doctest::Contains("'conic_state.heats[0].evaluations': must be in [0, "),
                       InputError);
  damaged = inConic.back();
  damaged["conic_state"]["grid"]["rays"] = 5;
  CHECK_THROWS_WITH_AS(refusing.restore(damaged, "checkpoint.json"),
                       doctest::Contains("'conic_state.grid.rays': must be 0: the fast method traces no rays"), InputError);
}

TEST_CASE("a run stopped in its conic start leaves a checkpoint, and the resumed run ends where the uninterrupted one does") {
  // (A stop wrote no checkpoint: Ctrl-C in the first seconds of a design left nothing to resume.)
  const auto [problem, target] = troughContinuation();
  Designer whole(problem, target, designSettingsFromProblem(problem));
  whole.run();

  auto dir = test::freshTempDir("design-stop");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.checkpointPath = dir / "checkpoint.json";
  Designer stopped(problem, target, settings);
  stopped.stop();  // before its first step: the conic start sees the request at its first poll
  stopped.step();
  REQUIRE(std::filesystem::exists(settings.checkpointPath));
  const nlohmann::json checkpoint = nlohmann::json::parse(readFile(settings.checkpointPath));
  CHECK(checkpoint.at("conic_pending") == true);
  CHECK(checkpoint.at("finished") == false);  // resumable, not ended
  Designer resumed(problem, target, designSettingsFromProblem(problem));
  resumed.restore(checkpoint, "checkpoint.json");
  resumed.run();
  checkSameEnd(whole, resumed);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a fast pass cut by the clock hands out the best surface it evaluated") {
  // 16 × 32 from the start (256 parameters under bilateral symmetry): one CMA-ES pass (the
  // plain algorithm: continuation's passes end at their share of the clock) needs far more than
  // the 2 s the run has, so the clock cuts it; what it evaluated already gained,
  // and the design is the best of that, not the last kept pass's surface. (The pass is still
  // dropped from the history and the checkpoint: a resumed run redoes it.)
  std::string text = R"({"name": "cut", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 16, "ny": 32}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "plane", "height_mm": 40}, "rays": 1000},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast"},
    "optimizer": {"algorithm": "cmaes", "max_seconds": 2, "tolerance_relative": 0}})";
  Problem problem = parseProblem(text, "cut.json", ".");
  const ShapeSpec paraboloid = paraboloidShape();
  Designer designer(problem, test::farFieldOfShape(problem, paraboloid, {16, 32}), designSettingsFromProblem(problem));
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  CHECK(snapshot.finishReason == "time budget spent (in a pass: its best so far is the design)");
  // Better than every pass the history keeps (the cut one is not among them).
  for (const DesignHistoryEntry& entry : snapshot.history) CHECK(designer.bestErrorUsed() < entry.errorUsed);
  // The design is that surface: re-evaluated, it has the error handed out.
  EvaluatorOptions options;
  options.method = SimulationMethod::Fast;
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), test::farFieldOfShape(problem, paraboloid, {16, 32}),
                      problem.caseHeightMm, options);
  evaluator.setLattice(designer.lattice());
  CHECK(evaluator.evaluateHeights(designer.heights(), 0, 1).rawErrorUsed == doctest::Approx(designer.bestErrorUsed()).epsilon(1e-9));
}

TEST_CASE("the fast method's evaluations shared between two cores give the design one core gives") {
  // Status and the Jacobians go to one evaluator per core (Designer's batches); which evaluator
  // computes a surface changes nothing, so the run is the same with 1 and 2 threads: passes,
  // scans, hops, counters and the design.
  const std::string optimizer =
      R"({"algorithm": "continuation", "conic_start": false, "max_evaluations": 25000, "tolerance_relative": 0, "seed": 5})";
  Problem problem = test::smallProblem(optimizer, 4, 8);
  const ShapeSpec paraboloid = paraboloidShape();
  const CGammaMatrix target = test::farFieldOfShape(problem, paraboloid, {8, 16});
  DesignSettings one = designSettingsFromProblem(problem), two = one;
  one.threads = 1;
  two.threads = 2;
  Designer serial(problem, target, one), shared(problem, target, two);
  serial.run();
  shared.run();
  checkSameEnd(serial, shared);
  const DesignSnapshot a = serial.snapshot(), b = shared.snapshot();
  REQUIRE(a.history.size() == b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) {
    CHECK(a.history[k].errorUsed == b.history[k].errorUsed);
    CHECK(a.history[k].evaluations == b.history[k].evaluations);
    CHECK(a.history[k].event == b.history[k].event);
  }
  CHECK(a.finishReason == "evaluation budget spent");
  // (A scan, shared out 256 moves at a time, and a hop.)
  CHECK(std::any_of(a.history.begin(), a.history.end(), [](const DesignHistoryEntry& e) { return e.event.rfind("scan: ", 0) == 0; }));
  CHECK(std::any_of(a.history.begin(), a.history.end(),
                    [](const DesignHistoryEntry& e) { return e.event.find("hop") != std::string::npos; }));
}

TEST_CASE("the snapshot's Status is one value per exposed vertex, or empty before a level's first pass") {
  // A consumer (the viewer, the terminal) pairs status[i] with exposedVertices[i]: after a
  // doubling the last level's values would pair with the wrong vertices, and after vertices were
  // added the last pass's, for fewer vertices.
  const ShapeSpec paraboloid = paraboloidShape();  // out of the 2 × 4 lattice's reach: both runs double
  int additions = 0;
  for (const std::string optimizer : {R"({"max_evaluations": 20000, "tolerance_relative": 0})",
                                R"({"algorithm": "continuation", "conic_start": false, "max_evaluations": 3000, "tolerance_relative": 0})"}) {
    CAPTURE(optimizer);
    Problem problem = test::smallProblem(optimizer, 4, 8);
    Designer designer(problem, test::farFieldOfShape(problem, paraboloid, {8, 16}), designSettingsFromProblem(problem));
    int measured = 0, added = 0;
    while (designer.step()) {
      const DesignSnapshot now = designer.snapshot();
      if (!now.history.empty() && now.history.back().event == "vertices added") {
        ++added;
        CHECK(now.status.empty());  // (the last pass's, for fewer vertices: measured again by the next)
      }
      if (now.status.empty()) continue;
      CHECK(now.status.size() == now.exposedVertices.size());
      CHECK(now.statusComplete);  // (no clock, no stop: every vertex ranked)
      ++measured;
    }
    CHECK(measured >= 2);
    additions += added;
    const auto& history = designer.snapshot().history;
    CHECK(std::any_of(history.begin(), history.end(), [](const DesignHistoryEntry& e) { return e.event == "resolution doubled"; }));
  }
  CHECK(additions >= 1);  // (the paper's run adds vertices three times at 4 × 8)
}

TEST_CASE("on a level of more than 32 parameters a hop moves the best design by one smooth bump, its schedule from 5°") {
  // 8 × 16 under bilateral symmetry: 64 parameters. A 3 × 3 neighbourhood there is a saw-tooth
  // of narrow facets (README: such hops never gained on the 64 × 64 circle); a Gaussian bump of
  // hop_mm × a normal deviate at a random vertex, ½, ¼ or ⅛ of the lattice's extent wide, does.
  const std::string optimizer =
      R"({"algorithm": "continuation", "conic_start": false, "scan_mm": 0, "max_evaluations": 400000, "tolerance_relative": 0, "seed": 3})";
  Problem problem = test::smallProblem(optimizer, 8, 16);
  const CGammaMatrix target = test::farFieldOfShape(problem, paraboloidShape(), {16, 32});
  Designer designer(problem, target, designSettingsFromProblem(problem));
  DesignSnapshot hopped;
  while (designer.step()) {
    const DesignSnapshot now = designer.snapshot();
    if (!now.history.empty() && now.history.back().event == "hop") {
      hopped = now;
      break;
    }
  }
  REQUIRE(!hopped.heights.empty());
  CHECK(hopped.nx == 8);
  CHECK(hopped.history.back().smoothingDeg == 5.0);
  const std::vector<double> best = designer.heights();  // the hop's base, still the design
  REQUIRE(hopped.heights.size() == best.size());
  const int nx = 8, ny = 16;
  // The moved amounts (hopped − best) of the points the clamp into [0, case] left alone are one
  // Gaussian bump: some centre (its mirror image too: row l and row 15 − l share a parameter)
  // and one of the three widths fit every one of them to rounding, the amplitude by least
  // squares (the centre itself may be clamped).
  auto inside = [&](std::size_t i) {
    return best[i] > 0.0 && best[i] < problem.caseHeightMm && hopped.heights[i] > 0.0 && hopped.heights[i] < problem.caseHeightMm;
  };
  int checked = 0;
  for (std::size_t i = 0; i < best.size(); ++i) checked += inside(i);
  CHECK(checked > 64);
  int fits = 0, fitK = -1, fitL = -1;
  double fitAmplitude = 0.0;
  for (int cl = 0; cl < ny; ++cl) {
    for (int ck = 0; ck < nx; ++ck) {
      for (const double width : {8.0, 4.0, 2.0}) {
        std::vector<double> shape(best.size(), 0.0);
        double moment = 0.0, norm = 0.0, largest = 0.0;
        for (std::size_t i = 0; i < best.size(); ++i) {
          const int k = static_cast<int>(i) % nx, l = static_cast<int>(i) / nx;
          const double d = std::min(std::hypot(k - ck, l - cl), std::hypot(k - ck, (ny - 1 - l) - cl)) / width;
          shape[i] = std::exp(-0.5 * d * d);
          if (!inside(i)) continue;
          moment += (hopped.heights[i] - best[i]) * shape[i];
          norm += shape[i] * shape[i];
        }
        const double amplitude = moment / norm;
        for (std::size_t i = 0; i < best.size(); ++i) {
          if (inside(i)) largest = std::max(largest, std::abs(hopped.heights[i] - best[i] - amplitude * shape[i]));
        }
        if (largest < 1e-9 * (1.0 + std::abs(amplitude))) {
          ++fits;
          fitK = ck;
          fitL = cl;
          fitAmplitude = amplitude;
        }
      }
    }
  }
  CHECK(fits >= 1);  // a centre and its mirror image fit alike
  CHECK(fits <= 2);
  REQUIRE(fitK >= 0);
  CHECK(std::abs(fitAmplitude) > 0.01);
  // Unlike a neighbourhood hop, points far outside the 3 × 3 square move too.
  int far = 0;
  for (std::size_t i = 0; i < best.size(); ++i) {
    const int k = static_cast<int>(i) % nx, l = static_cast<int>(i) / nx;
    if (std::min(std::abs(l - fitL), std::abs((ny - 1 - l) - fitL)) > 1 || std::abs(k - fitK) > 1) {
      far += hopped.heights[i] != best[i];
    }
  }
  CHECK(far > 0);
}

TEST_CASE("a rotational start clamped at 0 before the border starts without a case penalty") {
  // The sphere of radius 60 about the centre on the 64 × 64 circle: its profile's fit rings
  // below 0 where the sphere meets the plane, and the start read its case penalty as error
  // (13 960 against 804 on the circle problem; a relative tolerance was then met at once).
  Problem circle = roundProblem(64, R"("algorithm": "continuation", "conic_start": false, "max_evaluations": 1)");
  circle.grid.nx = circle.grid.ny = 64;
  circle.start.kind = ShapeKind::Sphere;
  circle.start.centreMm = Vec3(0, 0, 0);
  circle.start.radiusMm = 40;
  const CGammaMatrix target = targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast);
  Designer designer(circle, target, designSettingsFromProblem(circle));
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  REQUIRE_FALSE(snapshot.history.empty());
  EvaluatorOptions options;
  options.method = SimulationMethod::Fast;
  Evaluator evaluator(lampFromProblem(circle), materialFromProblem(circle), target, circle.caseHeightMm, options);
  const Lattice lattice = circle.lattice(64, 64);
  evaluator.setLattice(lattice);
  evaluator.setSmoothing(20.0);  // continuation's first σ
  std::vector<std::string> warnings;
  const ReflectorSurface start = surfaceFromShape(circle, circle.start, {64, 64}, warnings);
  const ParameterMap map(lattice, circle.symmetry);
  const Evaluation fitted = evaluator.evaluateHeights(map.symmetrize(start.heights()), 0, 1);
  const Evaluation within = evaluator.evaluateHeights(map.symmetrizeWithin(start.heights(), 0.0, circle.caseHeightMm), 0, 1);
  CHECK(fitted.penalty > 0.0);  // the plain fit leaves the case
  CHECK(within.penalty == 0.0);
  CHECK(snapshot.history.front().errorUsed == doctest::Approx(within.rawErrorUsed).epsilon(1e-6));
  CHECK(snapshot.initialError == doctest::Approx(within.rawErrorUsed).epsilon(1e-6));
}

TEST_CASE("continuation under a clock gives each pass at most its share of the time left") {
  // A circle up to 32 × 32 with bounces and a 5 mm lamp: every Levenberg–Marquardt pass gets
  // the time left divided among its smoothing stage, the later ones and what follows them
  // (σ = 20°: 20, 10, 5, 2.5, 1.25, 0 and the scans and hops, a seventh). Without the shares
  // its 32 × 32 pass at σ = 20° ran 1.1 s, 2.7× its share.
  constexpr double kSeconds = 4.0;
  Problem circle = roundProblem(32, R"("algorithm": "continuation", "conic_start": false, "tolerance_relative": 1e-9, "max_seconds": 4)");
  circle.simulation.fastBounces = 2;
  circle.lamp.radiusMm = 5;
  circle.target.shape.focalLengthMm = 30;
  Designer designer(circle, targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Fast),
                    designSettingsFromProblem(circle));
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  int passes = 0;
  double longest = 0.0;
  for (std::size_t k = 1; k < snapshot.history.size(); ++k) {
    const DesignHistoryEntry& before = snapshot.history[k - 1], &entry = snapshot.history[k];
    if (before.event == "scan next") continue;  // a scan, not a search
    int stages = 1;
    for (double sigma = before.smoothingDeg; sigma > 0.0; sigma = sigma / 2.0 >= 1.0 ? sigma / 2.0 : 0.0) ++stages;
    const double share = (kSeconds - before.seconds) / (stages + 1);
    CAPTURE(k);
    CAPTURE(entry.event);
    CAPTURE(before.seconds);
    CAPTURE(before.smoothingDeg);
    // The clock is read between Jacobian batches and trial steps: a pass whose share runs out
    // may still finish its Status ranking (n evaluations), its opening evaluation, one batch of
    // the Jacobian (≤ n), one trial step and the base's measurement after it; their time is the
    // pass's own time per evaluation. (The last pass of a run gets a share of a few Gauss–Newton
    // steps' time: its overshoot is these evaluations, and it failed on one Jacobian's worth
    // more when its deadline did not count the Status ranking.)
    const double seconds = entry.seconds - before.seconds;
    const double perEvaluation = seconds / static_cast<double>(std::max<std::uint64_t>(1, entry.evaluations - before.evaluations));
    CAPTURE(perEvaluation);
    const std::uint64_t n = std::max<std::uint64_t>(before.exposed, entry.exposed);
    CAPTURE(n);
    CHECK(seconds <= 1.05 * share + static_cast<double>(2 * n + 3) * perEvaluation + 0.05);
    ++passes;
    longest = std::max(longest, (entry.seconds - before.seconds) / share);
  }
  MESSAGE(passes, " passes, the longest ", longest, " of its share");
  CHECK(passes >= 10);
}

TEST_CASE("traced continuation's CMA-ES passes end at their share of the clock, so a short run gains") {
  // Before, a traced pass (CMA-ES, 300 n + 1000 evaluations) ran on to the run's clock, and a
  // pass the clock cuts is dropped: a 20 s run on a 3 × 3 lattice returned its start after one
  // evaluation. Now each pass ends at its share, as the fast method's Levenberg–Marquardt does.
  Problem circle = roundProblem(4, R"("algorithm": "continuation", "max_seconds": 3, "seed": 5)");
  circle.simulation.method = SimulationMethod::Trace;
  circle.simulation.rays = 20000;
  DesignSettings settings = designSettingsFromProblem(circle);
  Designer designer(circle, targetDistribution(circle, targetGridFromProblem(circle), 0, SimulationMethod::Trace),
                    settings);
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  INFO(snapshot.finishReason);
  CHECK(snapshot.pass >= 3);
  CHECK(snapshot.evaluations > 20);  // (before: 1)
  // Well beyond the noise: the start's traced error and bar against the best design's.
  CHECK(designer.bestErrorUsed() < snapshot.initialError - 5.0 * snapshot.initialBar);
}

TEST_CASE("with one thread a design's fast evaluations stay on the caller's thread") {
  // (FastOptions::threads was left at 0, the caller's arena: all cores under --threads 1.)
  const Problem problem = test::smallProblem();
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.threads = 1;
  CHECK(designEvaluatorOptions(problem, settings, lampFromProblem(problem)).fast.threads == 1);
  settings.threads = 0;
  CHECK(designEvaluatorOptions(problem, settings, lampFromProblem(problem)).fast.threads == 0);
}

TEST_CASE("a traced continuation pass ranks Status within a quarter of its share of the clock") {
  // 16 × 32 under bilateral symmetry: 153 vertices, 153 traced evaluations of 400 000 rays for a
  // whole ranking (some 60 M rays: 10 s), which continuation's search does not use.
  Problem problem = test::smallProblem(
      R"({"algorithm": "continuation", "max_seconds": 2, "rays": {"start": 400000, "max": 400000}, "tolerance_relative": 0})", 16, 32);
  CGammaMatrix target = test::farFieldOfParameters(problem, {45, 45, 45, 45});
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Trace;
  settings.threads = 2;
  settings.optimizer.twoStage = false;
  const Lattice fine = problem.lattice(16, 32);
  settings.startLattice = fine;
  settings.startHeights.assign(fine.pointCount(), 30.0);
  for (std::size_t i = 0; i < fine.pointCount(); ++i)
    if (!fine.isFree(i)) settings.startHeights[i] = 0.0;
  Designer designer(problem, target, settings);
  const auto begin = std::chrono::steady_clock::now();
  designer.run();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  const DesignSnapshot snapshot = designer.snapshot();
  // The ranking's vertices not reached keep Status 0 (a traced 1 mm move always changes some path).
  const std::size_t ranked = static_cast<std::size_t>(
      std::count_if(snapshot.status.begin(), snapshot.status.end(), [](double s) { return s != 0.0; }));
  MESSAGE("traced continuation, 2 s budget: " << seconds << " s, " << snapshot.evaluations << " evaluations, "
                                              << ranked << " of " << snapshot.status.size() << " vertices ranked, "
                                              << snapshot.finishReason);
  // (The whole ranking first: 4.9 s at 200 000 rays; a pass then dropped as cut by the clock.)
  REQUIRE(snapshot.status.size() > 100);
  // Within a quarter of the pass's share, in batches of 16 asked before each: the ranking took
  // at most 0.25 · share + one batch. The share is at most half the 2 s (the pass's stage and
  // what follows). The time per evaluation is measured below on the same machine, so a slow or
  // loaded one scales both sides (a factor 2 for the load changing, and a batch run on the
  // threads rather than one evaluation on them); snapshot.evaluations cannot give it, as it
  // leaves out a dropped pass's (with no clock on the ranking it read 1). The whole ranking
  // exceeds the bound unless evaluations were some 40× faster than here. (Measured on 2 loaded
  // cores: 16 of 256 ranked, bound 32; or none, when the base's measurement again outlasted the
  // quarter. With no clock on the ranking: 256 ranked, 10 s.)
  Evaluator probe(lampFromProblem(problem), materialFromProblem(problem), target, problem.caseHeightMm,
                  designEvaluatorOptions(problem, settings, lampFromProblem(problem)));
  probe.setLattice(fine);
  probe.evaluateHeights(settings.startHeights, 400000, 1);  // (the first builds the scene)
  const auto probeBegin = std::chrono::steady_clock::now();
  probe.evaluateHeights(settings.startHeights, 400000, 2);
  const double perEvaluation = std::chrono::duration<double>(std::chrono::steady_clock::now() - probeBegin).count();
  const double quarter = 0.25 * 0.5 * 2.0;
  const double batches = 1.0 + std::ceil(2.0 * quarter / (16.0 * perEvaluation));
  CAPTURE(perEvaluation);
  CHECK(static_cast<double>(ranked) <= 16.0 * batches);
  // The snapshot says the ranking was cut (a viewer told the unranked 0s from ranked ones only by
  // guessing: StatusResult::complete was read nowhere).
  CHECK_FALSE(snapshot.statusComplete);
}

TEST_CASE("traced, Status measures the base again under the pass's seed: a move too small to change a path ranks 0") {
  // ε = 1e-9 mm is below the float mesh's resolution, so every displaced surface is the base
  // itself: under the pass's seed its far field is the base's to the bit and every Δ_i (so
  // Status_i) is 0. Had the base kept its far field from another seed (the pass's start), each
  // Δ_i would be the noise between two seeds and every Status_i positive.
  Problem problem = test::smallProblem(
      R"({"epsilon_mm": 1e-9, "max_evaluations": 400, "tolerance_relative": 0, "rays": {"start": 4000, "max": 4000}})");
  DesignSettings settings = designSettingsFromProblem(problem);
  settings.method = SimulationMethod::Trace;
  settings.threads = 1;
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), settings);
  bool ranked = false, more = true;
  while (!ranked && more) {
    more = designer.step();
    const DesignSnapshot now = designer.snapshot();
    if (now.status.empty()) continue;
    ranked = true;
    REQUIRE(now.status.size() == 4);
    for (double value : now.status) CHECK(value == 0.0);
  }
  CHECK(ranked);
}

TEST_CASE("a pass the evaluation budget ends is kept and its history entry says the budget cut it") {
  // (It read "no improvement" after 10 of its 225 evaluations.)
  Problem problem = test::smallProblem(R"({"max_evaluations": 10, "tolerance_relative": 0})");
  Designer designer(problem, test::farFieldOfParameters(problem, kKnown), designSettingsFromProblem(problem));
  designer.run();
  const DesignSnapshot snapshot = designer.snapshot();
  CHECK(snapshot.finishReason == "evaluation budget spent");
  REQUIRE(snapshot.history.size() == 2);
  CHECK(snapshot.history.back().event.find(" (cut by the budget)") != std::string::npos);
  // A pass that runs its course says nothing of the kind.
  Problem roomy = test::smallProblem(R"({"max_evaluations": 5000, "tolerance_relative": 0, "family_budget": 81})");
  Designer whole(roomy, test::farFieldOfParameters(roomy, kKnown), designSettingsFromProblem(roomy));
  REQUIRE(whole.step());  // the initial evaluation
  REQUIRE(whole.step());  // pass 1
  REQUIRE(whole.snapshot().history.size() == 2);
  CHECK(whole.snapshot().history.back().event.find("cut by") == std::string::npos);
}
