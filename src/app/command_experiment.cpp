// `reflector experiment table1|table2|table3|optimizers --out DIR [--max-seconds S]
//   [--max-rays N] [--threads T] [--problems DIR] [--ray-scale F] [--quiet]`:
// the analogues of the paper's Tables 1–3 (section 10) and a comparison of the optimizers, on
// the bundled paper-A/B/C problems. Each table is written as DIR/NAME.md and DIR/NAME.csv with
// the paper's figures beside ours. Every design run goes through runMeasuredDesign
// (design_run.h), exactly as `reflector design` runs and measures it.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "app/design_run.h"
#include "app/unseen_targets.h"
#include "core/csv.h"
#include "core/error.h"
#include "core/file_io.h"
#include "geometry/mesh_io.h"
#include "geometry/symmetry_map.h"
#include "geometry/wrapper.h"
#include "simulation/optical_set.h"

#ifndef REFLECTOR_PROBLEMS_DIR
#define REFLECTOR_PROBLEMS_DIR "assets/problems"
#endif

namespace reflector {

namespace {

struct ExperimentOptions {
  std::string table, out, problems = REFLECTOR_PROBLEMS_DIR;
  std::string problem;             // unseen: the base problem (default: problems/coarse/paper-A.json)
  std::string lattice;             // unseen: NXxNY, the base problem's finest lattice replaced
  std::string bumpLattice;         // unseen: NXxNY, the lattice the bumps are drawn on (UnseenRecipe)
  double manufacturingMm = 0.5;    // unseen: σ of the target reflector as manufactured (manufacturedHeights)
  std::string method = "fast";     // unseen: the design runs' method
  std::string optimizer;           // unseen: the design runs' algorithm (default: the problem's)
  int targets = 10, seeds = 3;     // unseen
  double maxSeconds = -1;  // < 0: each table's default budgets
  double rayScale = 1;
  std::uint64_t maxRays = 0;  // 0: the optimizers table's default
  int threads = 0;
  bool quiet = false;
  std::string commandLine;
};

// Budgets when --max-seconds is not given (the targets; the comparison's runs end at
// their ray budget, ~30 s of tracing on this 2-core machine, or at 60 s).
constexpr double kFastSeconds = 20, kTraceSeconds = 120, kOptimizerCapSeconds = 60;
constexpr std::uint64_t kOptimizerRays = 200000000;

std::string number(double value, const char* format = "%.4g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}
// 10 significant digits: every Markdown cell (4) rounds back from it (6 did not: 3423.5 against 3423).
std::string csvNumber(double value) { return number(value, "%.10g"); }
std::string withBar(double value, double bar) { return number(value) + " ± " + number(bar, "%.2g"); }
// A measurement with its bar, or alone when it has none (the fast method's: "4008 ± 0" read as no
// uncertainty at all).
std::string measured(double value, double bar) { return bar > 0 ? withBar(value, bar) : number(value); }
// A run the signal cut short (its finish reason "stopped ...").
bool stoppedRun(const DesignSnapshot& snapshot) { return snapshot.finishReason.rfind("stopped", 0) == 0; }

// One table, as CSV (full precision, machine-readable) and Markdown (for reading).
struct Table {
  std::vector<std::string> csvHeader, markdownHeader;
  std::vector<std::vector<std::string>> csvRows, markdownRows;
};

std::string csvText(const Table& table) {
  std::ostringstream out;
  out << csvLine(table.csvHeader);
  for (const auto& row : table.csvRows) out << csvLine(row);
  return out.str();
}

std::string markdownTable(const Table& table) {
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    out << "|";
    for (const auto& cell : cells) out << " " << cell << " |";
    out << "\n";
  };
  line(table.markdownHeader);
  out << "|";
  for (std::size_t i = 0; i < table.markdownHeader.size(); ++i) out << "---|";
  out << "\n";
  for (const auto& row : table.markdownRows) line(row);
  return out.str();
}

std::string today() {
  std::time_t now = std::time(nullptr);
  char buffer[64];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d %H:%M %Z", std::localtime(&now));
  return buffer;
}

// Writes DIR/name.md and DIR/name.csv. budgets and notes are Markdown paragraphs.
void writeTable(const ExperimentOptions& options, const std::string& title, const Table& table,
                const std::string& budgets, const std::string& notes, const std::string& stopped) {
  const std::filesystem::path dir(options.out);
  std::ostringstream md;
  md << "# " << title << "\n\n"
     << "Command: `" << options.commandLine << "`  \n"
     << "Date: " << today() << "  \n"
     << "Machine: " << std::thread::hardware_concurrency() << " hardware threads, "
     << (options.threads > 0 ? std::to_string(options.threads) + " used" : std::string("all used")) << "  \n"
     << "Budgets: " << budgets << "\n\n";
  if (!stopped.empty()) md << "**" << stopped << "**\n\n";
  md << markdownTable(table) << "\n"
     << "The paper's absolute errors are in its own normalization, which it does not state; ours are Error_used in "
        "cd·sr^½ (Error_2 + case penalty). Compare the relative columns.\n";
  if (!notes.empty()) md << "\n" << notes << "\n";
  // The two together or neither.
  StagedOutputs staged(dir);
  staged.write([&] {
    writeFileAtomic(staged.stagedPath(options.table + ".md"), md.str());
    writeFileAtomic(staged.stagedPath(options.table + ".csv"), csvText(table));
    {
      const ForcedExitHold hold;  // (a second Ctrl-C now would leave old and new outputs mixed)
      staged.commit();
    }
  });
  if (!options.quiet) {
    std::cout << "wrote      " << (dir / (options.table + ".md")).string() << ", "
              << (dir / (options.table + ".csv")).string() << "\n";
  }
}

// Every ray count of the problem times factor (quick checks and tests), at least 100 rays.
void scaleRays(Problem& problem, double factor) {
  if (factor == 1) return;
  auto scaled = [factor](std::uint64_t rays) {
    return std::max<std::uint64_t>(100, static_cast<std::uint64_t>(std::llround(static_cast<double>(rays) * factor)));
  };
  problem.target.rays = scaled(problem.target.rays);
  problem.simulation.rays = scaled(problem.simulation.rays);
  OptimizerSpec& spec = problem.optimizerSpec;
  spec.raysStart = scaled(spec.raysStart);
  spec.raysMax = std::max(spec.raysStart, scaled(spec.raysMax));
  if (spec.maxRays > 0) spec.maxRays = scaled(spec.maxRays);
}

Problem loadPaperProblem(const ExperimentOptions& options, const std::string& letter) {
  const std::filesystem::path path = std::filesystem::path(options.problems) / ("paper-" + letter + ".json");
  if (!std::filesystem::exists(path)) {
    throw errorAtKey("experiment", "--problems", "no '" + path.filename().string() + "' in '" + options.problems + "'");
  }
  Problem problem = loadProblem(path);
  scaleRays(problem, options.rayScale);
  return problem;
}

struct RunResult {
  DesignRun run;
  double wallSeconds = 0;  // target simulation, design and final measurement
};

// The run's snapshot with a two-stage run's fast stage counted in its evaluations, rays and seconds.
DesignSnapshot countingFastStage(const DesignRun& run) {
  DesignSnapshot snapshot = run.snapshot;
  if (run.fastStage) {
    snapshot.evaluations += run.fastStage->evaluations();
    snapshot.seconds += run.fastStage->record.wallSeconds;
    snapshot.rays += run.fastStage->correctionRays;
    // After correction rounds the traced stage only measured their design: they say how it ended.
    if (!run.fastStage->correctionsFinish.empty()) snapshot.finishReason = run.fastStage->correctionsFinish;
  }
  return snapshot;
}

RunResult runOne(const Problem& problem, DesignSettings settings, const ExperimentOptions& options,
                 const std::string& label) {
  settings.threads = options.threads;
  const auto begin = std::chrono::steady_clock::now();
  RunResult result{runMeasuredDesign(problem, settings), 0};
  result.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  if (!options.quiet) {
    const DesignSnapshot s = countingFastStage(result.run);
    const DesignMeasurement& m = result.run.measurement;
    std::string rounds;
    if (result.run.fastStage && !result.run.fastStage->corrections.empty()) {
      const std::vector<CorrectionRound>& corrections = result.run.fastStage->corrections;
      double best = corrections.front().tracedBefore;
      for (const CorrectionRound& round : corrections) best = std::min(best, round.tracedAfter);
      rounds = ", " + std::to_string(corrections.size()) + " correction rounds: traced " +
               number(corrections.front().tracedBefore) + " -> " + number(best);
    }
    std::cout << label << ": Error_used " << withBar(m.initial.errorUsed, m.initial.bar) << " -> "
              << withBar(m.final.errorUsed, m.final.bar) << " (rel "
              << number(m.initial.errorUsed > 0 ? m.final.errorUsed / m.initial.errorUsed : 0.0, "%.4f") << "), "
              << s.levels.size() << " levels, " << s.pass << " passes, " << s.evaluations << " evals, " << s.rays
              << " rays" << rounds << ", " << number(result.wallSeconds, "%.1f") << " s [" << s.finishReason << "]\n"
              << std::flush;
  }
  return result;
}

double relative(const Evaluation& final, const Evaluation& initial) {
  return initial.errorUsed > 0 ? final.errorUsed / initial.errorUsed : 0.0;
}

// complete: the runs that ended on their own; cut: whether the signal cut the last one short (its
// row is marked; a cut run was counted as done: "after 1 of 4 runs" of a run stopped after one
// evaluation).
std::string stoppedNote(std::size_t complete, std::size_t total, bool cut) {
  if (complete == total) return {};
  return "Stopped by a signal: " + std::to_string(complete) + " of " + std::to_string(total) + " runs complete" +
         (cut ? std::string("; the run it cut short is marked (stopped), its row what it had reached") : std::string()) + ".";
}

// A value as a POSIX shell reads it back: bare when it is made of safe characters, else in
// single quotes (a quote inside as '\'').
std::string shellQuoted(const std::string& value) {
  const bool safe = !value.empty() && std::all_of(value.begin(), value.end(), [](unsigned char c) {
    return std::isalnum(c) || (c != 0 && std::strchr("-_./=:,+@%", c) != nullptr);
  });
  if (safe) return value;
  std::string quoted = "'";
  for (char c : value) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string secondsBudget(double seconds) { return seconds > 0 ? number(seconds, "%g") + " s" : std::string("unlimited"); }

// ---- Table 1: A, B, C × fast, trace ----

struct PaperTable1Row {
  const char* letter;
  double initial, initialBar, fast, fastBar, trace, traceBar;
  const char *initialText, *fastText, *traceText;  // as the paper prints them ("2.0", not "2")
};
constexpr PaperTable1Row kPaperTable1[] = {{"A", 1.8, 0.1, 0.278, 0.004, 0.17, 0.03, "1.8 ± 0.1", "0.278 ± 0.004", "0.17 ± 0.03"},
                                           {"B", 2.2, 0.1, 0.287, 0.004, 0.19, 0.03, "2.2 ± 0.1", "0.287 ± 0.004", "0.19 ± 0.03"},
                                           {"C", 2.0, 0.1, 0.262, 0.03, 0.16, 0.03, "2.0 ± 0.1", "0.262 ± 0.03", "0.16 ± 0.03"}};

// The paper's Table 1 "Iter.": outer-loop / inner-loop iterations (its section 8.3: one outer
// iteration per resolution, one inner per addVertices + optimize). Ours: the resolutions the run
// optimized on (levels with a pass), and at the last one its rounds of vertices (the level's first
// exposed set and each "vertices added" after it). (It gave the levels, counting a conic start's
// level that ran no pass, and the last level's passes: 3/169 beside the paper's 2/2.)
std::pair<int, int> paperIterations(const DesignSnapshot& snapshot) {
  int outer = 0;
  const DesignLevel* last = nullptr;
  for (const DesignLevel& level : snapshot.levels) {
    if (level.passes > 0) {
      ++outer;
      last = &level;
    }
  }
  if (!last) return {0, 0};
  int inner = 1;
  for (const DesignHistoryEntry& entry : snapshot.history)
    inner += entry.event == "vertices added" && entry.nx == last->nx && entry.ny == last->ny;
  return {outer, inner};
}

void runTable1(const ExperimentOptions& options) {
  const double fastSeconds = options.maxSeconds >= 0 ? options.maxSeconds : kFastSeconds;
  const double traceSeconds = options.maxSeconds >= 0 ? options.maxSeconds : kTraceSeconds;
  Table table;
  table.csvHeader = {"problem", "method", "initial", "initial_bar", "final", "final_bar", "relative", "outer",
                     "inner", "passes", "evaluations", "rays", "seconds", "wall_seconds", "finish_reason",
                     "paper_initial", "paper_initial_bar", "paper_final", "paper_final_bar", "paper_relative",
                     "paper_iterations"};
  table.markdownHeader = {"problem", "method", "initial", "final", "relative", "iter. (outer/inner)", "passes",
                          "evaluations", "rays", "seconds", "paper initial", "paper final", "paper final / initial",
                          "paper iter."};
  // All three read before the first run (a missing paper-C.json was found after four runs of minutes).
  std::vector<Problem> problems;
  for (const auto& paper : kPaperTable1) problems.push_back(loadPaperProblem(options, paper.letter));
  std::size_t done = 0;
  bool cut = false;
  for (std::size_t index = 0; index < std::size(kPaperTable1); ++index) {
    const PaperTable1Row& paper = kPaperTable1[index];
    const Problem& problem = problems[index];
    for (const SimulationMethod method : {SimulationMethod::Fast, SimulationMethod::Trace}) {
      if (stopSignalReceived()) break;
      const bool fast = method == SimulationMethod::Fast;
      DesignSettings settings = designSettingsFromProblem(problem);
      settings.method = method;
      setTimeBudget(settings.optimizer, fast ? fastSeconds : traceSeconds);
      std::string methodName = fast ? "fast" : settings.optimizer.twoStage ? "fast+trace" : "trace";
      RunResult r = runOne(problem, settings, options, "table1 " + problem.name + " " + methodName);
      // A two-stage run whose fast design beat the traced stage's at the final accuracy.
      if (r.run.measurement.keptStart) methodName += " (fast kept)";
      const DesignSnapshot s = countingFastStage(r.run);
      if (stoppedRun(s)) {
        methodName += " (stopped)";
        cut = true;
      } else {
        ++done;
      }
      const DesignMeasurement& m = r.run.measurement;
      const auto [outer, inner] = paperIterations(s);
      const double paperFinal = fast ? paper.fast : paper.trace, paperFinalBar = fast ? paper.fastBar : paper.traceBar;
      table.csvRows.push_back({problem.name, methodName, csvNumber(m.initial.errorUsed), csvNumber(m.initial.bar),
                               csvNumber(m.final.errorUsed), csvNumber(m.final.bar),
                               csvNumber(relative(m.final, m.initial)), std::to_string(outer), std::to_string(inner),
                               std::to_string(s.pass), std::to_string(s.evaluations), std::to_string(s.rays),
                               csvNumber(s.seconds), csvNumber(r.wallSeconds), s.finishReason,
                               csvNumber(paper.initial), csvNumber(paper.initialBar), csvNumber(paperFinal),
                               csvNumber(paperFinalBar), csvNumber(paperFinal / paper.initial), "2/2"});
      table.markdownRows.push_back(
          {problem.name, methodName, measured(m.initial.errorUsed, m.initial.bar), measured(m.final.errorUsed, m.final.bar),
           number(relative(m.final, m.initial), "%.3f"), std::to_string(outer) + "/" + std::to_string(inner),
           std::to_string(s.pass), std::to_string(s.evaluations), std::to_string(s.rays), number(s.seconds, "%.1f"),
           paper.initialText, fast ? paper.fastText : paper.traceText, number(paperFinal / paper.initial, "%.3f"), "2/2"});
    }
  }
  writeTable(options, "Table 1: A, B, C with the fast method and the tracer", table,
             "fast " + secondsBudget(fastSeconds) + ", trace " + secondsBudget(traceSeconds) +
                 " per run (optimizer.max_seconds); the problems' other budgets" +
                 (options.rayScale != 1 ? ", every ray count × " + number(options.rayScale, "%g") : std::string()),
             "Initial and final are measured alike after the run, as `reflector design` does: optimizer.rays.max "
             "rays and one seed (the fast method has no bar). Iter. as the paper counts its outer/inner loops: the "
             "resolutions the run optimized on / at the last one, its rounds of vertices (the level's first exposed "
             "set and each vertex addition after it; 0/0: the run ended in its conic start); passes: every search "
             "pass of the run (step changes too); the paper's FnD column is our fast method, "
             "its LTR column our tracer. Seconds: the optimizer's wall time (CSV wall_seconds adds the target "
             "simulation and the final measurement). fast+trace: a two-stage run (optimizer.two_stage), the "
             "fast method first within a quarter of the time, then the tracer from its design; its evaluations "
             "and seconds include the fast stage's, passes and levels are the traced stage's; \"(fast kept)\": the "
             "fast stage's design beat the traced stage's at the final accuracy (another seed) and is the row's.",
             stoppedNote(done, 6, cut));
}

// ---- Table 2: Phong diffuse-to-specular ratio on A, traced ----

struct PaperTable2Row {
  double ratio, initial, initialBar, final, finalBar, paperRatio;
};
constexpr PaperTable2Row kPaperTable2[] = {{0, 0.25, 0.1, 0.09, 0.09, 2.8},
                                           {0.05, 0.3, 0.1, 0.14, 0.04, 2.1},
                                           {0.44, 0.6, 0.4, 0.4, 0.4, 1.5},
                                           {1, 0.8, 0.6, 0.6, 0.6, 1.3}};

void runTable2(const ExperimentOptions& options) {
  const double seconds = options.maxSeconds >= 0 ? options.maxSeconds : kTraceSeconds;
  const Problem base = loadPaperProblem(options, "A");
  const double total = base.material.kind == MaterialKind::Phong ? base.material.diffuse + base.material.specular
                                                                  : base.material.reflectance;
  Table table;
  table.csvHeader = {"ratio", "diffuse", "specular", "initial", "initial_bar", "final", "final_bar",
                     "initial_over_final", "relative", "passes", "evaluations", "rays", "seconds", "wall_seconds",
                     "finish_reason", "paper_initial", "paper_initial_bar", "paper_final", "paper_final_bar",
                     "paper_initial_over_final"};
  table.markdownHeader = {"diffuse / specular", "diffuse, specular", "initial", "final", "initial / final",
                          "passes", "evaluations", "rays", "seconds", "paper initial", "paper final",
                          "paper initial / final"};
  std::size_t done = 0;
  bool cut = false;
  for (const auto& paper : kPaperTable2) {
    if (stopSignalReceived()) break;
    Problem problem = base;
    problem.material.kind = MaterialKind::Phong;
    problem.material.diffuse = total * paper.ratio / (1 + paper.ratio);
    problem.material.specular = total / (1 + paper.ratio);
    DesignSettings settings = designSettingsFromProblem(problem);
    settings.method = SimulationMethod::Trace;
    setTimeBudget(settings.optimizer, seconds);
    RunResult r = runOne(problem, settings, options, "table2 " + problem.name + " ratio " + number(paper.ratio, "%g"));
    const DesignSnapshot s = countingFastStage(r.run);
    const bool stopped = stoppedRun(s);
    cut = cut || stopped;
    done += !stopped;
    const DesignMeasurement& m = r.run.measurement;
    const double initialOverFinal = m.final.errorUsed > 0 ? m.initial.errorUsed / m.final.errorUsed : 0.0;
    table.csvRows.push_back({csvNumber(paper.ratio), csvNumber(problem.material.diffuse),
                             csvNumber(problem.material.specular), csvNumber(m.initial.errorUsed),
                             csvNumber(m.initial.bar), csvNumber(m.final.errorUsed), csvNumber(m.final.bar),
                             csvNumber(initialOverFinal), csvNumber(relative(m.final, m.initial)),
                             std::to_string(s.pass), std::to_string(s.evaluations), std::to_string(s.rays),
                             csvNumber(s.seconds), csvNumber(r.wallSeconds), s.finishReason,
                             csvNumber(paper.initial), csvNumber(paper.initialBar), csvNumber(paper.final),
                             csvNumber(paper.finalBar), csvNumber(paper.paperRatio)});
    table.markdownRows.push_back(
        {number(paper.ratio, "%g") + (stopped ? " (stopped)" : ""),
         number(problem.material.diffuse, "%.3f") + ", " + number(problem.material.specular, "%.3f"),
         withBar(m.initial.errorUsed, m.initial.bar), withBar(m.final.errorUsed, m.final.bar),
         number(initialOverFinal, "%.2f"), std::to_string(s.pass), std::to_string(s.evaluations),
         std::to_string(s.rays), number(s.seconds, "%.1f"), withBar(paper.initial, paper.initialBar),
         withBar(paper.final, paper.finalBar), number(paper.paperRatio, "%.1f")});
  }
  writeTable(options, "Table 2: Phong diffuse-to-specular ratio, problem A, traced", table,
             "trace " + secondsBudget(seconds) + " per run (optimizer.max_seconds); the problem's other budgets" +
                 (options.rayScale != 1 ? ", every ray count × " + number(options.rayScale, "%g") : std::string()),
             "Each row keeps diffuse + specular at the problem's " + number(total, "%g") +
                 " (diffuse = total·r/(1+r), specular = total/(1+r)), exponent " +
                 number(base.material.exponent, "%g") +
                 "; its target is the target shape traced with that row's material. The paper's \"ratio\" is "
                 "initial / final (larger is better)." +
                 std::string(base.optimizerSpec.twoStage
                                 ? " Two-stage runs (optimizer.two_stage): the fast method (a perfect mirror) first, "
                                   "then the tracer with the row's material; evaluations and seconds count both; the better "
                                   "of the two designs at the final accuracy (another seed) is the row's."
                                 : ""),
             stoppedNote(done, 4, cut));
}

// ---- Table 3: wrap error, fast method ----

constexpr struct {
  const char* letter;
  double wrap, bar;
} kPaperTable3[] = {{"A", 0.21, 0.01}, {"B", 0.23, 0.01}, {"C", 0.13, 0.01}};

// The levels the optimizer passes through: the start lattice doubled while below the finest.
std::vector<LatticeSize> coarseLevels(const Problem& problem) {
  std::vector<LatticeSize> levels;
  const LatticeSize finest = targetLatticeSize(problem);
  for (LatticeSize size = startLatticeSize(problem); size.nx < finest.nx || size.ny < finest.ny;
       size = {size.nx * 2, size.ny * 2}) {
    levels.push_back(size);
  }
  return levels;
}

void runTable3(const ExperimentOptions& options) {
  Table table;
  std::vector<LatticeSize> headerLevels;
  // All three read before the first (a bad paper-B.json was found after A's levels).
  std::vector<Problem> problems;
  for (const auto& paper : kPaperTable3) problems.push_back(loadPaperProblem(options, paper.letter));
  std::size_t done = 0;
  for (const auto& paper : kPaperTable3) {
    if (stopSignalReceived()) break;
    const Problem& problem = problems[done];
    const std::vector<LatticeSize> levels = coarseLevels(problem);
    if (table.csvHeader.empty()) {
      headerLevels = levels;
      table.csvHeader = {"problem", "target_lattice", "start_error"};
      table.markdownHeader = {"problem", "target lattice", "start Error_used"};
      for (const auto& level : levels) {
        const std::string name = std::to_string(level.nx) + "x" + std::to_string(level.ny);
        table.csvHeader.insert(table.csvHeader.end(), {"exposed_" + name, "wrap_" + name, "relative_" + name});
        table.markdownHeader.push_back("wrapped at " + name + " (exposed, Error_used, / start)");
      }
      table.csvHeader.insert(table.csvHeader.end(), {"paper_wrap", "paper_bar", "paper_relative"});
      table.markdownHeader.push_back("paper");
    } else if (levels.size() != headerLevels.size()) {
      throw errorAtKey(problem.source.string(), "grid", "table3 needs the same start and finest lattice for A, B and C");
    }
    // The reference: the unwrapped target reflector's fast far field (the fast target).
    const Vec2 axis(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
    std::vector<std::string> warnings;
    ReflectorSurface target = surfaceFromShape(problem, problem.target.shape, targetLatticeSize(problem), warnings);
    const Lattice& fine = target.lattice();
    ParameterMap map(fine, problem.symmetry, axis);
    const std::vector<double> unwrapped = map.symmetrize(target.heights());
    const CGammaMatrix grid = targetGridFromProblem(problem);
    EvaluatorOptions evaluatorOptions;
    evaluatorOptions.method = SimulationMethod::Fast;
    evaluatorOptions.threads = options.threads;
    evaluatorOptions.fast = fastOptionsFromProblem(problem);
    if (options.threads > 0) evaluatorOptions.fast.threads = options.threads;
    Evaluator measure(lampFromProblem(problem), materialFromProblem(problem),
                      targetDistribution(problem, grid, options.threads, SimulationMethod::Fast), problem.caseHeightMm,
                      evaluatorOptions);
    ReflectorSurface start = surfaceFromShape(problem, problem.start, startLatticeSize(problem), warnings);
    ParameterMap startMap(start.lattice(), problem.symmetry, axis);
    measure.setLattice(start.lattice());
    const double startError =
        measure.evaluateHeights(startMap.symmetrizeWithin(start.heights(), 0.0, problem.caseHeightMm), 0, 1).errorUsed;

    std::vector<std::string> csv = {problem.name, std::to_string(fine.nx()) + "x" + std::to_string(fine.ny()),
                                    csvNumber(startError)};
    std::vector<std::string> md = {problem.name, std::to_string(fine.nx()) + "×" + std::to_string(fine.ny()),
                                   number(startError)};
    measure.setLattice(fine);
    const std::vector<double> surfaceParameters = map.parametersFromHeights(unwrapped);
    for (const auto& level : levels) {
      // Expose the fine lattice's vertices nearest to the level's points.
      const Lattice coarse = problem.lattice(level.nx, level.ny);
      std::vector<std::size_t> exposed;
      for (std::size_t index : coarse.freeIndices()) {
        const std::size_t nearest = fine.nearestIndex(coarse.point(index));
        const long vertex = fine.isFree(nearest) ? map.parameterOfPoint(nearest) : -1;
        if (vertex >= 0) exposed.push_back(static_cast<std::size_t>(vertex));
      }
      if (exposed.empty()) {
        throw errorAtKey(problem.source.string(), "symmetry", "table3 needs a class symmetry (none, bilateral, biaxial)");
      }
      SurfaceWrapper wrapper(fine, map, unwrapped);
      auto expose = [&](const std::vector<std::size_t>& vertices) {
        wrapper.exposeVertices(vertices);
        std::vector<double> values;
        for (std::size_t vertex : wrapper.exposedVertices()) values.push_back(surfaceParameters[vertex]);
        wrapper.setParameters(values);
      };
      expose(exposed);
      // As the optimizer's keepInsideCase: vertices the interpolation puts outside the case are
      // exposed too (a few rounds); what is still outside is clamped, as the final measurement does.
      for (int round = 0; round < 8; ++round) {
        const std::vector<double> wrapped = wrapper.wrappedParameters();
        std::vector<std::size_t> outside;
        for (std::size_t vertex = 0; vertex < wrapped.size(); ++vertex) {
          if (!wrapper.isExposed(vertex) && (wrapped[vertex] < 0 || wrapped[vertex] > problem.caseHeightMm)) {
            outside.push_back(vertex);
          }
        }
        if (outside.empty()) break;
        expose(outside);
      }
      std::vector<double> wrappedHeights = wrapper.wrappedHeights();
      for (double& h : wrappedHeights) h = std::clamp(h, 0.0, problem.caseHeightMm);
      const double wrapError = measure.evaluateHeights(wrappedHeights, 0, 1).errorUsed;
      const double relativeToStart = startError > 0 ? wrapError / startError : 0.0;
      csv.insert(csv.end(), {std::to_string(wrapper.exposedVertices().size()), csvNumber(wrapError), csvNumber(relativeToStart)});
      md.push_back(std::to_string(wrapper.exposedVertices().size()) + ", " + number(wrapError) + ", " +
                   number(relativeToStart, "%.3f"));
    }
    csv.insert(csv.end(), {csvNumber(paper.wrap), csvNumber(paper.bar), csvNumber(paper.wrap / kPaperTable1[done].initial)});
    md.push_back(withBar(paper.wrap, paper.bar) + " (/ paper initial " + number(paper.wrap / kPaperTable1[done].initial, "%.3f") + ")");
    table.csvRows.push_back(std::move(csv));
    table.markdownRows.push_back(std::move(md));
    ++done;
    if (!options.quiet) std::cout << "table3 " << problem.name << ": start Error_used " << number(startError) << "\n" << std::flush;
  }
  writeTable(options, "Table 3: wrap error, fast method", table, "none (no optimization: per problem, one fast evaluation of the start and one per level)",
             "Wrapped at n×m: the target reflector's heights on its finest lattice (surfaceFromShape at "
             "targetLatticeSize) seen through a surface wrapper that exposes only the finest lattice's vertices "
             "nearest to the n×m lattice's points, as after the optimizer exposed every vertex of the n×m level and "
             "the resolution doubled up to the finest; the exposed vertices keep the target's heights, every other "
             "vertex is interpolated from them (ScatteredAkima, geometry/wrapper.h). As the optimizer does, "
             "vertices the interpolation puts outside the case are exposed too (a few rounds; the exposed count "
             "includes them) and what remains outside is clamped into the case. The number is Error_used of the "
             "wrapped surface's fast far field with the unwrapped surface's fast far field as the reference (the "
             "paper's \"using the unwrapped surface as reference\"); \"/ start\" divides it by the start shape's "
             "Error_used against the same reference, the floor a design at that level can reach relative to where "
             "it started. The fast method has no error bar. The paper's column divided by its Table 1 initial "
             "error is its relative floor; the paper does not say at which level it wrapped (its runs ended "
             "at the second resolution, 4×8 from 2×4), and its figures most likely belong beside that column.",
             stoppedNote(done, 3, false));
}

// ---- Every optimizer at equal ray budget, traced ----

void runOptimizers(const ExperimentOptions& options) {
  const double seconds = options.maxSeconds >= 0 ? options.maxSeconds : kOptimizerCapSeconds;
  const std::uint64_t raysBudget =
      options.maxRays > 0 ? options.maxRays
                          : std::max<std::uint64_t>(1000, static_cast<std::uint64_t>(
                                                              static_cast<double>(kOptimizerRays) * options.rayScale));
  const OptimizerAlgorithm algorithms[] = {OptimizerAlgorithm::Paper,  OptimizerAlgorithm::Praxis,
                                           OptimizerAlgorithm::Sbplx,  OptimizerAlgorithm::Bobyqa,
                                           OptimizerAlgorithm::Annealing, OptimizerAlgorithm::Cmaes,
                                           OptimizerAlgorithm::Lbfgs,  OptimizerAlgorithm::Lm,
                                           OptimizerAlgorithm::Continuation};
  Table table;
  table.csvHeader = {"problem", "optimizer", "initial", "initial_bar", "final", "final_bar", "relative", "passes",
                     "evaluations", "rays", "seconds", "wall_seconds", "finish_reason"};
  table.markdownHeader = {"problem", "optimizer", "initial", "final", "relative", "evaluations", "rays", "wall seconds",
                          "finished"};
  // A budget below one evaluation ends every run at its start: a table of 1.000s, refused.
  for (const char* letter : {"A", "B", "C"}) {
    const Problem problem = loadPaperProblem(options, letter);
    const std::uint64_t evaluation = designSettingsFromProblem(problem).optimizer.raysStart;
    if (raysBudget <= evaluation) {
      throw errorAtKey("experiment optimizers", "--max-rays",
                       std::to_string(raysBudget) + " rays are no more than one evaluation of " + problem.name + " (" +
                           std::to_string(evaluation) + " rays, optimizer.rays.start): every run would end at its start");
    }
  }
  std::size_t done = 0;
  bool cut = false;
  for (const char* letter : {"A", "B", "C"}) {
    Problem problem = loadPaperProblem(options, letter);
    for (const OptimizerAlgorithm algorithm : algorithms) {
      if (stopSignalReceived()) break;
      DesignSettings settings = designSettingsFromProblem(problem);
      settings.method = SimulationMethod::Trace;
      settings.optimizer.algorithm = algorithm;
      // Single-stage, all of them: the same ray budget, traced. (The coarse problems name a
      // two-stage run: each got an unbudgeted fast stage first, continuation's 0.020 on A was its
      // kept fast design, and the table counted only the traced stage's evaluations.)
      settings.optimizer.twoStage = false;
      settings.optimizer.traceCorrections = 0;
      settings.optimizer.maxRays = raysBudget;
      setTimeBudget(settings.optimizer, seconds);
      const std::string name = optimizerAlgorithmName(algorithm);
      RunResult r = runOne(problem, settings, options, "optimizers " + problem.name + " " + name);
      const DesignSnapshot s = countingFastStage(r.run);  // (single-stage: the traced run's own)
      cut = cut || stoppedRun(s);
      done += !stoppedRun(s);
      const DesignMeasurement& m = r.run.measurement;
      table.csvRows.push_back({problem.name, name, csvNumber(m.initial.errorUsed), csvNumber(m.initial.bar),
                               csvNumber(m.final.errorUsed), csvNumber(m.final.bar),
                               csvNumber(relative(m.final, m.initial)), std::to_string(s.pass),
                               std::to_string(s.evaluations), std::to_string(s.rays), csvNumber(s.seconds),
                               csvNumber(r.wallSeconds), s.finishReason});
      table.markdownRows.push_back({problem.name, name, withBar(m.initial.errorUsed, m.initial.bar),
                                    withBar(m.final.errorUsed, m.final.bar),
                                    number(relative(m.final, m.initial), "%.3f"), std::to_string(s.evaluations),
                                    std::to_string(s.rays), number(r.wallSeconds, "%.1f"), s.finishReason});
    }
  }
  writeTable(options, "Every optimizer at equal ray budget, traced", table,
             std::to_string(raysBudget) + " rays per run (optimizer.max_rays), capped at " + secondsBudget(seconds) +
                 " (optimizer.max_seconds); the problems' other budgets" +
                 (options.rayScale != 1 ? ", every ray count × " + number(options.rayScale, "%g") : std::string()),
             "Not in the paper: every optimizer of the optimizer block (paper: the Status-ordered brute force; "
             "praxis, sbplx, bobyqa: NLopt; annealing; cmaes; lbfgs; lm: Levenberg–Marquardt on the residuals; continuation) on the same problems, the same budgets and the same "
             "final measurement (optimizer.rays.max rays, one seed).",
             stoppedNote(done, 3 * std::size(algorithms), cut));
}

// ---- Unseen targets: reachable distributions the optimizer has never seen ----

constexpr std::uint64_t kCheckSeed = 99;  // the re-check's tracer seed (another when the target's)
constexpr int kManufacturedCopies = 4;  // copies of each target as manufactured (--manufacturing-mm), traced alike

void runUnseen(const ExperimentOptions& options) {
  const std::filesystem::path problemFile =
      options.problem.empty() ? std::filesystem::path(options.problems) / "coarse" / "paper-A.json"
                              : std::filesystem::path(options.problem);
  if (!std::filesystem::is_regular_file(problemFile)) {
    throw errorAtKey("experiment", "--problem", "no such file '" + problemFile.string() + "'");
  }
  if (options.method != "fast" && options.method != "trace") {
    throw errorAtKey("experiment", "--method", "expected trace or fast, got '" + options.method + "'");
  }
  const SimulationMethod method = options.method == "fast" ? SimulationMethod::Fast : SimulationMethod::Trace;
  std::optional<OptimizerAlgorithm> algorithm;
  if (!options.optimizer.empty()) {
    OptimizerAlgorithm parsed{};
    if (!parseOptimizerAlgorithm(options.optimizer, parsed)) {
      throw errorAtKey("experiment", "--optimizer",
                       "expected paper, praxis, sbplx, bobyqa, annealing, cmaes, lbfgs, lm or continuation, got '" +
                           options.optimizer + "'");
    }
    algorithm = parsed;
  }
  std::optional<LatticeSize> finest;
  if (!options.lattice.empty()) finest = parseLatticeOption(options.lattice, "experiment");
  nlohmann::json base = portableProblemJson(problemFile, finest);
  auto parseBase = [&] {
    std::filesystem::path directory = problemFile.parent_path();
    if (directory.empty()) directory = ".";
    try {
      return parseProblem(base.dump(), problemFile, directory);
    } catch (const InputError& error) {
      if (!finest) throw;
      throw errorAtKey("experiment", "--lattice", options.lattice + " does not fit the problem: " + error.what());
    }
  };
  Problem baseProblem = parseBase();
  if (options.rayScale != 1) {
    // The targets' problem files carry the scaled ray counts, so that `reflector design` on one
    // runs as its row did (they kept the unscaled ones: "rays": 4000000 where 40 000 were traced).
    // (writeUnseenProblem writes the target's rays from baseProblem.)
    scaleRays(baseProblem, options.rayScale);
    base["simulation"]["rays"] = baseProblem.simulation.rays;
    if (base.contains("optimizer")) {
      const OptimizerSpec& spec = baseProblem.optimizerSpec;
      base["optimizer"]["rays"] = {{"start", spec.raysStart}, {"growth", spec.raysGrowth}, {"max", spec.raysMax}};
      if (spec.maxRays > 0) base["optimizer"]["max_rays"] = spec.maxRays;
    }
  }
  // The optimizer ends on the start lattice doubled while it fits the finest (geometry/resolution.h):
  // a target on any other lattice would not be reachable.
  {
    const LatticeSize start = startLatticeSize(baseProblem), finestSize = targetLatticeSize(baseProblem);
    LatticeSize reached = start;
    while (2 * reached.nx <= finestSize.nx && 2 * reached.ny <= finestSize.ny) reached = {2 * reached.nx, 2 * reached.ny};
    if (reached.nx != finestSize.nx || reached.ny != finestSize.ny) {
      const std::string sizes = std::to_string(finestSize.nx) + "x" + std::to_string(finestSize.ny);
      const std::string why = " is not the start lattice " + std::to_string(start.nx) + "x" + std::to_string(start.ny) +
                              " doubled: the optimizer ends on " + std::to_string(reached.nx) + "x" +
                              std::to_string(reached.ny) + ", so a target there would not be reachable";
      if (finest) throw errorAtKey("experiment", "--lattice", sizes + why);
      throw errorAtKey(problemFile.string(), "grid.max_nx", "the finest lattice " + sizes + why);
    }
  }
  UnseenRecipe recipe;
  if (!options.bumpLattice.empty()) {
    const LatticeSize bump = parseLatticeOption(options.bumpLattice, "experiment", "--bump-lattice");
    const LatticeSize finestSize = targetLatticeSize(baseProblem);
    if (bump.nx > finestSize.nx || bump.ny > finestSize.ny) {
      throw errorAtKey("experiment", "--bump-lattice",
                       options.bumpLattice + " is finer than the targets' lattice " + std::to_string(finestSize.nx) + "x" +
                           std::to_string(finestSize.ny));
    }
    try {
      (void)ParameterMap(baseProblem.lattice(bump.nx, bump.ny), baseProblem.symmetry,
                         Vec2(baseProblem.lamp.positionMm.x, baseProblem.lamp.positionMm.y));
    } catch (const std::exception& error) {
      throw errorAtKey("experiment", "--bump-lattice", options.bumpLattice + " does not fit the problem: " + error.what());
    }
    recipe.bumpLattice = bump;
  }
  const double seconds = options.maxSeconds >= 0 ? options.maxSeconds : method == SimulationMethod::Fast ? kFastSeconds
                                                                                                         : kTraceSeconds;
  const std::filesystem::path dir = std::filesystem::path(options.out) / "targets";
  std::filesystem::create_directories(dir);
  // Every file the runs write, before the first run (a blocked one was found after the targets
  // before it had been designed and traced, and the tables were never written).
  for (int index = 1; index <= options.targets; ++index) {
    const std::string name = baseProblem.name + "-unseen-" + std::to_string(index);
    std::vector<std::filesystem::path> outputs = {dir / (name + ".csv"), dir / (name + ".json")};
    for (int seed = 1; seed <= options.seeds; ++seed) outputs.push_back(dir / (name + "-seed-" + std::to_string(seed) + ".obj"));
    for (const std::filesystem::path& output : outputs) {
      try {
        checkWritable(output);
      } catch (const InputError& error) {
        throw errorAtKey("experiment", "--out", std::string(error.what()) + " (before the runs: the targets' files go there)");
      }
    }
  }

  Table table;
  table.csvHeader = {"target", "lower_mm", "bump_mm", "seed", "initial", "final", "relative", "reached", "seconds",
                     "evaluations", "finish_reason", "traced_start", "traced_start_bar", "traced_design",
                     "traced_design_bar", "traced_target", "traced_target_bar", "traced_relative", "manufacturing_mm",
                     "traced_manufactured", "traced_manufactured_bar", "fast_path_design", "fast_path_peak", "fast_path",
                     "traced_design_c_average", "traced_design_c_ripple", "traced_target_c_average",
                     "traced_target_c_ripple", "problem", "design_obj"};
  table.markdownHeader = {"target", "lower, bump (mm)", "seed", "initial", "final", "relative", "seconds",
                          "finished", "traced: start", "design", "target reflector",
                          "target as made, σ " + number(options.manufacturingMm, "%g") + " mm", "design / start",
                          "fast path to the target: design, peak"};
  std::size_t done = 0, reached = 0, withinNoise = 0, withinManufactured = 0, behindBarrier = 0;
  std::size_t complete = 0;  // the runs that ended on their own
  bool cut = false;
  std::vector<double> reachedSeconds;
  const std::size_t total = static_cast<std::size_t>(options.targets) * static_cast<std::size_t>(options.seeds);
  for (int index = 1; index <= options.targets && !stopSignalReceived(); ++index) {
    const UnseenTarget target = makeUnseenTarget(baseProblem, index, recipe);
    const std::string name = baseProblem.name + "-unseen-" + std::to_string(index);
    const std::filesystem::path problemPath = writeUnseenProblem(base, baseProblem, target, dir, name);
    const Problem problem = loadProblem(problemPath);  // (its ray counts scaled by --ray-scale above)

    // The check: the tracer at the target's ray count with a seed neither the target nor any
    // design run used, against the traced target (the fast design's target is the fast far
    // field of the same reflector).
    const CGammaMatrix grid = targetGridFromProblem(problem);
    const CGammaMatrix tracedTarget = targetDistribution(problem, grid, options.threads, SimulationMethod::Trace);
    TraceOptions check = traceOptionsFromProblem(problem, grid, options.threads);
    check.rays = problem.target.rays;
    check.seed = problem.target.seed == kCheckSeed ? kCheckSeed + 1 : kCheckSeed;
    check.batches = static_cast<int>(std::clamp<std::uint64_t>(static_cast<std::uint64_t>(check.batches), 2, check.rays));
    const Lamp lamp = lampFromProblem(problem);
    const Material material = materialFromProblem(problem);
    // (Each trace's Error_2 split too: under rotational symmetry the C ripple is what only the
    // target's own facets reproduce.)
    Error2Split lastSplit;
    auto traced = [&](const TriangleMesh& mesh) {
      const TraceResult result = traceFarField(meshView(mesh), lamp, material, check);
      lastSplit = error2Split(result.farField, tracedTarget);
      return error2Estimate(result, tracedTarget);
    };
    std::vector<std::string> warnings;
    const Error2WithBar targetCheck =
        traced(surfaceFromShape(problem, problem.target.shape, targetLatticeSize(problem), warnings).mesh());
    const Error2Split targetSplit = lastSplit;
    // The start as the runs start from it (as their reports measure it: under max_slope_deg limited).
    const Error2WithBar startCheck = traced(measuredStartSurface(problem).mesh());
    // The target reflector as manufactured (σ --manufacturing-mm), kManufacturedCopies copies traced
    // alike: their mean Error_2, its bar the copies' standard error and their mean Monte Carlo bar
    // in quadrature.
    Error2WithBar manufacturedCheck;
    {
      // A form error: drawn on the start lattice doubled once (at most the target's).
      const LatticeSize start = startLatticeSize(problem), finestSize = targetLatticeSize(problem);
      const LatticeSize deviations{std::min(2 * start.nx, finestSize.nx), std::min(2 * start.ny, finestSize.ny)};
      std::vector<double> errors;
      double monteCarloBar = 0;
      for (int draw = 1; draw <= kManufacturedCopies; ++draw) {
        ReflectorSurface copy(target.lattice);
        copy.setHeights(
            manufacturedHeights(problem, target, options.manufacturingMm, static_cast<std::uint64_t>(draw), deviations));
        const Error2WithBar e = traced(copy.mesh());
        errors.push_back(e.error2);
        monteCarloBar += e.error2Bar / kManufacturedCopies;
      }
      double mean = 0, spread = 0;
      for (double e : errors) mean += e / kManufacturedCopies;
      for (double e : errors) spread += (e - mean) * (e - mean) / (kManufacturedCopies - 1);
      manufacturedCheck.error2 = mean;
      manufacturedCheck.error2Bar = std::hypot(std::sqrt(spread / kManufacturedCopies), monteCarloBar);
    }

    for (int seed = 1; seed <= options.seeds && !stopSignalReceived(); ++seed) {
      DesignSettings settings = designSettingsFromProblem(problem);
      settings.method = method;
      if (algorithm) chooseAlgorithm(settings.optimizer, *algorithm);
      settings.optimizer.seed = static_cast<std::uint64_t>(seed);
      setTimeBudget(settings.optimizer, seconds);
      RunResult r = runOne(problem, settings, options, "unseen " + name + " seed " + std::to_string(seed));
      const DesignSnapshot s = countingFastStage(r.run);
      ++done;  // (the rows: the summary's counts are over them)
      cut = cut || stoppedRun(s);
      complete += !stoppedRun(s);
      const DesignMeasurement& m = r.run.measurement;
      // The design as the user gets it: written as OBJ, read back, traced.
      ReflectorSurface design(m.lattice);
      design.setHeights(m.heights);
      const std::filesystem::path obj = dir / (name + "-seed-" + std::to_string(seed) + ".obj");
      writeMesh(obj, design.mesh());
      const Error2WithBar designCheck = traced(readMesh(obj));
      const Error2Split designSplit = lastSplit;
      const bool hit = s.finishReason == "tolerance reached";
      if (hit) {
        ++reached;
        reachedSeconds.push_back(s.seconds);
      }
      // Within three combined bars of the target reflector's own traced error.
      if (designCheck.error2 <= targetCheck.error2 + 3 * std::hypot(designCheck.error2Bar, targetCheck.error2Bar)) {
        ++withinNoise;
      }
      // As close as the target reflector as manufactured, within three combined bars.
      if (designCheck.error2 <= manufacturedCheck.error2 + 3 * std::hypot(designCheck.error2Bar, manufacturedCheck.error2Bar)) {
        ++withinManufactured;
      }
      const double tracedRelative = startCheck.error2 > 0 ? designCheck.error2 / startCheck.error2 : 0.0;
      // Which basin the design lies in, seen by the search's own fast model.
      const BasinPath path = basinPath(problem, target, m.lattice, m.heights);
      if (path.rise() > kBasinBarrierRise) ++behindBarrier;
      std::string pathText;
      for (double e : path.errors) pathText += (pathText.empty() ? "" : ";") + csvNumber(e);
      table.csvRows.push_back(
          {name, csvNumber(target.lowerMm), csvNumber(target.bumpMm), std::to_string(seed),
           csvNumber(m.initial.errorUsed), csvNumber(m.final.errorUsed), csvNumber(relative(m.final, m.initial)),
           hit ? "1" : "0", csvNumber(s.seconds), std::to_string(s.evaluations), s.finishReason,
           csvNumber(startCheck.error2), csvNumber(startCheck.error2Bar), csvNumber(designCheck.error2),
           csvNumber(designCheck.error2Bar), csvNumber(targetCheck.error2), csvNumber(targetCheck.error2Bar),
           csvNumber(tracedRelative), csvNumber(options.manufacturingMm), csvNumber(manufacturedCheck.error2),
           csvNumber(manufacturedCheck.error2Bar), csvNumber(path.errors.front()), csvNumber(path.peak()), pathText,
           csvNumber(designSplit.cAverage), csvNumber(designSplit.ripple), csvNumber(targetSplit.cAverage),
           csvNumber(targetSplit.ripple), problemPath.string(), obj.string()});
      table.markdownRows.push_back(
          {std::to_string(index), number(target.lowerMm, "%.1f") + ", ±" + number(target.bumpMm, "%.1f"),
           std::to_string(seed), number(m.initial.errorUsed), number(m.final.errorUsed),
           number(relative(m.final, m.initial), "%.2g"), number(s.seconds, "%.1f"), s.finishReason,
           withBar(startCheck.error2, startCheck.error2Bar), withBar(designCheck.error2, designCheck.error2Bar),
           withBar(targetCheck.error2, targetCheck.error2Bar), withBar(manufacturedCheck.error2, manufacturedCheck.error2Bar),
           number(tracedRelative, "%.3f"),
           number(path.errors.front()) + ", " + number(path.peak()) +
               (path.rise() > kBasinBarrierRise ? " (barrier)" : "")});
    }
  }
  std::sort(reachedSeconds.begin(), reachedSeconds.end());
  std::ostringstream summary;
  summary << "**" << reached << " of " << done << " runs reached the tolerance";
  if (!reachedSeconds.empty()) {
    summary << " (in " << number(reachedSeconds.front(), "%.1f") << "–" << number(reachedSeconds.back(), "%.1f")
            << " s, median " << number(reachedSeconds[reachedSeconds.size() / 2], "%.1f") << " s)";
  }
  summary << "; re-traced, " << withinNoise << " of " << done
          << " designs are within three bars of the target reflector's own error and " << withinManufactured << " of "
          << done << " within three bars of the target reflector as made (a form error of σ "
          << number(options.manufacturingMm, "%g") << " mm); " << behindBarrier << " of " << done
          << " lie behind a barrier (the fast path to the target rises more than "
          << number(100 * kBasinBarrierRise, "%g") << " % above their own fast error).**\n\n";
  const std::string algorithmName =
      optimizerAlgorithmName(algorithm ? *algorithm : designSettingsFromProblem(baseProblem).optimizer.algorithm);
  writeTable(options, "Unseen reachable targets: " + baseProblem.name + ", " + options.method + " method, " + algorithmName,
             table,
             secondsBudget(seconds) + " per run (optimizer.max_seconds; no evaluation limit unless the problem sets "
                                      "one); the problem's other budgets" +
                 (options.rayScale != 1 ? ", every ray count × " + number(options.rayScale, "%g") : std::string()),
             summary.str() +
                 "Each target is the base problem's target reflector (" + unseenBaseShape(baseProblem).toString() +
                 ") on its finest lattice (" + std::to_string(targetLatticeSize(baseProblem).nx) + " × " +
                 std::to_string(targetLatticeSize(baseProblem).ny) +
                 "), every parameter of its symmetry lowered by one seeded amount from [4, 8] mm and given its own "
                 "seeded bump, uniform in ±A for one seeded A from [4, 6] mm a target" +
                 (recipe.bumpLattice ? " (the bumps drawn per parameter of the " + options.bumpLattice +
                                           " lattice and interpolated onto the finest: a smooth profile)"
                                     : std::string()) +
                 ", clamped into the case: reachable (it lies on the lattice the "
                 "optimizer ends at) and outside the families it starts from. Its problem file and heights are in "
                 "targets/ (`reflector design targets/NAME.json --method " + options.method +
                 (algorithm ? " --optimizer " + options.optimizer : std::string()) + "` reruns it). Initial, final and relative: Error_used "
                 "as `reflector design` measures it (cd·sr^½; the fast method against the fast far field of the "
                 "target reflector). The traced columns re-check every design afterwards: its OBJ written, read back "
                 "and traced with the target's ray count under seed " + std::to_string(kCheckSeed) +
                 ", which neither the target nor the runs used, against the traced target; the target reflector "
                 "traced alike is the noise floor (the target's own Monte Carlo noise), the start the ceiling. The "
                 "target reflector as made (σ " + number(options.manufacturingMm, "%g") + " mm) is " +
                 std::to_string(kManufacturedCopies) + " copies of it with a smooth form error: every parameter of the start "
                 "lattice doubled moved by " + number(options.manufacturingMm, "%g") +
                 " mm × a seeded normal deviate and interpolated onto the target's lattice as the optimizer resamples, "
                 "traced alike: their mean and its bar (the draws' standard error and their Monte Carlo bar), the "
                 "level a manufactured copy of the target reaches. The fast "
                 "path asks which basin the design lies in: the fast method (the problem's simulation block, as the "
                 "search evaluates) against the fast far field of the target reflector, at the heights "
                 "(1 − t) · design + t · target for t = 0, 0.1, …, 1 (the CSV lists them; it ends at 0). A peak above "
                 "the design's own error (a barrier) means a local search from the design does not reach the target: "
                 "it found another basin; a path falling all the way means it stopped short in the target's.",
             stoppedNote(complete, total, cut));
}

void runExperiment(const ExperimentOptions& options) {
  using Runner = void (*)(const ExperimentOptions&);
  Runner runner = nullptr;
  if (options.table == "table1") runner = runTable1;
  if (options.table == "table2") runner = runTable2;
  if (options.table == "table3") runner = runTable3;
  if (options.table == "optimizers") runner = runOptimizers;
  if (options.table == "unseen") runner = runUnseen;
  if (!runner) {
    throw errorAtKey("experiment", "TABLE",
                     "expected table1, table2, table3, optimizers or unseen, got '" + options.table + "'");
  }
  if (!std::filesystem::is_directory(options.problems)) {
    throw errorAtKey("experiment", "--problems", "no directory '" + options.problems + "'");
  }
  // Made here, gone again if the run fails before it writes anything (a bad --lattice, say).
  const OutputDirectory dir(options.out, "experiment", "--out");
  // Its tables are written at the end of a run of minutes: a place they cannot go is refused now.
  for (const char* extension : {".md", ".csv"}) checkWritable(dir.path() / (options.table + extension));
  // A signal stops the current run (its best so far is measured) and skips the rest; what is
  // done is written.
  StopSignalGuard signals;
  runner(options);
}

}  // namespace

void addExperimentCommand(CLI::App& app) {
  auto* command = app.add_subcommand(
      "experiment", "Regenerate the paper's Tables 1-3, an optimizer comparison, and designs of unseen targets");
  command->footer(
      "Example:\n  reflector experiment table1 --out experiments\n"
      "  reflector experiment optimizers --out experiments --max-seconds 30\n"
      "  reflector experiment unseen --out experiments --problem assets/problems/street-light.json --lattice 8x4 \\\n"
      "    --optimizer continuation\n\n"
      "table1:     paper-A/B/C with the fast method (20 s each) and the tracer (120 s each)\n"
      "table2:     paper-A traced with Phong diffuse/specular ratio 0, 0.05, 0.44, 1 (120 s each)\n"
      "table3:     the wrap error of the target reflectors, fast method (no optimization)\n"
      "optimizers: every optimizer on paper-A/B/C, traced, at one ray budget (at most 60 s each)\n"
      "unseen:     --targets random reachable targets of one problem (default coarse/paper-A: border, lamp,\n"
      "            case), each designed with --seeds seeds (fast, 20 s each) and every design re-traced\n"
      "            with a fresh seed; the targets' problem files are written to DIR/targets\n"
      "            (--optimizer NAME: the runs' algorithm instead of the problem's)\n"
      "Writes DIR/TABLE.md and DIR/TABLE.csv with the paper's figures beside ours. Ctrl-C stops the current\n"
      "run, skips the rest and writes what is done.");
  auto options = std::make_shared<ExperimentOptions>();
  command->add_option("TABLE", options->table, "table1, table2, table3, optimizers or unseen")->required();
  command->add_option("--out", options->out, "Output directory")->required()->check(nonEmptyPath("a directory"));
  command->add_option("--max-seconds", options->maxSeconds, "Wall-time budget of every run (0: unlimited)")
      ->check(finiteRange(0.0, 1e9));
  command->add_option("--max-rays", options->maxRays, "optimizers: the ray budget of every run (default 2e8)")
      ->transform(wholeNumber(1, std::uint64_t{1} << 62));
  command->add_option("--threads", options->threads, "Threads (default: all cores)")->transform(wholeNumber(0, 1024));
  command->add_option("--problems", options->problems, "Directory with paper-A/B/C.json (default: the source tree's)")
      ->check(nonEmptyPath("a directory"));
  command->add_option("--ray-scale", options->rayScale, "Multiply every ray count by this (quick checks)")
      ->check(finiteRange(1e-6, 1.0));
  command->add_option("--problem", options->problem, "unseen: the base problem (default: PROBLEMS/coarse/paper-A.json)")
      ->check(nonEmptyPath("a problem file (.json)"));
  command->add_option("--targets", options->targets, "unseen: how many targets (default 10)")->transform(wholeNumber(1, 10000));
  command->add_option("--seeds", options->seeds, "unseen: optimizer seeds 1..N per target (default 3)")
      ->transform(wholeNumber(1, 1000));
  command->add_option("--lattice", options->lattice, "unseen: NXxNY, the finest lattice instead of the problem's");
  command->add_option("--bump-lattice", options->bumpLattice,
                      "unseen: NXxNY, draw the bumps on this coarser lattice and interpolate them (smooth targets)");
  command->add_option("--manufacturing-mm", options->manufacturingMm,
                      "unseen: sigma (mm) of the target reflector as manufactured, its copies traced beside it (default 0.5)")
      ->check(finiteRange(0.0, 100.0));
  command->add_option("--method", options->method, "unseen: fast (default) or trace");
  command->add_option("--optimizer", options->optimizer, "unseen: the algorithm (default: the problem's optimizer block)");
  command->add_flag("--quiet", options->quiet, "No progress output");
  command->callback([options, command] {
    ExperimentOptions run = *options;
    // An option another table takes does nothing here: refused, not ignored (table1 --targets 3
    // ran the whole table as if it had not been given).
    if (run.table != "unseen") {
      for (const char* name : {"--problem", "--targets", "--seeds", "--lattice", "--bump-lattice", "--manufacturing-mm",
                               "--method", "--optimizer"}) {
        if (command->get_option(name)->count() > 0)
          throw errorAtKey("experiment", name, "is an option of 'experiment unseen', not of '" + run.table + "'");
      }
    }
    if (run.table != "optimizers" && command->get_option("--max-rays")->count() > 0)
      throw errorAtKey("experiment", "--max-rays", "is an option of 'experiment optimizers', not of '" + run.table + "'");
    // table3 runs no search and traces nothing: no clock, no ray count to scale (both were taken
    // and did nothing).
    if (run.table == "table3") {
      for (const char* name : {"--max-seconds", "--ray-scale"}) {
        if (command->get_option(name)->count() > 0)
          throw errorAtKey("experiment", name, "does not act in 'table3' (the fast method's wrap error: no search, no rays)");
      }
    }
    // (Values quoted for a shell where they need it: an --out with a space was written bare.)
    run.commandLine = "reflector experiment " + run.table + " --out " + shellQuoted(run.out);
    for (const char* name : {"--max-seconds", "--max-rays", "--threads", "--problems", "--ray-scale", "--problem",
                             "--targets", "--seeds", "--lattice", "--bump-lattice", "--manufacturing-mm", "--method",
                             "--optimizer"}) {
      auto* option = command->get_option(name);
      if (option->count() > 0) run.commandLine += std::string(" ") + name + " " + shellQuoted(option->as<std::string>());
    }
    if (run.quiet) run.commandLine += " --quiet";
    runExperiment(run);
  });
}

}  // namespace reflector
