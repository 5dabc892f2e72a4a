#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <sys/wait.h>

#include <nlohmann/json.hpp>

#include "app/design_run.h"
#include "geometry/heights_csv.h"
#include "geometry/slope_limit.h"
#include "simulation/optical_set.h"
#include "problem/problem.h"
#include "test_support.h"

using namespace reflector::test;

namespace {



// A CSV as header and rows of cells (the tables quote only text cells without commas).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    FAIL("no column " << name);
    return 0;
  }
  double number(std::size_t row, const std::string& name) const { return std::stod(rows[row][column(name)]); }
};

Csv readCsv(const std::filesystem::path& path) {
  Csv csv;
  std::istringstream text(slurp(path));
  std::string line;
  bool first = true;
  while (std::getline(text, line)) {
    std::vector<std::string> cells;
    std::stringstream cellStream(line);
    std::string cell;
    while (std::getline(cellStream, cell, ',')) cells.push_back(cell);
    if (first) {
      csv.header = cells;
      first = false;
    } else {
      csv.rows.push_back(cells);
    }
  }
  return csv;
}

// Runs one table with tiny budgets (0.2 s a run, 1 % of the rays) on the bundled problems.
Csv runTable(const std::filesystem::path& dir, const std::string& table, std::string& markdown,
             const std::filesystem::path& problems = sourceDir() / "assets" / "problems",
             const std::string& budget = "--max-seconds 0.2") {
  // (table3 runs no search and traces nothing: it takes neither a clock nor a ray scale.)
  const std::string scale = table == "table3" ? std::string() : " " + budget + " --ray-scale 0.01";
  CommandResult result = runReflector("experiment " + table + " --out " + quoted(dir) + scale + " --problems " + quoted(problems));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("wrote") != std::string::npos);
  REQUIRE(std::filesystem::exists(dir / (table + ".md")));
  REQUIRE(std::filesystem::exists(dir / (table + ".csv")));
  markdown = slurp(dir / (table + ".md"));
  CHECK(markdown.find("reflector experiment " + table) != std::string::npos);
  // Text cells are quoted once (RFC 4180), never wrapped in quotes of their own.
  CHECK(slurp(dir / (table + ".csv")).find("\"\"\"") == std::string::npos);
  CHECK(markdown.find("Compare the relative columns") != std::string::npos);
  return readCsv(dir / (table + ".csv"));
}

// Every cell of the named columns parses as a finite number.
void checkFinite(const Csv& csv, const std::vector<std::string>& columns) {
  for (std::size_t row = 0; row < csv.rows.size(); ++row) {
    REQUIRE(csv.rows[row].size() == csv.header.size());
    for (const auto& name : columns) {
      CAPTURE(row);
      CAPTURE(name);
      CHECK(std::isfinite(csv.number(row, name)));
    }
  }
}

// A design never ends worse than it started beyond the noise. The best design is chosen on
// low-ray evaluations and measured once more at rays.max with another seed, so a traced final
// can exceed the initial by noise: allowed up to 3 × (both bars), a 3-sigma bound; the fast
// method (bars 0) must not get worse at all.
void checkNoWorse(const Csv& csv) {
  for (std::size_t row = 0; row < csv.rows.size(); ++row) {
    CAPTURE(row);
    CHECK(csv.number(row, "final") <=
          csv.number(row, "initial") + 3 * (csv.number(row, "initial_bar") + csv.number(row, "final_bar")) + 1e-9);
    CHECK(csv.number(row, "initial") > 0);
  }
}

}  // namespace

TEST_CASE("experiment table1 runs A, B, C with both methods and writes the paper's figures beside") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  Csv csv = runTable(dir, "table1", markdown);
  REQUIRE(csv.header.size() == 21);
  CHECK(csv.header[0] == "problem");
  CHECK(csv.header[2] == "initial");
  CHECK(csv.header.back() == "paper_iterations");
  REQUIRE(csv.rows.size() == 6);
  checkFinite(csv, {"initial", "initial_bar", "final", "final_bar", "relative", "outer", "inner", "evaluations",
                    "rays", "seconds", "paper_initial", "paper_final", "paper_relative"});
  checkNoWorse(csv);
  CHECK(csv.rows[0][0] == "paper-A");
  CHECK(csv.rows[0][1] == "fast");
  CHECK(csv.rows[1][1] == "trace");
  CHECK(csv.rows[5][0] == "paper-C");
  CHECK(csv.number(0, "final_bar") == 0.0);  // the fast method has no bar
  CHECK(csv.number(1, "final_bar") > 0.0);
  CHECK(csv.number(1, "rays") > 0);
  // The paper's figures: A 1.8 ± 0.1, FnD 0.278, LTR 0.17; B's LTR 0.19.
  CHECK(csv.number(0, "paper_initial") == doctest::Approx(1.8));
  CHECK(csv.number(0, "paper_final") == doctest::Approx(0.278));
  CHECK(csv.number(1, "paper_final") == doctest::Approx(0.17));
  CHECK(csv.number(3, "paper_final") == doctest::Approx(0.19));
  CHECK(csv.number(1, "paper_relative") == doctest::Approx(0.17 / 1.8));
  CHECK(markdown.find("0.278 ± 0.004") != std::string::npos);
  CHECK(markdown.find("| 2.0 ± 0.1 |") != std::string::npos);  // the paper's C as it prints it ("2 ± 0.1" before)
  CHECK(markdown.find(" ± 0 |") == std::string::npos);          // the fast rows' finals without a bar
  // Iter. as the paper counts it: resolutions optimized on / rounds of vertices at the last one.
  for (std::size_t row = 0; row < csv.rows.size(); ++row) {
    CAPTURE(row);
    CHECK((csv.number(row, "outer") >= 1) == (csv.number(row, "inner") >= 1));
    CHECK(csv.number(row, "outer") <= 5);  // (2 x 4 doubled up to 32 x 64)
    if (csv.number(row, "outer") >= 1) CHECK(csv.number(row, "inner") <= csv.number(row, "passes"));
  }
  CHECK(markdown.find("the resolutions the run optimized on / at the last one, its rounds of vertices") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment table1 and table3 read paper-A, B and C before the first run") {
  // With paper-B missing, nothing ran (two runs of A were made and thrown away first).
  auto dir = freshTempDir("experiment-problems");
  std::filesystem::create_directories(dir / "problems");
  std::filesystem::copy_file(sourceDir() / "assets" / "problems" / "paper-A.json", dir / "problems" / "paper-A.json");
  for (const char* table : {"table1", "table3"}) {
    CAPTURE(table);
    const std::string budget = std::string(table) == "table1" ? " --max-seconds 5" : "";
    CommandResult result = runReflector(std::string("experiment ") + table + " --out " + quoted(dir / "out") + budget +
                                        " --problems " + quoted(dir / "problems"));
    INFO(result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find("key '--problems': no 'paper-B.json' in") != std::string::npos);
    CHECK(result.output.find(std::string(table) + " paper-A") == std::string::npos);  // no run, no level measured
    CHECK_FALSE(std::filesystem::exists(dir / "out"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment marks a run the signal cut short and counts only the runs that ended") {
  auto dir = freshTempDir("experiment-stop");
  const std::string command = "timeout --preserve-status -s INT 2.5 " + quoted(reflectorBinary()) + " experiment table2 --out " +
                              quoted(dir / "out") + " --max-seconds 30 --ray-scale 0.02 --quiet > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  const std::string markdown = slurp(dir / "out" / "table2.md");
  INFO(markdown);
  // The first run (30 s) was cut: none of the four complete ("after 1 of 4 runs" said before).
  CHECK(markdown.find("**Stopped by a signal: 0 of 4 runs complete; the run it cut short is marked (stopped)") != std::string::npos);
  CHECK(markdown.find("| 0 (stopped) |") != std::string::npos);
  const Csv csv = readCsv(dir / "out" / "table2.csv");
  REQUIRE(csv.rows.size() == 1);
  CHECK(csv.rows[0][csv.column("finish_reason")].rfind("stopped", 0) == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment table1 on the coarse problems runs their traced rows in two stages") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  Csv csv = runTable(dir, "table1", markdown, sourceDir() / "assets" / "problems" / "coarse");
  REQUIRE(csv.rows.size() == 6);
  checkNoWorse(csv);
  CHECK(csv.rows[0][0] == "paper-A-coarse");
  CHECK(csv.rows[0][1] == "fast");
  // "fast+trace", or "fast+trace (fast kept)" when the fast design beat the traced stage's.
  for (std::size_t row : {1, 3, 5}) CHECK(csv.rows[row][1].rfind("fast+trace", 0) == 0);
  CHECK(csv.number(1, "evaluations") > 0);
  CHECK(markdown.find("fast+trace: a two-stage run") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment table2 varies the Phong diffuse-to-specular ratio on A") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  Csv csv = runTable(dir, "table2", markdown);
  REQUIRE(csv.rows.size() == 4);
  CHECK(csv.header[0] == "ratio");
  checkFinite(csv, {"ratio", "diffuse", "specular", "initial", "initial_bar", "final", "final_bar",
                    "initial_over_final", "paper_initial", "paper_final", "paper_initial_over_final"});
  checkNoWorse(csv);
  const double ratios[] = {0, 0.05, 0.44, 1}, paperRatios[] = {2.8, 2.1, 1.5, 1.3};
  for (std::size_t row = 0; row < 4; ++row) {
    CAPTURE(row);
    CHECK(csv.number(row, "ratio") == doctest::Approx(ratios[row]));
    // diffuse + specular stays the problem's 0.95, in the asked ratio.
    CHECK(csv.number(row, "diffuse") + csv.number(row, "specular") == doctest::Approx(0.95).epsilon(1e-5));
    CHECK(csv.number(row, "diffuse") == doctest::Approx(ratios[row] * csv.number(row, "specular")).epsilon(1e-5));
    CHECK(csv.number(row, "paper_initial_over_final") == doctest::Approx(paperRatios[row]));
    CHECK(csv.number(row, "initial_bar") > 0);  // traced
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment table2 on the coarse problems says its runs are two-stage") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  Csv csv = runTable(dir, "table2", markdown, sourceDir() / "assets" / "problems" / "coarse");
  REQUIRE(csv.rows.size() == 4);
  checkNoWorse(csv);
  CHECK(markdown.find("Two-stage runs (optimizer.two_stage)") != std::string::npos);
  std::string plain;
  runTable(dir, "table2", plain);
  CHECK(plain.find("Two-stage runs") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment table3 measures the wrap error of A, B, C against the unwrapped far field") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  Csv csv = runTable(dir, "table3", markdown);
  REQUIRE(csv.rows.size() == 3);
  CHECK(csv.header[0] == "problem");
  CHECK(csv.header.back() == "paper_relative");
  checkFinite(csv, {"start_error", "wrap_4x8", "relative_4x8", "wrap_16x32", "relative_16x32", "paper_wrap"});
  const double paper[] = {0.21, 0.23, 0.13};
  for (std::size_t row = 0; row < 3; ++row) {
    CAPTURE(row);
    CHECK(csv.number(row, "start_error") > 0);
    CHECK(csv.number(row, "wrap_16x32") >= 0);
    CHECK(csv.number(row, "exposed_16x32") > csv.number(row, "exposed_2x4") - 1e-9);
    CHECK(csv.number(row, "paper_wrap") == doctest::Approx(paper[row]));
    // The paper's relative floor: its Table 3 over its Table 1 initial error (in the Markdown only, before).
    const double paperInitial[] = {1.8, 2.2, 2.0};
    CHECK(csv.number(row, "paper_relative") == doctest::Approx(paper[row] / paperInitial[row]));
  }
  CHECK(markdown.find("Wrapped at") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment optimizers runs every algorithm on A, B, C at one ray budget") {
  auto dir = freshTempDir("experiment");
  std::string markdown;
  // The ray budget, not the clock, ends every run (300 000 rays: 150 evaluations at this scale),
  // so the runs are deterministic.
  Csv csv = runTable(dir, "optimizers", markdown, sourceDir() / "assets" / "problems", "--max-seconds 60 --max-rays 300000");
  REQUIRE(csv.rows.size() == 27);
  CHECK(csv.header[1] == "optimizer");
  checkFinite(csv, {"initial", "initial_bar", "final", "final_bar", "relative", "evaluations", "rays", "seconds"});
  checkNoWorse(csv);
  const char* algorithms[] = {"paper", "praxis", "sbplx", "bobyqa", "annealing", "cmaes", "lbfgs", "lm", "continuation"};
  for (std::size_t row = 0; row < 27; ++row) {
    CAPTURE(row);
    CHECK(csv.rows[row][1] == algorithms[row % 9]);
    CHECK(csv.rows[row][0] == std::string("paper-") + "ABC"[row / 9]);
  }
  // Each row ran its own algorithm: runs the ray budget ends are deterministic, so two rows of
  // one problem that ran the same search would agree in their final error, evaluations and rays.
  for (std::size_t row = 0; row < 27; ++row) CHECK(csv.rows[row][csv.column("finish_reason")] == "ray budget spent");
  for (std::size_t problem = 0; problem < 3; ++problem) {
    std::set<std::tuple<std::string, std::string, std::string>> runs;
    for (std::size_t row = 9 * problem; row < 9 * problem + 9; ++row) {
      runs.insert({csv.rows[row][csv.column("final")], csv.rows[row][csv.column("evaluations")], csv.rows[row][csv.column("rays")]});
    }
    CAPTURE(problem);
    CHECK(runs.size() == 9);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment optimizers on the coarse problems is single-stage: every run traced at one ray budget") {
  // The coarse problems name a two-stage run: each run got an unbudgeted fast stage first (its
  // evaluations on the terminal, not in the table; continuation's design its fast stage's).
  auto dir = freshTempDir("experiment");
  CommandResult result = runReflector("experiment optimizers --out " + quoted(dir) +
                                      " --max-seconds 60 --max-rays 30000 --ray-scale 0.01 --problems " +
                                      quoted(sourceDir() / "assets" / "problems" / "coarse"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("fast stage") == std::string::npos);
  Csv csv = readCsv(dir / "optimizers.csv");
  REQUIRE(csv.rows.size() == 27);
  for (std::size_t row = 0; row < 27; ++row) {
    CAPTURE(row);
    const std::string label = "optimizers " + csv.rows[row][0] + " " + csv.rows[row][1] + ": ";
    const std::size_t at = result.output.find(label);
    REQUIRE(at != std::string::npos);
    const std::string line = result.output.substr(at, result.output.find('\n', at) - at);
    // The terminal's evaluations are the table's, and no more than the ray budget allows.
    CHECK(line.find(" " + csv.rows[row][csv.column("evaluations")] + " evals") != std::string::npos);
    CHECK(std::stoull(csv.rows[row][csv.column("rays")]) <= 30000u + 10000u);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment rejects a bad table name or option with exit 2") {
  auto dir = freshTempDir("experiment");
  CommandResult bad = runReflector("experiment table9 --out " + quoted(dir));
  INFO(bad.output);
  CHECK(bad.exitCode == 2);
  CHECK(bad.output.find("table9") != std::string::npos);
  CHECK(bad.output.find("table1, table2, table3, optimizers or unseen") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "table9.md"));
  CommandResult noProblems = runReflector("experiment table1 --out " + quoted(dir) + " --problems " + quoted(dir / "none"));
  CHECK(noProblems.exitCode == 2);
  CHECK(noProblems.output.find("--problems") != std::string::npos);
  CHECK(runReflector("experiment table1 --out " + quoted(dir) + " --ray-scale 0").exitCode == 2);
  CHECK(runReflector("experiment table1").exitCode == 2);  // --out is required
  // Another table's option is refused, not ignored (table1 --targets 3 ran the whole table).
  for (const char* arguments : {"table1 --targets 3", "table2 --lattice 4x8", "table3 --problem x.json", "optimizers --seeds 2",
                                "table1 --max-rays 1000"}) {
    CAPTURE(arguments);
    CommandResult other = runReflector(std::string("experiment ") + arguments + " --out " + quoted(dir / "other"));
    CHECK(other.exitCode == 2);
    CHECK(other.output.find("is an option of 'experiment ") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "other"));
  }
  // A ray budget of no more than one evaluation would end all 27 runs at their start (a table of
  // 1.000s): refused before any run.
  CommandResult tiny = runReflector("experiment optimizers --max-rays 100000 --out " + quoted(dir / "tiny"));
  INFO(tiny.output);
  CHECK(tiny.exitCode == 2);
  CHECK(tiny.output.find("key '--max-rays': 100000 rays are no more than one evaluation of paper-A (200000 rays") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "tiny" / "optimizers.md"));
  for (const char* option : {"--lattice 4y8", "--lattice 0x8", "--lattice 3x8", "--bump-lattice 2y4", "--bump-lattice 8x16",
                             "--method slow", "--optimizer best", "--targets 0", "--seeds 0", "--manufacturing-mm -1"}) {
    CAPTURE(option);
    CommandResult unseen = runReflector("experiment unseen --out " + quoted(dir) + " " + option);
    CHECK(unseen.exitCode == 2);
    CHECK(unseen.output.find(std::string(option).substr(0, std::string(option).find(' '))) != std::string::npos);
  }
  CommandResult noProblem = runReflector("experiment unseen --out " + quoted(dir) + " --problem " + quoted(dir / "none.json"));
  CHECK(noProblem.exitCode == 2);
  CHECK(noProblem.output.find("--problem") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "targets"));
  // An --out that did not exist is not left behind, empty, by a rejected run.
  for (const char* option : {"--lattice 3x8", "--bump-lattice 8x16", "--problem /no/such/problem.json", "--method slow"}) {
    CAPTURE(option);
    CHECK(runReflector("experiment unseen --out " + quoted(dir / "new" / "out") + " " + option).exitCode == 2);
    CHECK_FALSE(std::filesystem::exists(dir / "new"));
  }
  // A table whose place is taken by a directory is refused before the runs (it was refused at
  // their end, after minutes).
  std::filesystem::create_directories(dir / "taken" / "table1.csv");
  CommandResult taken = runReflector("experiment table1 --out " + quoted(dir / "taken"));
  INFO(taken.output);
  CHECK(taken.exitCode == 2);
  CHECK(taken.output.find("table1.csv: cannot write: is a directory") != std::string::npos);
  CHECK(taken.output.find("paper-A") == std::string::npos);  // no run started
  CHECK_FALSE(std::filesystem::exists(dir / "taken" / "table1.md"));
  // table3 has no search and no rays: a clock or a ray scale is refused (both were taken, doing nothing).
  for (const char* option : {"--max-seconds 5", "--ray-scale 0.5"}) {
    CAPTURE(option);
    CommandResult idle = runReflector("experiment table3 --out " + quoted(dir / "t3") + " " + option);
    CHECK(idle.exitCode == 2);
    CHECK(idle.output.find("does not act in 'table3'") != std::string::npos);
  }
  // So is a place a later target's files cannot go (found after the first target's runs, its
  // tables never written).
  std::filesystem::create_directories(dir / "later" / "targets" / "paper-A-coarse-unseen-2-seed-1.obj");
  CommandResult later = runReflector("experiment unseen --out " + quoted(dir / "later") + " --targets 2 --seeds 1 --max-seconds 2 --quiet");
  INFO(later.output);
  CHECK(later.exitCode == 2);
  CHECK(later.output.find("key '--out': ") != std::string::npos);
  CHECK(later.output.find("paper-A-coarse-unseen-2-seed-1.obj: cannot write: is a directory (before the runs") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "later" / "targets" / "paper-A-coarse-unseen-1.csv"));  // no run started
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment unseen designs random reachable targets and re-traces every written design") {
  auto dir = freshTempDir("experiment");
  CommandResult result = runReflector("experiment unseen --out " + quoted(dir) +
                                      " --targets 2 --seeds 1 --max-seconds 0.3 --ray-scale 0.05");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const Csv csv = readCsv(dir / "unseen.csv");
  REQUIRE(csv.rows.size() == 2);
  checkFinite(csv, {"initial", "final", "relative", "seconds", "traced_start", "traced_start_bar", "traced_design",
                    "traced_design_bar", "traced_target", "traced_target_bar", "traced_relative",
                    "traced_manufactured", "traced_manufactured_bar", "fast_path_design", "fast_path_peak"});
  const std::string markdown = slurp(dir / "unseen.md");
  CHECK(markdown.find("runs reached the tolerance") != std::string::npos);
  CHECK(markdown.find("within three bars of the target reflector as made (a form error of σ 0.5 mm)") != std::string::npos);
  CHECK(markdown.find("| target as made, σ 0.5 mm |") != std::string::npos);
  CHECK(markdown.find("lie behind a barrier") != std::string::npos);
  for (std::size_t row = 0; row < csv.rows.size(); ++row) {
    CAPTURE(row);
    const std::string name = csv.rows[row][csv.column("target")];
    CHECK(name == "paper-A-coarse-unseen-" + std::to_string(row + 1));
    CHECK(std::filesystem::is_regular_file(dir / "targets" / (name + ".json")));
    CHECK(std::filesystem::is_regular_file(dir / "targets" / (name + ".csv")));
    CHECK(std::filesystem::is_regular_file(dir / "targets" / (name + "-seed-1.obj")));
    // The fast design never ends worse than it started.
    CHECK(csv.number(row, "final") <= csv.number(row, "initial"));
    // The fast path to the target starts at the design's own final error (the fast method against
    // the fast far field of the target reflector) and ends at 0, eleven points.
    CHECK(csv.number(row, "fast_path_design") == doctest::Approx(csv.number(row, "final")).epsilon(1e-4));
    CHECK(csv.number(row, "fast_path_peak") >= csv.number(row, "fast_path_design"));
    const std::string path = csv.rows[row][csv.column("fast_path")];
    CHECK(std::count(path.begin(), path.end(), ';') == 10);
    CHECK(std::stod(path.substr(path.rfind(';') + 1)) < 1e-6 * csv.number(row, "fast_path_design"));
    // Re-traced with a fresh seed, the target reflector is far closer to its target than the
    // start (the noise floor against the ceiling), and no design beats the floor beyond the
    // noise. (A design this short is not always better than the start re-traced: the fast
    // method has no interreflections, visibility or Phong lobes.)
    CHECK(csv.number(row, "traced_target") < 0.25 * csv.number(row, "traced_start"));
    CHECK(csv.number(row, "traced_design") >=
          csv.number(row, "traced_target") - 3 * (csv.number(row, "traced_target_bar") + csv.number(row, "traced_design_bar")));
    CHECK(csv.number(row, "traced_relative") ==
          doctest::Approx(csv.number(row, "traced_design") / csv.number(row, "traced_start")).epsilon(1e-4));
    // Copies of the target as made (σ 0.5 mm) lie between the target reflector and the start.
    CHECK(csv.number(row, "manufacturing_mm") == 0.5);
    CHECK(csv.number(row, "traced_manufactured") > csv.number(row, "traced_target"));
    CHECK(csv.number(row, "traced_manufactured") < csv.number(row, "traced_start"));
    CHECK(csv.number(row, "traced_manufactured_bar") > 0);
    // The traced Error_2s in quadrature: the C-averaged error and the C ripple.
    CHECK(std::hypot(csv.number(row, "traced_design_c_average"), csv.number(row, "traced_design_c_ripple")) ==
          doctest::Approx(csv.number(row, "traced_design")).epsilon(1e-4));
    CHECK(std::hypot(csv.number(row, "traced_target_c_average"), csv.number(row, "traced_target_c_ripple")) ==
          doctest::Approx(csv.number(row, "traced_target")).epsilon(1e-4));
  }
  CHECK(csv.rows[0][csv.column("target")] != csv.rows[1][csv.column("target")]);
  CHECK(slurp(dir / "targets" / "paper-A-coarse-unseen-1.csv") != slurp(dir / "targets" / "paper-A-coarse-unseen-2.csv"));
  // The targets' problem files carry the ray counts the rows ran with (--ray-scale 0.05 of coarse
  // paper-A's 4 000 000, 10 000 and 2 560 000): a design of one runs as its row did.
  const nlohmann::json written = nlohmann::json::parse(slurp(dir / "targets" / "paper-A-coarse-unseen-1.json"));
  CHECK(written["target"]["rays"].get<std::uint64_t>() == 200000);
  CHECK(written["simulation"]["rays"].get<std::uint64_t>() == 500);
  CHECK(written["optimizer"]["rays"]["start"].get<std::uint64_t>() == 500);
  CHECK(written["optimizer"]["rays"]["max"].get<std::uint64_t>() == 128000);
  CHECK(written["optimizer"]["algorithm"] == "continuation");
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment unseen takes another problem, its measured lamp and a lattice of its own") {
  auto dir = freshTempDir("experiment");
  const auto problem = sourceDir() / "assets" / "problems" / "measured-lamp.json";
  CommandResult result = runReflector("experiment unseen --out " + quoted(dir) + " --problem " + quoted(problem) +
                                      " --lattice 4x8 --targets 1 --seeds 1 --max-seconds 0.3 --ray-scale 0.05"
                                      " --manufacturing-mm 0");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const Csv csv = readCsv(dir / "unseen.csv");
  REQUIRE(csv.rows.size() == 1);
  CHECK(csv.number(0, "traced_target") < 0.25 * csv.number(0, "traced_start"));
  // Made to 0 mm, the copies are the target reflector, traced under the same seed.
  CHECK(csv.number(0, "manufacturing_mm") == 0);
  CHECK(csv.number(0, "traced_manufactured") == doctest::Approx(csv.number(0, "traced_target")).epsilon(1e-5));
  CHECK(slurp(dir / "unseen.md").find("--manufacturing-mm 0") != std::string::npos);
  // The written problem file is the base's with its lattice and an absolute lamp file.
  const std::string json = slurp(dir / "targets" / (csv.rows[0][csv.column("target")] + ".json"));
  CHECK(json.find("\"max_nx\": 4") != std::string::npos);
  CHECK(json.find((sourceDir() / "assets" / "lamps").string()) != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment unseen traces the start as the runs start from it, under max_slope_deg limited") {
  // Coarse paper-A with a 10 deg limit (its 30 mm plane start meets the border at 31-50 deg) and
  // a lighter target; the traced start equals simulate's trace of the limited start's heights
  // (same rays and seed, the same traced target), and differs from the start left free.
  auto dir = freshTempDir("experiment-slope");
  std::string text = slurp(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  text.replace(text.find("\"case_height_mm\": 60,"), 21, "\"case_height_mm\": 60, \"max_slope_deg\": 10,");
  text.replace(text.find("\"rays\": 4000000"), 15, "\"rays\": 200000");
  const auto problem = dir / "limited.json";
  std::ofstream(problem) << text;
  CommandResult result = runReflector("experiment unseen --out " + quoted(dir / "out") + " --problem " + quoted(problem) +
                                      " --targets 1 --seeds 1 --max-seconds 0.3 --manufacturing-mm 0");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const Csv csv = readCsv(dir / "out" / "unseen.csv");
  REQUIRE(csv.rows.size() == 1);
  const auto targetProblem = dir / "out" / "targets" / (csv.rows[0][csv.column("target")] + ".json");

  const reflector::Problem loaded = reflector::loadProblem(targetProblem);
  const reflector::ReflectorSurface start = reflector::measuredStartSurface(loaded);
  REQUIRE(reflector::steepestFaceDeg(start, start.heights()) <= 10.0 + 1e-9);
  reflector::writeHeightsCsv(dir / "start.csv", start.lattice(), start.heights());
  auto tracedError = [&](const std::string& reflectorOption) {
    CommandResult check = runReflector("simulate " + quoted(targetProblem) + reflectorOption +
                                       " --method trace --rays 200000 --seed 99 --out " + quoted(dir / "check.cgamma"));
    INFO(check.output);
    REQUIRE(check.exitCode == 0);
    const std::size_t at = check.output.find("Error_2");
    REQUIRE(at != std::string::npos);
    return std::stod(check.output.substr(check.output.find_first_of("0123456789", at + 7)));
  };
  // (simulate --shape start limits the start too, as design measures it: the free start is
  // the shape as sampled.)
  std::vector<std::string> warnings;
  const reflector::ReflectorSurface free =
      reflector::surfaceFromShape(loaded, loaded.start, reflector::startLatticeSize(loaded), warnings);
  reflector::writeHeightsCsv(dir / "free.csv", free.lattice(), free.heights());
  const double limited = tracedError(" --reflector " + quoted(dir / "start.csv"));
  CHECK(tracedError(" --shape start") == limited);
  const double unlimited = tracedError(" --reflector " + quoted(dir / "free.csv"));
  CHECK(csv.number(0, "traced_start") == doctest::Approx(limited).epsilon(2e-5));
  CHECK(std::abs(limited - unlimited) > 20 * csv.number(0, "traced_start_bar"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("experiment's header gives a command line a shell runs again, its values quoted where they need it") {
  auto dir = freshTempDir("experiment-quote");
  const std::filesystem::path out = dir / "with space";
  CommandResult result = runReflector("experiment table3 --out " + quoted(out) + " --threads 1 --quiet");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const std::string markdown = slurp(out / "table3.md");
  CHECK(markdown.find("Command: `reflector experiment table3 --out '" + out.string() + "' --threads 1 --quiet`") != std::string::npos);
  std::filesystem::remove_all(dir);
}
