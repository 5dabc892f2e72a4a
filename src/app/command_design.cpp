// `reflector design PROBLEM.json --out DIR [--method trace|fast] [--optimizer NAME]
//   [--max-seconds S] [--max-evaluations N] [--resume] [--quiet] [--log FILE.jsonl] [--threads T]`:
// the inverse design (optimize/design.h), with one progress line per pass, a checkpoint after
// every pass (DIR/checkpoint.json), SIGINT/SIGTERM ending the run cleanly with the best so far,
// and the outputs in DIR: reflector.obj/.ply/.stl, heights.csv (and profile.csv under rotational
// symmetry), result.cgamma/.ies/.ldt, report.json and progress.csv.

#include <CLI/CLI.hpp>
#include <limits>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <thread>
#include <iostream>
#include <sstream>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "app/embedded_problem.h"
#include "app/design_run.h"
#include "app/mesh_summary.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/heights_csv.h"
#include "geometry/profile_csv.h"
#include "geometry/resolution.h"
#include "geometry/mesh_io.h"
#include "geometry/symmetry_map.h"
#include "optimize/design.h"
#include "photometry/photometric_io.h"
#include "simulation/optical_set.h"
#include "trace/fast_method.h"

namespace reflector {

namespace {

struct DesignOptions {
  std::string problem, out, method, optimizer, log;
  double maxSeconds = -1;
  std::uint64_t maxEvaluations = 0;  // 0: the problem's
  bool resume = false, quiet = false, twoStage = false;
  int traceCorrections = -1;  // -1: the problem's optimizer.trace_corrections
  int threads = 0;
};

std::string number(double value, const char* format = "%.4g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// What the terminal says is left: the clock's budget is a bound; an evaluation or ray budget is
// only extrapolated at the pace so far (a traced run's evaluations grow dearer as their rays
// grow: "at most ~8 s left" became 33 s).
std::string remainingText(const DesignSnapshot& s, const OptimizerSpec& spec) {
  const double clock = spec.maxSeconds > 0 ? std::max(0.0, spec.maxSeconds - s.seconds) : -1.0;
  double used = spec.maxEvaluations >= kUnlimitedEvaluations
                    ? 0.0
                    : static_cast<double>(s.evaluations) / static_cast<double>(spec.maxEvaluations);
  const char* by = "evaluation";
  if (spec.maxRays > 0 && static_cast<double>(s.rays) / static_cast<double>(spec.maxRays) > used) {
    used = static_cast<double>(s.rays) / static_cast<double>(spec.maxRays);
    by = "ray";
  }
  const double paced = used >= 1 ? 0.0 : used > 0 ? s.seconds * (1 - used) / used : -1.0;
  if (paced >= 0 && (clock < 0 || paced < clock)) {
    return "  ~" + number(paced, "%.0f") + " s left at this pace (" + by + " budget" +
           (clock >= 0 ? ", at most " + number(clock, "%.0f") + " s" : std::string()) + ")";
  }
  if (clock >= 0) return "  at most " + number(clock, "%.0f") + " s left";
  return "  no budget bound";
}

// Π (2 k_max + 1) saturates at 2^64 − 1 (33 or more exposed vertices at max_steps 2): a bound,
// not a count. The reports say so: null in JSON, empty in CSV, "> 1.8e19" on the terminal.
constexpr std::uint64_t kFamilyBeyondCount = std::numeric_limits<std::uint64_t>::max();

// "rel": Error_used over the designer's initial one, which in a two-stage run's traced stage is
// that stage's start (the fast stage's or the rounds' design), not the problem's start shape as
// in report.json's relative_error: there it says "stage rel".
const char* relativeLabel(bool stageStart) { return stageStart ? " (stage rel " : " (rel "; }

std::string progressLine(const DesignSnapshot& s, const OptimizerSpec& spec, bool traced, bool stageStart) {
  std::ostringstream line;
  const DesignHistoryEntry& last = s.history.back();
  line << "pass " << s.pass << "  " << s.nx << "x" << s.ny << "  exposed " << s.exposedVertices.size() << "/"
       << s.exposedVertices.size() + s.freeVertices.size() << "  family "
       << (last.familySize == kFamilyBeyondCount ? std::string("> 1.8e19") : number(static_cast<double>(last.familySize), "%.3g"))
       << "  evals " << last.evaluations
       << "  Error_used " << number(s.errorUsed) << " +- " << number(s.bar, "%.2g") << relativeLabel(stageStart)
       << number(s.initialError > 0 ? s.errorUsed / s.initialError : 0.0, "%.4f") << ")  ";
  if (s.smoothingDeg > 0) {
    // What the passes minimize while smoothing is on (their "improved" refers to it).
    line << "smoothed " << number(s.searchError) << " (sigma " << number(s.smoothingDeg, "%.3g") << " deg)  ";
  }
  if (traced) {
    line << number(s.seconds > 0 ? static_cast<double>(s.rays) / s.seconds : 0.0, "%.3g") << " rays/s  ";
  } else {
    line << number(s.seconds > 0 ? static_cast<double>(s.evaluations) / s.seconds : 0.0, "%.3g") << " evals/s  ";
  }
  line << number(s.seconds, "%.1f") << " s";
  line << remainingText(s, spec);
  line << "  [" << last.event << "]";
  return line.str();
}

// A history entry the progress line did not show (it shows the newest): its own figures.
std::string entryLine(const DesignHistoryEntry& e, double initialError, bool stageStart) {
  std::ostringstream line;
  line << "pass " << e.pass << "  " << e.nx << "x" << e.ny << "  exposed " << e.exposed << "  evals " << e.evaluations
       << "  Error_used " << number(e.errorUsed) << " +- " << number(e.bar, "%.2g") << relativeLabel(stageStart)
       << number(initialError > 0 ? e.errorUsed / initialError : 0.0, "%.4f") << ")  " << number(e.seconds, "%.1f") << " s  ["
       << e.event << "]";
  return line.str();
}

nlohmann::json historyJson(const DesignHistoryEntry& e) {
  return {{"pass", e.pass},       {"nx", e.nx},       {"ny", e.ny},         {"exposed", e.exposed},
          {"error_used", e.errorUsed}, {"bar", e.bar}, {"step_mm", e.stepMm}, {"smoothing_deg", e.smoothingDeg}, {"family_size", e.familySize == kFamilyBeyondCount ? nlohmann::json() : nlohmann::json(e.familySize)},
          {"evaluations", e.evaluations}, {"rays", e.rays}, {"seconds", e.seconds}, {"event", e.event}};
}

// A two-stage run's fast stage rows first (stage "fast"), then the run's own stage's (its method).
std::string progressCsv(const std::vector<DesignHistoryEntry>& fastStage, const std::vector<DesignHistoryEntry>& history,
                        const std::string& stage) {
  std::ostringstream csv;
  csv << "pass,nx,ny,exposed,error_used,bar,step_mm,smoothing_deg,family_size,evaluations,rays,seconds,event,stage\n";
  csv.precision(10);
  auto rows = [&](const std::vector<DesignHistoryEntry>& entries, const std::string& name) {
    for (const auto& e : entries) {
      csv << e.pass << "," << e.nx << "," << e.ny << "," << e.exposed << "," << e.errorUsed << "," << e.bar << ","
          << e.stepMm << "," << e.smoothingDeg << "," << (e.familySize == kFamilyBeyondCount ? std::string() : std::to_string(e.familySize)) << "," << e.evaluations << "," << e.rays << "," << e.seconds << ","
          << csvField(e.event) << "," << name << "\n";
    }
  };
  rows(fastStage, "fast");
  rows(history, stage);
  return csv.str();
}

// Before the run: an output's place taken by something that is no file (a directory) would
// fail its write after the whole optimization, with the outputs before it written; so would a
// directory this process cannot write (a read-only one ran its 30 s budget, then failed).
// Runs a function when the scope ends (also when an exception leaves it).
class ScopeExit {
 public:
  explicit ScopeExit(std::function<void()> atExit) : atExit_(std::move(atExit)) {}
  ~ScopeExit() { atExit_(); }
  ScopeExit(const ScopeExit&) = delete;
  ScopeExit& operator=(const ScopeExit&) = delete;

 private:
  std::function<void()> atExit_;
};

void refuseOutputsInTheWay(const std::filesystem::path& dir, const std::string& log, const std::string& command,
                           const Problem* problem = nullptr) {
  // An output or the log that is one of the problem's inputs would overwrite it (a problem file
  // called report.json in --out, a target result.ies there; the log appended JSON lines to the
  // problem file, which then no longer parsed).
  auto inputAt = [problem](const std::filesystem::path& path) -> std::optional<std::string> {
    return problem ? problemInputAt(*problem, path) : std::nullopt;
  };
  if (!log.empty() && log != "-") {
    if (const std::optional<std::string> what = inputAt(log)) {
      throw errorAtKey(command, "--log", "'" + log + "' is " + *what + ": the log would append to it; log elsewhere");
    }
  }
  try {
    checkWritable(dir / "report.json");
  } catch (const InputError& error) {
    throw errorAtKey(command, "--out", std::string(error.what()) + " (before the run: its outputs go there)");
  }
  for (const char* name : {"checkpoint.json", "reflector.obj", "reflector.ply", "reflector.stl", "heights.csv", "profile.csv",
                           "result.cgamma", "result.ies", "result.ldt", "report.json", "progress.csv"}) {
    const std::filesystem::path output = dir / name;
    std::error_code error;
    if (std::filesystem::exists(output, error) && !std::filesystem::is_regular_file(output, error)) {
      throw errorAtKey(command, "--out", "'" + output.string() + "' is in the way: it is no file, and the design writes one there");
    }
    if (const std::optional<std::string> what = inputAt(output)) {
      throw errorAtKey(command, "--out", "'" + output.string() + "' is " + *what +
                                             ", and the design writes its " + name + " there: write the design elsewhere");
    }
    // An output that is a symbolic link is written into its file (StagedOutputs): a link into a
    // missing or read-only directory failed after the run, with half the outputs written.
    if (std::filesystem::is_symlink(output, error)) {
      try {
        checkWritable(output);
      } catch (const InputError& failure) {
        throw errorAtKey(command, "--out", std::string(failure.what()) + " (the link '" + output.string() +
                                               "' leads there; before the run: its outputs go there)");
      }
    }
    // A log there would be overwritten by the output at the end (the report replaced it silently).
    if (!log.empty() && log != "-" && resolvedPath(log) == resolvedPath(output)) {
      throw errorAtKey(command, "--log", "'" + log + "' is the design's own " + name + ": log elsewhere");
    }
  }
}

void runDesign(const DesignOptions& options) {
  const std::uint64_t pathsAtStart = pathsTracedInProcess();
  // From here on a signal asks for a clean stop (also while the target is simulated).
  StopSignalGuard signals;
  Problem problem = loadProblem(options.problem);
  DesignSettings settings = designSettingsFromProblem(problem);
  if (!options.method.empty()) {
    if (options.method != "trace" && options.method != "fast") {
      throw errorAtKey("design", "--method", "expected trace or fast, got '" + options.method + "'");
    }
    settings.method = options.method == "fast" ? SimulationMethod::Fast : SimulationMethod::Trace;
  }
  if (!options.optimizer.empty()) {
    OptimizerAlgorithm algorithm{};
    if (!parseOptimizerAlgorithm(options.optimizer, algorithm)) {
      throw errorAtKey("design", "--optimizer",
                       "expected paper, praxis, sbplx, bobyqa, annealing, cmaes, lbfgs, lm or continuation, got '" + options.optimizer + "'");
    }
    chooseAlgorithm(settings.optimizer, algorithm);  // (two_stage follows it unless the problem gave it)
  }
  if (options.maxEvaluations > 0) {
    settings.optimizer.maxEvaluations = options.maxEvaluations;
    settings.optimizer.maxEvaluationsGiven = true;
  }
  // (A time budget without an evaluation budget: the clock ends the run — a fast run's conic
  // start alone spends 65 000 of the default 100 000 evaluations on a 4 × 8 lattice.)
  if (options.maxSeconds >= 0) setTimeBudget(settings.optimizer, options.maxSeconds);
  if (options.twoStage) {
    if (settings.method != SimulationMethod::Trace) {
      throw errorAtKey("design", "--two-stage",
                       "needs the tracer (--method trace or simulation.method \"trace\"): a fast run has no second stage");
    }
    settings.optimizer.twoStage = true;
  }
  if (options.traceCorrections >= 0) {
    if (settings.method != SimulationMethod::Trace) {
      throw errorAtKey("design", "--trace-corrections",
                       "needs the tracer (--method trace or simulation.method \"trace\"): the rounds correct the fast "
                       "method by traced measurements");
    }
    settings.optimizer.traceCorrections = options.traceCorrections;
    if (options.traceCorrections > 0) settings.optimizer.twoStage = true;
  }
  // The problem's two-stage keys under the fast method: a note, as the command line's refusal
  // would stop a script looping over both methods with one problem (they were ignored unsaid).
  if (settings.method == SimulationMethod::Fast && !options.quiet &&
      ((settings.optimizer.twoStageGiven && settings.optimizer.twoStage) || settings.optimizer.traceCorrections > 0)) {
    std::cerr << "note: " << options.problem << ": key 'optimizer."
              << (settings.optimizer.traceCorrections > 0 ? "trace_corrections" : "two_stage")
              << "' acts with the tracer only: this fast run has one stage\n";
  }
  if (!options.quiet) {
    if (auto note = optimizerKeysNotActing(problem.optimizer, settings.optimizer, settings.method)) {
      std::cerr << "note: " << options.problem << ": " << *note << "\n";
    }
  }
  settings.threads = options.threads;
  const OptimizerSpec requested = settings.optimizer;  // the budgets as given (a fast stage spends some)
  const OutputDirectory out(options.out, "design", "--out");  // removed again if still empty at the end
  const std::filesystem::path& dir = out.path();
  const std::filesystem::path checkpointPath = dir / "checkpoint.json";
  refuseOutputsInTheWay(dir, options.log, "design", &problem);
  const DirectoryLock lock(dir, "design", "--out");  // (held to the end: one run a directory)
  // With correction rounds the rounds' checkpoint is the run's last (the traced stage only
  // measures the best round's design; its one pass left a checkpoint whose finish reason
  // disagreed with the report's).
  const bool corrected = settings.method == SimulationMethod::Trace && settings.optimizer.traceCorrections > 0;
  if (!corrected) settings.checkpointPath = checkpointPath;
  const bool traced = settings.method == SimulationMethod::Trace;
  // Two-stage: the fast stage first (a resumed run continues its traced stage from the checkpoint).
  // The checkpoint is read and checked before any warning is printed: a refused resume says only why.
  std::optional<FastStage> fastStage;
  // A resumed run reads its checkpoint first: the fast stage it records is the traced stage's
  // start and budget, and is compared with its best at the end as in the run it continues.
  nlohmann::json resumed;
  bool resumedWithoutFastStage = false;  // said once the checkpoint is known to be this run's
  bool resumedStage = false;             // the checkpoint is the fast stage's or the rounds' (isStageCheckpoint)
  if (options.resume) {
    if (!std::filesystem::exists(checkpointPath)) {
      throw errorAtKey("design", "--resume", "no checkpoint in '" + options.out + "' to resume from");
    }
    const std::string checkpointText = readFile(checkpointPath);
    try {
      // (A key given twice, in a hand-edited checkpoint, kept the last silently.)
      resumed = nlohmann::json::parse(checkpointText,
                                      strictJsonCallback(checkpointPath.string(), 64, "not a design's checkpoint"));
    } catch (const nlohmann::json::parse_error& e) {
      throw jsonParseError(e, checkpointText, checkpointPath.string());
    } catch (const nlohmann::json::exception& e) {
      throw errorInFile(checkpointPath.string(), std::string("invalid JSON: ") + e.what());
    }
    if (isStageCheckpoint(resumed)) {
      checkStageCheckpoint(resumed, problem, settings, checkpointPath.string());
      resumedStage = true;
    } else if (corrected) {
      // (Resumed as a traced stage it searched with the whole budget and called that the rounds.)
      checkCheckpointProblem(resumed, problem, checkpointPath.string());
      throw errorAtKey(checkpointPath.string(), "stage",
                       "is missing: this checkpoint was written by a traced stage or a run without correction rounds, "
                       "which a run with optimizer.trace_corrections does not continue (resume it without them)");
    } else if (std::optional<FastStageRecord> record = Designer::fastStageIn(resumed, problem, checkpointPath.string())) {
      fastStage = resumeFastStage(problem, settings, *record);
    } else {
      resumedWithoutFastStage = traced && settings.optimizer.twoStage;
    }
    if (!resumedStage) {
      // The designer's own keys too, on a probe that needs no target (the run's designer restores
      // it again once the target is made): a damaged history was refused after the warnings and
      // the target's trace.
      CGammaMatrix none = targetGridFromProblem(problem);
      std::fill(none.values.begin(), none.values.end(), 0.0);
      Designer probe(problem, std::move(none), settings);
      probe.restore(resumed, checkpointPath.string());
    }
  }
  // Every warning on the terminal goes into report.json's warnings too (the problem's, its lamp
  // file's, the start's and the symmetry's were left out).
  std::vector<std::string> runWarnings;
  auto warn = [&runWarnings](const std::string& warning) {
    std::cerr << "warning: " << warning << "\n";
    runWarnings.push_back(warning);
  };
  for (const auto& warning : problem.warnings) warn(warning);
  // As simulate says it (helper-83: a fast design wrote result.* without the diffuse light, unsaid).
  if (const Material material = materialFromProblem(problem);
      settings.method == SimulationMethod::Fast && material.model == MaterialModel::Phong && material.diffuse > 0) {
    warn("the fast method is perfectly specular: the Phong diffuse part is ignored (the search and result.* leave it out)");
  }
  std::vector<std::string> startWarnings;  // (a heights CSV on other bounds: resampled)
  const ReflectorSurface start = measuredStartSurface(problem, &startWarnings);
  for (const auto& warning : startWarnings) warn(warning);
  if (auto warning = lampAboveReflectorWarning(meshView(start.mesh()), lampFromProblem(problem),
                                               "the start shape")) {
    warn(*warning);
  }
  {
    // A symmetry the border does not have applies to part of the lattice only.
    const Lattice startLattice = problem.lattice();
    const ParameterMap map(startLattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
    if (auto warning = map.unmatchedWarning()) warn(*warning);
    if (auto warning = cellSplitWarning(problem, startLatticeSize(problem))) warn(*warning);
  }
  // Every lattice the doublings can reach, tessellated now: a border the finer ones cannot
  // resolve is refused before any work, not when the run reaches that level. Built elsewhere
  // before any work already: the start's lattice (above), the finest when the target is a shape
  // (the target's), every one under grid.tessellation "mirrored" (cellSplitWarning). 0.01–0.03 s
  // for the assets; a 4 096-segment circle from 64 x 64 to 1 024 x 1 024 took 25 s with the finest
  // built here too (helper-75).
  if (!problem.grid.mirroredCells) {
    for (Lattice level = problem.lattice(); canDouble(level, problem.grid.maxNx, problem.grid.maxNy);) {
      level = level.withResolution(2 * level.nx(), 2 * level.ny());
      const bool finest = !canDouble(level, problem.grid.maxNx, problem.grid.maxNy);
      if (!finest || problem.target.fromFile) (void)ReflectorSurface(level);
    }
  }

  // The log opened before any work (a bad path was refused after the fast stage and the target's trace).
  // "--log -": the JSON lines on stdout, for a pipe (with --quiet, so no progress line mixes in;
  // it made a file called "-").
  std::ofstream logFile;
  std::ostream* log = nullptr;
  // A log this run made and never wrote to (it was refused after the log was opened: a checkpoint
  // of another method, a key the run cannot honour) is removed again, not left empty.
  bool logMadeHere = false;
  const ScopeExit removeEmptyLog([&] {
    if (!logMadeHere) return;
    logFile.close();
    std::error_code error;
    if (std::filesystem::file_size(options.log, error) == 0 && !error) std::filesystem::remove(options.log, error);
  });
  if (options.log == "-") {
    if (!options.quiet) {
      throw errorAtKey("design", "--log", "'-' writes the JSON lines to stdout: add --quiet, so the progress lines do not mix with them");
    }
    log = &std::cout;
  } else if (!options.log.empty()) {
    std::error_code error;
    // (A link, dangling or not, is the user's: never removed.)
    logMadeHere = !std::filesystem::exists(std::filesystem::symlink_status(options.log, error));
    logFile.open(options.log, std::ios::app);
    if (!logFile) {
      // Why (a directory, or a path in a missing one, said only "cannot write 'x'"; helper-72).
      try {
        checkWritable(options.log);
      } catch (const InputError& e) {
        throw errorAtKey("design", "--log", e.what());
      }
      throw errorAtKey("design", "--log", "cannot write '" + options.log + "'");
    }
    log = &logFile;
  }

  // A target file's warnings (light outside target_grid, more than the lamp sends) before any
  // work: a two-stage run would say them only after its fast stage.
  if (problem.target.fromFile) {
    std::vector<std::string> fileWarnings;
    targetDistribution(problem, targetGridFromProblem(problem), options.threads, settings.method, &fileWarnings);
    for (const auto& warning : fileWarnings) warn(warning);
  }
  // A checkpoint write a kill cut between its write and its rename left its temporary file
  // (the checkpoint stayed the previous one; helper-78): removed, its writer gone, once the
  // run is past every check that refuses it (a refused run leaves DIR as it was).
  removeStaleTemporaries(checkpointPath);
  // Long phases inside a step (the conic start) report on the terminal as they go.
  std::function<void(const std::string&)> activity;
  if (!options.quiet) activity = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  // One line per pass kept in a stage's history (a pass dropped at the clock adds none), on the
  // terminal (prefix: a two-stage run's fast stage says so) and in the log (with its stage).
  auto reportPasses = [&](const char* stage, const char* prefix, std::size_t& reported, const DesignSnapshot& snapshot,
                          const OptimizerSpec& budgets, bool tracedStage, bool stageStart) {
    if (snapshot.history.size() <= reported) return;
    // Every entry new since the last call (a conic start adds the initial one and its own).
    if (log) {
      for (std::size_t k = reported; k < snapshot.history.size(); ++k) {
        nlohmann::json line = historyJson(snapshot.history[k]);
        line["stage"] = stage;
        *log << line.dump() << "\n";
      }
      *log << std::flush;
    }
    if (!options.quiet) {
      // The entries before the newest (the initial one under a conic start): a line each.
      for (std::size_t k = reported; k + 1 < snapshot.history.size(); ++k) {
        std::cout << prefix << entryLine(snapshot.history[k], snapshot.initialError, stageStart) << "\n";
      }
      std::cout << prefix << progressLine(snapshot, budgets, tracedStage, stageStart) << "\n" << std::flush;
    }
    reported = snapshot.history.size();
  };
  // An earlier run's checkpoint, which this run replaces with its own as it goes; if it wrote
  // none (stopped at once), that one goes with the outputs, or a --resume would continue the
  // earlier run. (Removed here, a run refused later would have lost it.)
  std::optional<std::filesystem::file_time_type> earlierCheckpoint;
  if (!options.resume) {
    std::error_code error;
    const auto written = std::filesystem::last_write_time(checkpointPath, error);
    if (!error) earlierCheckpoint = written;
  }
  if (!options.resume || resumedStage) {
    // (Resumed from the fast stage or the rounds: the fast designer or the rounds go on, and the
    // traced stage starts afresh as in the run it continues.)
    if (!options.quiet && traced && settings.optimizer.twoStage) {
      std::cout << "fast stage " << problem.name << (resumedStage ? ", resumed" : "") << "\n" << std::flush;
    }
    const bool twoStage = traced && settings.optimizer.twoStage;
    // (A resumed fast stage's restored history is in the log already.)
    std::size_t fastReported = 0;
    if (resumedStage && resumed.at("stage") == "fast" && resumed.contains("fast_designer") &&
        resumed.at("fast_designer").is_object() && resumed.at("fast_designer").contains("history")) {
      fastReported = resumed.at("fast_designer").at("history").size();
    }
    fastStage = runFastStage(problem, settings, activity,
                             {twoStage || resumedStage ? checkpointPath : std::filesystem::path(), resumedStage ? &resumed : nullptr},
                             [&](const DesignSnapshot& snapshot, const OptimizerSpec& budgets) {
                               reportPasses("fast", "fast ", fastReported, snapshot, budgets, false, false);
                             },
                             [&](const nlohmann::json& round) {
                               // (A round's figures as report.json's corrections.rounds hold them.)
                               if (!log) return;
                               nlohmann::json line = round;
                               line["stage"] = "correction";
                               *log << line.dump() << "\n" << std::flush;
                             });
    // Stopped before the fast stage's first evaluation: there is no design to measure (the
    // report said "kept the fast stage's design" with errors of 0 for the start; helper-72).
    if (fastStage && stopSignalReceived() && fastStage->evaluations() == 0) {
      throw Interrupted(options.resume ? "stopped before the resumed run's first evaluation: nothing written (the checkpoint stays)"
                                       : "stopped before the first evaluation: nothing written");
    }
    // Stopped there: the traced stage only measures, and the checkpoint stays the stage's.
    if (fastStage && stopSignalReceived()) settings.checkpointPath.clear();
    if (fastStage && !options.quiet) {
      const FastStageRecord& s = fastStage->record;
      std::cout << "fast stage " << s.finishReason << " after " << s.passes << " passes, " << s.evaluations
                << " evaluations, " << number(s.wallSeconds, "%.1f") << " s: fast Error_used "
                << number(s.initialFastError) << " -> " << number(s.finalFastError) << " on " << settings.startLattice->nx() << "x" << settings.startLattice->ny();
      if (!fastStage->corrections.empty()) {
        const CorrectionRound& first = fastStage->corrections.front();
        double best = first.tracedBefore;
        for (const CorrectionRound& round : fastStage->corrections) best = std::min(best, round.tracedAfter);
        std::cout << "; " << fastStage->corrections.size() << " correction rounds: traced " << number(first.tracedBefore)
                  << " -> " << number(best);
      }
      // (Stopped: the traced stage only measures the design for the outputs.)
      std::cout << (stopSignalReceived() ? "; stopped: measuring its design\n" : "; tracing from its design\n") << std::flush;
    }
  }
  CGammaMatrix grid = targetGridFromProblem(problem);
  std::vector<std::string> targetWarnings;
  // A stop during the fast stage still measures its design, against the traced target; a stop
  // while the target is traced ends the run with nothing written (the first Ctrl-C went unheard
  // through a long trace; helper-72).
  const bool stoppedBeforeTarget = stopSignalReceived();
  if (stoppedBeforeTarget && !fastStage) {
    throw Interrupted(options.resume ? "stopped before the resumed run's first evaluation: nothing written (the checkpoint stays)"
                                     : "stopped before the first evaluation: nothing written");
  }
  const bool tracedTarget = settings.method == SimulationMethod::Trace && !problem.target.fromFile;
  // The correction rounds traced it (the same rays, seed and grid): not traced again, so a stop
  // after the rounds goes on to measure their design (it ended "nothing written" while the
  // target was traced a second time; helper-78).
  const bool roundsTraced = tracedTarget && fastStage && !fastStage->tracedTarget.values.empty();
  if (stoppedBeforeTarget && tracedTarget && !roundsTraced && !options.quiet) {
    std::cout << "stopped    tracing the target (" << problem.target.rays
              << " rays) to measure the design against; Ctrl-C again quits without writing\n"
              << std::flush;
  }
  CGammaMatrix target;
  try {
    if (roundsTraced) {
      target = fastStage->tracedTarget;
      targetWarnings = targetShapeWarnings(problem);
    } else {
      target = targetDistribution(problem, grid, options.threads, settings.method,
                                  problem.target.fromFile ? nullptr : &targetWarnings,
                                  [stoppedBeforeTarget] { return !stoppedBeforeTarget && stopSignalReceived(); });
    }
  } catch (const Interrupted& stopped) {
    throw Interrupted(std::string("stopped while tracing the target (") + stopped.what() + "): nothing written" +
                      (fastStage ? "; the fast stage's checkpoint stays, --resume goes on from it" : ""));
  } catch (const InputError&) {
    // The traced target refused after this run's fast stage (a shape with no light on the target
    // grid, which the fast method's exact direct light had lit): its checkpoint goes too, so that
    // nothing is left of a refused run; a resumed run's checkpoint was there before and stays.
    if (fastStage && !options.resume) {
      std::error_code ignored;
      std::filesystem::remove(checkpointPath, ignored);
    }
    throw;
  }
  for (const auto& warning : targetWarnings) warn(warning);
  Designer designer(problem, target, settings);
  if (options.resume && !resumedStage) {
    designer.restore(resumed, checkpointPath.string());
    if (resumedWithoutFastStage) {
      warn(checkpointPath.string() +
           " holds no fast stage (written before checkpoints carried it, 2026-12-24, or by a run that was not "
           "two-stage): the resumed run traces on without comparing a fast stage's design, and its report has "
           "no fast_stage");
    }
  } else if (fastStage) {
    designer.setFastStageRecord(fastStage->record);
  }

  const OptimizerSpec spec = settings.optimizer;
  if (!options.quiet) {
    std::cout << "design     " << problem.name << ": " << optimizerAlgorithmName(spec.algorithm) << " optimizer, "
              << (traced ? "traced" : "fast") << " simulation, lattice " << problem.grid.nx << "x" << problem.grid.ny
              << " up to " << problem.grid.maxNx << "x" << problem.grid.maxNy << (options.resume ? ", resumed" : "")
              << "\n"
              << std::flush;
  }
  // (A resumed run's restored history is in the log already: only what follows is new.)
  std::size_t reported = options.resume && !resumedStage ? designer.snapshot().history.size() : 0;
  designer.setPassListener([&](const DesignSnapshot& snapshot) {
    // (Over the fast design when there was a fast stage: a one-stage checkpoint resumed with
    // --two-stage goes on from the problem's start.)
    reportPasses(traced ? "trace" : "fast", "", reported, snapshot, spec, traced, traced && fastStage.has_value());
  });

  if (activity) designer.setActivityListener(activity);

  runDesignerToEnd(designer);
  DesignSnapshot snapshot = designer.snapshot();

  // The final accuracy: the initial and the final design measured alike (raysMax, one seed).
  DesignMeasurement measurement = measureDesign(problem, target, designer, settings);
  const Lattice& lattice = measurement.lattice;
  const std::vector<double>& heights = measurement.heights;
  const Evaluation& initial = measurement.initial;
  const Evaluation& final = measurement.final;

  // Outputs, together or not at all: a write that fails (a full disk) leaves DIR as it was.
  StagedOutputs staged(dir);
  const bool rotational = problem.symmetry == SymmetryKind::Rotational;
  ReflectorSurface surface(lattice);
  surface.setHeights(heights);
  // A design the lamp is not under (an uplight's target cut to a 0–90° grid lay flat at z = 0).
  if (auto warning = lampAboveReflectorWarning(meshView(surface.mesh()), lampFromProblem(problem), "the design")) {
    warn(*warning);
  }
  staged.write([&] {
    for (const char* name : {"reflector.obj", "reflector.ply", "reflector.stl"}) writeMesh(staged.stagedPath(name), surface.mesh());
    writeHeightsCsv(staged.stagedPath("heights.csv"), lattice, heights);
    // A rotational design's profile, the table a spinning or turning shop works from.
    if (rotational) {
      const ParameterMap map(lattice, problem.symmetry, Vec2(problem.lamp.positionMm.x, problem.lamp.positionMm.y));
      ProfileTable profile = profileOfDesign(map, lattice, heights);
      profile.lampHeightMm = problem.lamp.positionMm.z;
      writeProfileCsv(staged.stagedPath("profile.csv"), profile);
    }
  });
  PhotometricFile output;
  output.source = options.problem;
  output.version = "reflector design";
  output.lampLumens = lampFromProblem(problem).fluxLm;
  output.lampCount = 1;
  output.manufacturer = "reflector";
  output.luminaireName = problem.name;
  output.metadata = luminaireMetadata(problem, !traced);
  output.matrix = final.farField;
  for (const char* name : {"result.cgamma", "result.ies", "result.ldt"}) {
    output.format = formatForExtension(dir / name);
    std::vector<std::string> written;  // what the file's text could not hold as it was (a name beyond ASCII in result.ies)
    staged.write([&] { writePhotometricFile(staged.stagedPath(name), output, &written); });
    for (const std::string& warning : written) warn((dir / name).string() + ": " + warning);
  }
  // A fast design's far field checked against a finer split (as simulate does): said beside the
  // note that result.* hold the fast method's far field, in report.json as fast_split_check.
  std::optional<FastSplitCheck> splitCheck;
  if (!traced) {
    FastOptions fastOptions = fastOptionsFromProblem(problem);
    if (options.threads > 0) fastOptions.threads = options.threads;
    const Lamp lamp = lampFromProblem(problem);
    const double reflectance = fastReflectance(materialFromProblem(problem));
    const TriangleMeshView mesh = meshView(surface.mesh());
    splitCheck = checkFastSplit(mesh, lamp, reflectance, grid, fastOptions,
                                fastFarField(mesh, lamp, reflectance, grid, fastOptions).farField);
  }
  nlohmann::json report;
  report["problem"] = problem.name;
  // What made it, for a report read weeks later: the tool's version and the threads it was given
  // (0: every core), the cores it could use (TBB's count under the process's CPU affinity, what
  // threads 0 runs on) and the machine's.
  report["tool"] = {{"version", std::string("reflector ") + REFLECTOR_VERSION},
                    {"threads", options.threads},
                    {"threads_available", defaultThreadCount()},
                    {"hardware_threads", std::thread::hardware_concurrency()}};
  report["algorithm"] = optimizerAlgorithmName(spec.algorithm);
  report["method"] = traced ? "trace" : "fast";
  // After correction rounds the traced stage only measured their design: they say how it ended.
  report["finish_reason"] =
      fastStage && !fastStage->correctionsFinish.empty() ? fastStage->correctionsFinish : snapshot.finishReason;
  // A stop that came after the search had ended (during the final measurement): the outputs are
  // the whole run's, as finish_reason says; the exit status is still the signal's (130, 143).
  // (A stop in a two-stage run's fast stage stopped the search even when the traced stage, which
  // then only measures, ends on the clock.)
  auto stoppedReason = [](const std::string& reason) { return reason.rfind("stopped", 0) == 0; };
  const bool stoppedInSearch = stoppedReason(report["finish_reason"].get<std::string>()) ||
                               (fastStage && stoppedReason(fastStage->record.finishReason));
  const bool stoppedAfterSearch = stopSignalReceived() && !stoppedInSearch;
  report["stopped_after_search"] = stoppedAfterSearch;
  report["final_rays"] = traced ? spec.raysMax : 0;
  // (helper-83: the measurements could not be repeated from the outputs alone.)
  report["final_seed"] = traced ? nlohmann::json(measurement.seed) : nlohmann::json();
  report["initial_error"] = {{"error_used", initial.errorUsed}, {"bar", initial.bar}};
  report["final_error"] = {{"error_used", final.errorUsed}, {"bar", final.bar}};
  // (null when the start's error is 0, which it meets the target exactly: 0 / 0 read as 0, a
  // perfect score; helper-77.)
  report["relative_error"] = initial.errorUsed > 0 ? nlohmann::json(final.errorUsed / initial.errorUsed) : nlohmann::json();
  // Under rotational symmetry: the final Error_2 as the C-averaged error and the C ripple (in
  // quadrature), what a profile can move and what is the lattice's C pattern.
  if (rotational && final.farField.cCount() > 1) {
    const Error2Split split = error2Split(final.farField, target);
    report["final_error2_split"] = {{"c_average", split.cAverage}, {"c_ripple", split.ripple}};
  }
  report["relative_to_target"] = relativeError2(final.farField, target);
  // A two-stage run's evaluations and seconds count both stages (as the experiment tables do);
  // its passes, levels and history are the traced stage's, the fast stage's are in fast_stage.
  report["evaluations"] = snapshot.evaluations + (fastStage ? fastStage->evaluations() : 0);
  report["rays_traced"] = snapshot.rays + (fastStage ? fastStage->correctionRays : 0);
  // Every path this invocation traced: the target's, the passes dropped at the clock (which
  // rays_traced leaves out, as a resumed run redoes them), the correction rounds, the measurements.
  report["rays_traced_all"] = pathsTracedInProcess() - pathsAtStart;
  report["wall_seconds"] = snapshot.seconds + (fastStage ? fastStage->record.wallSeconds : 0.0);
  report["passes"] = snapshot.pass;
  // Where the design sits: the problem as given (its lamp, border, case and material; paths in
  // it relative to problem_file), so a shop and a lab can place the lamp from the outputs alone.
  report["problem_file"] = std::filesystem::absolute(problem.source).lexically_normal().string();
  // (As read: the file may have changed since, or been a pipe; it was read again here, and an
  // embedded problem's was null.)
  report["problem_input"] = problem.input;
  report["warnings"] = runWarnings;  // every warning the run printed
  if (splitCheck && (splitCheck->checked || !splitCheck->skipped.empty())) report["fast_split_check"] = fastSplitCheckJson(*splitCheck);
  // The budgets the run was given (null: unlimited).
  auto limit = [](auto value, bool unlimited) { return unlimited ? nlohmann::json() : nlohmann::json(value); };
  report["budgets"] = {{"max_evaluations", limit(requested.maxEvaluations, requested.maxEvaluations >= kUnlimitedEvaluations)},
                       {"max_rays", limit(requested.maxRays, requested.maxRays == 0)},
                       {"max_seconds", limit(requested.maxSeconds, requested.maxSeconds <= 0.0)}};
  // How its cells were split: "mirrored" only where grid.tessellation asked and the border is symmetric.
  report["lattice"] = {{"nx", lattice.nx()}, {"ny", lattice.ny()}, {"tessellation", surface.mirrored() ? "mirrored" : "paper"}};
  // Which design was handed out: a kept pass is in the history; work the clock cut is not (a
  // resumed run redoes it), nor is it in levels, so this is where a cut conic start's design shows.
  report["design_source"] = measurement.source;
  report["levels"] = nlohmann::json::array();
  for (const auto& level : snapshot.levels) {
    report["levels"].push_back({{"nx", level.nx}, {"ny", level.ny}, {"passes", level.passes},
                                {"exposed_vertices", level.exposedVertices}, {"error_used", level.errorUsed},
                                {"bar", level.bar}});
  }
  if (fastStage) {
    const FastStageRecord& s = fastStage->record;
    report["fast_stage"] = {{"finish_reason", s.finishReason},
                            {"evaluations", s.evaluations},
                            {"passes", s.passes},
                            {"wall_seconds", s.wallSeconds},
                            {"initial_fast_error", s.initialFastError},
                            {"final_fast_error", s.finalFastError},
                            {"kept", measurement.keptStart}};
    report["fast_stage"]["history"] = nlohmann::json::array();
    for (const auto& entry : s.history) report["fast_stage"]["history"].push_back(historyJson(entry));
    if (!fastStage->corrections.empty()) {
      nlohmann::json rounds = nlohmann::json::array();
      for (const CorrectionRound& round : fastStage->corrections) {
        rounds.push_back({{"traced_before", round.tracedBefore}, {"bar_before", round.barBefore},
                          {"fast_after", round.fastAfter}, {"traced_after", round.tracedAfter},
                          {"bar_after", round.barAfter}, {"kept", round.kept},
                          {"kept_within_bars", round.keptWithinBars()}, {"evaluations", round.evaluations},
                          {"seconds", round.seconds}});
      }
      report["fast_stage"]["corrections"] = rounds;
      report["fast_stage"]["correction_rays"] = fastStage->correctionRays;
    }
  }
  // What a maker asks of the shape: how much steeper and larger it is than its border's plane.
  const nlohmann::ordered_json shape = meshSummaryJson("reflector.obj", surface.mesh(), problem.caseHeightMm);
  report["surface"] = {{"area_mm2", shape["area_mm2"]},
                       {"projected_area_mm2", shape["projected_area_mm2"]},
                       {"slope_deg", shape["slope_deg"]},
                       {"steep_area_share", shape["steep_area_share"]}};
  report["history"] = nlohmann::json::array();
  for (const auto& entry : snapshot.history) report["history"].push_back(historyJson(entry));
  staged.write([&] {
    writeFileAtomic(staged.stagedPath("report.json"), report.dump(2) + "\n");
    writeFileAtomic(staged.stagedPath("progress.csv"),
                    progressCsv(fastStage ? fastStage->record.history : std::vector<DesignHistoryEntry>{}, snapshot.history,
                                traced ? "trace" : "fast"));
    {
      const ForcedExitHold hold;  // (a second Ctrl-C now would leave old and new outputs mixed)
      staged.commit();
      std::error_code error;
      if (earlierCheckpoint && std::filesystem::last_write_time(checkpointPath, error) == *earlierCheckpoint && !error) {
        std::filesystem::remove(checkpointPath, error);
      }
      // An earlier rotational design's profile would describe another reflector than these files.
      if (!rotational && std::filesystem::is_regular_file(dir / "profile.csv", error)) {
        std::filesystem::remove(dir / "profile.csv", error);
      }
    }
  });

  if (!options.quiet) {
    // As the report says it (a two-stage run: both stages' evaluations and seconds, the
    // correction rounds' finish; the traced stage alone said "time budget spent … 0.0 s").
    // (A colon, not "after": reasons such as "… after 0 of 2 correction rounds" have their own.)
    std::cout << "finished   " << report["finish_reason"].get<std::string>() << ": " << snapshot.pass << " passes, "
              << report["evaluations"].get<std::uint64_t>() << " evaluations, "
              << number(report["wall_seconds"].get<double>(), "%.1f") << " s\n";
    std::cout << "Error_used initial " << number(initial.errorUsed) << " +- " << number(initial.bar, "%.2g") << ", final "
              << number(final.errorUsed) << " +- " << number(final.bar, "%.2g")
              << (initial.errorUsed > 0 ? " (relative " + number(final.errorUsed / initial.errorUsed, "%.4f") + ")"
                                        : std::string(" (no relative error: the start's is 0, it meets the target)"))
              << "\n";
    if (stoppedAfterSearch) {
      std::cout << "note       the stop came after the search had ended: these outputs are the whole run's (exit status "
                   "as for any stop)\n";
    }
    std::cout << "design     " << lattice.nx() << "x" << lattice.ny() << ", " << measurement.source << "\n";
    std::cout << "surface    slopes up to " << number(shape["slope_deg"]["max"].get<double>(), "%.3g") << " deg (area mean "
              << number(shape["slope_deg"]["area_mean"].get<double>(), "%.3g") << "), "
              << number(100.0 * shape["steep_area_share"]["over_80_deg"].get<double>(), "%.3g")
              << " % of the area steeper than 80 deg\n";
    if (measurement.keptStart && corrected) {
      // (It said "the fast stage's design: the traced stage did not move from it" of a kept round's.)
      // (When no round traced better, that best is the fast stage's design, as the design line says.)
      const bool roundsRan = fastStage && !fastStage->corrections.empty();
      std::cout << (!roundsRan ? "kept       the fast stage's design: no correction round ran (the traced stage only measures it)\n"
                    : settings.startSource == "the fast stage's design"
                        ? "kept       the fast stage's design: no correction round traced better (the traced stage only measures it)\n"
                        : "kept       the correction rounds' best (the traced stage only measures it)\n");
    } else if (measurement.keptStart) {
      std::cout << (measurement.tracedMoved ? "kept       the fast stage's design: at the final accuracy it beats the traced stage's\n"
                                            : "kept       the fast stage's design: the traced stage did not move from it\n");
    }
    std::cout << "wrote      " << dir.string() << "/{reflector.obj,.ply,.stl, heights.csv, " << (rotational ? "profile.csv, " : "")
              << "result.cgamma,.ies,.ldt, report.json, progress.csv}\n";
    if (!traced) {
      // (The fast model's candela: a built part differs by what its hypotheses leave out.)
      std::cout << "note       result.* hold the fast method's far field (one specular bounce, no shadows); the traced one:\n"
                   "           reflector simulate " << options.problem << " --reflector " << (dir / "reflector.obj").string()
                << " --method trace --out traced.ies\n";
      if (splitCheck && splitCheck->significant()) {
        std::cout << "           sampled coarsely: split finer (pieces up to " << number(splitCheck->finerWidestDeg, "%.3g")
                  << " deg across instead of " << number(splitCheck->widestDeg, "%.3g") << ") it moves by "
                  << fastSplitMoved(*splitCheck) << " (simulation.fast_subtriangle_deg)\n";
      } else if (splitCheck && !splitCheck->skipped.empty()) {
        std::cout << "           " << fastSplitNote(*splitCheck) << "\n";
      }
    }
  }
}

}  // namespace

void addDesignCommand(CLI::App& app) {
  auto* command = app.add_subcommand("design", "Design a reflector whose far field matches the problem's target");
  command->footer(
      "Example:\n  reflector design assets/problems/example.json --method fast --out design-A\n"
      "  reflector design assets/problems/example.json --method fast --out design-A --resume\n\n"
      "Runs the problem's optimizer block (default: continuation, two-stage when traced; 'paper': the\n"
      "paper's Status-ordered brute force) from the start\n"
      "shape on grid.nx x grid.ny, adding vertices and doubling the lattice up to grid.max_nx x grid.max_ny.\n"
      "One line per pass; Ctrl-C (SIGINT) or SIGTERM stops cleanly, writes the best so far and exits 130\n"
      "(143); a second Ctrl-C ends it at once. A checkpoint\n"
      "(DIR/checkpoint.json) is written after every pass and every phase of the conic start;\n"
      "--resume continues from it to the same end.\n"
      "--two-stage (optimizer.two_stage): a traced run first designs with the fast method for a quarter\n"
      "of --max-seconds, then traces from that design; --resume continues the stage (or correction\n"
      "round) the checkpoint was written in.\n"
      "--trace-corrections K (optimizer.trace_corrections; implies --two-stage): the traced stage is K\n"
      "rounds of the fast search against the target corrected by the tracer's measure of the fast\n"
      "method's error at the current design: the fast stage has 1 - K/8 of --max-seconds (at least a\n"
      "quarter), each round an equal share of what it leaves (an eighth each when it uses all of it).");
  auto options = std::make_shared<DesignOptions>();
  command->add_option("PROBLEM", options->problem, "Problem file (.json)")->required()->check(nonEmptyPath("a problem file (.json)"));
  command->add_option("--out", options->out, "Output directory")->required()->check(nonEmptyPath("a directory"));
  command->add_option("--method", options->method, "trace or fast (default: the problem's simulation.method)");
  command->add_option("--optimizer", options->optimizer, "paper, praxis, sbplx, bobyqa, annealing, cmaes, lbfgs, lm or continuation");
  command->add_option("--max-seconds", options->maxSeconds, "Wall-time budget (default: optimizer.max_seconds)")
      ->check(finiteRange(0.0, 1e9));
  command->add_option("--max-evaluations", options->maxEvaluations,
                      "Evaluation budget (default: optimizer.max_evaluations; else 100000, unlimited with a time budget)")
      ->transform(wholeNumber(1, kUnlimitedEvaluations));  // (optimizer.max_evaluations's range: its largest is "unlimited")
  command->add_flag("--resume", options->resume, "Continue from DIR/checkpoint.json");
  command->add_flag("--two-stage", options->twoStage,
                    "Traced runs: design with the fast method first (a quarter of the time), then trace from it");
  command->add_option("--trace-corrections", options->traceCorrections,
                      "Traced two-stage runs: rounds of the fast search against the traced-corrected target")
      ->transform(wholeNumber(0, 1000));
  command->add_flag("--quiet", options->quiet, "No progress output");
  command->add_option("--log", options->log, "Append one JSON line per pass to this file ('-': stdout, with --quiet)")
      ->check(nonEmptyPath("a file, or '-' for stdout"));
  command->add_option("--threads", options->threads, "Threads (default: all cores)")->transform(wholeNumber(0, 1024));
  command->callback([options] { runDesign(*options); });
}

void addDemoCommand(CLI::App& app) {
  auto* command = app.add_subcommand("demo", "Run the inverse design on the embedded paper-A (coarse) problem");
  command->footer(
      "Example:\n  reflector demo\n  reflector demo --out my-demo --method fast --max-seconds 30\n\n"
      "Writes the embedded problem (assets/problems/coarse/paper-A.json: a 200 x 100 mm reflector, 60 mm\n"
      "case, isotropic lamp, glossy Phong, a paraboloid spot sampled on the 4 x 8 lattice as the target)\n"
      "to DIR/paper-A-coarse.json and runs `reflector design DIR/paper-A-coarse.json --out DIR` on it: the\n"
      "target is simulated, the two-stage continuation (the fast method with its conic start, then the\n"
      "tracer) runs for --max-seconds and the results land in DIR (reflector.obj/.ply/.stl, heights.csv,\n"
      "result.cgamma/.ies/.ldt, report.json, progress.csv). Ctrl-C stops early with the best so far.");
  auto options = std::make_shared<DesignOptions>();
  options->out = "reflector-demo";
  options->maxSeconds = 90;
  command->add_option("--out", options->out, "Output directory (default reflector-demo)")->check(nonEmptyPath("a directory"));
  command->add_option("--method", options->method, "trace or fast (default: the problem's, trace)")
      ->check(CLI::IsMember({"trace", "fast"}));
  command->add_option("--max-seconds", options->maxSeconds, "Optimizer wall-time budget (default 90)")
      ->check(finiteRange(0.0, 1e9));
  command->add_flag("--quiet", options->quiet, "No progress output");
  command->add_option("--threads", options->threads, "Threads (default: all cores)")->transform(wholeNumber(0, 1024));
  command->callback([options] {
    const OutputDirectory out(options->out, "demo", "--out");
    const std::filesystem::path& dir = out.path();
    const std::filesystem::path problem = dir / kDemoProblemName;
    // Refused before the problem is written, so a refused demo leaves nothing behind.
    refuseOutputsInTheWay(dir, "", "demo");
    std::error_code error;
    if (std::filesystem::exists(problem, error) && !std::filesystem::is_regular_file(problem, error)) {
      throw errorAtKey("demo", "--out", "'" + problem.string() + "' is in the way: it is no file, and the demo writes one there");
    }
    // A problem file there that is not the embedded one (edited by hand, or an older tool's) is
    // kept beside it, and said (it was replaced without a word; helper-72).
    // (The first free name of .previous, .previous.2, ...: an earlier one is not overwritten.)
    std::optional<std::filesystem::path> keptAs;
    if (std::filesystem::is_regular_file(problem, error)) {
      const std::string previous = readFile(problem);
      if (previous != kDemoProblemJson) {
        for (int k = 1; !keptAs; ++k) {
          const std::filesystem::path candidate = problem.string() + ".previous" + (k == 1 ? "" : "." + std::to_string(k));
          if (!std::filesystem::exists(std::filesystem::symlink_status(candidate, error))) keptAs = candidate;
        }
        writeFileAtomic(*keptAs, previous);
      }
    }
    writeFileAtomic(problem, kDemoProblemJson);
    if (keptAs) {
      std::cerr << "note: " << problem.string() << " differed from the embedded problem: replaced by it, the earlier text kept as "
                << keptAs->string() << "\n";
    }
    DesignOptions run = *options;
    run.problem = problem.string();
    if (!run.quiet) std::cout << "demo       the embedded paper-A (coarse) problem, written to " << problem.string() << "\n";
    runDesign(run);
    if (!run.quiet) std::cout << "results    in " << dir.string() << "/ (report.json: initial_error, final_error, relative_error)\n";
  });
}

}  // namespace reflector
