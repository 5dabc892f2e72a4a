#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/file_io.h"
#include "core/math.h"
#include "photometry/photometric_io.h"
#include "test_support.h"
#include "trace/light_tracer.h"

using namespace reflector::test;

namespace {
// A small fast-method problem: the paper's rectangle, 2 × 4 start (4 parameters under bilateral
// symmetry) doubling once to 4 × 8, a plane target; a few seconds at most.
std::filesystem::path writeProblem(const std::filesystem::path& dir, const std::string& optimizer, int maxNx = 4, int maxNy = 8) {
  auto path = dir / "small.json";
  std::ofstream(path) << R"({"name": "small", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4, "max_nx": )" + std::to_string(maxNx) + R"(, "max_ny": )" +
                              std::to_string(maxNy) + R"(}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 40}, "rays": 20000, "seed": 3},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast", "rays": 4000, "batches": 4},
    "optimizer": )" + paperUnlessNamed(optimizer) + "}";
  return path;
}


// report.json of `design PROBLEM --out OUT --quiet`, which must succeed.
nlohmann::json designReport(const std::filesystem::path& problem, const std::filesystem::path& out) {
  CommandResult result = runReflector("design " + quoted(problem) + " --out " + quoted(out) + " --quiet");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  return nlohmann::json::parse(slurp(out / "report.json"));
}

// Error_2 that `simulate PROBLEM --reflector REFLECTOR --method fast` prints (it writes OUT).
double fastSimulatedError(const std::filesystem::path& problem, const std::filesystem::path& reflector,
                          const std::filesystem::path& out) {
  CommandResult check = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(reflector) + " --method fast --out " +
                                     quoted(out));
  INFO(check.output);
  REQUIRE(check.exitCode == 0);
  const std::size_t at = check.output.find("Error_2");
  REQUIRE(at != std::string::npos);
  return std::stod(check.output.substr(check.output.find_first_of("0123456789", at + 7)));
}

}  // namespace

TEST_CASE("design runs a fast problem to its budget and writes every output") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 1500, "family_budget": 81})");
  CommandResult result = runReflector("design " + quoted(problem) + " --out " + quoted(dir / "out") + " --log " +
                                      quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("pass 1 ") != std::string::npos);
  CHECK(result.output.find("Error_used") != std::string::npos);
  for (const char* name : {"reflector.obj", "reflector.ply", "reflector.stl", "heights.csv", "result.cgamma", "result.ies",
                           "result.ldt", "report.json", "progress.csv", "checkpoint.json"}) {
    CAPTURE(name);
    CHECK(std::filesystem::exists(dir / "out" / name));
  }
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(report["final_error"]["error_used"].get<double>() < report["initial_error"]["error_used"].get<double>());
  CHECK(report["relative_error"].get<double>() < 1.0);
  // (At least the budget less one pass's Status ranking, 8 evaluations on the 4 x 8 level's 8 parameters.)
  CHECK(report["evaluations"].get<int>() >= 1500 - 8);
  CHECK(report["evaluations"].get<int>() <= 1500);
  CHECK(report["final_error"]["bar"].get<double>() == 0.0);  // the fast method
  CHECK(report["levels"].size() >= 1);
  CHECK(report["lattice"]["tessellation"].get<std::string>() == "paper");  // the default, bilateral or not
  // The problem as given, so the outputs place the lamp (they named only the problem's name).
  CHECK(report["problem_file"].get<std::string>() == std::filesystem::absolute(problem).lexically_normal().string());
  CHECK(report["problem_input"]["lamp"]["position_mm"][2].get<double>() == 10.0);
  CHECK(report["problem_input"]["case_height_mm"].get<double>() == 60.0);
  // A fast design's result files and the terminal say the candela are the fast model's.
  CHECK(slurp(dir / "out" / "result.ies").find("fast method") != std::string::npos);
  CHECK(result.output.find("result.* hold the fast method's far field") != std::string::npos);
  // … and how far its split's sampling moves them (a 4 x 8 design's pieces are up to 20 degrees
  // and more across: simulate's check, said beside that note and in the report).
  REQUIRE(report.contains("fast_split_check"));
  CHECK(report["fast_split_check"]["checked"] == true);
  CHECK(report["fast_split_check"].contains("worst_cell"));
  const double moved = report["fast_split_check"]["relative_change"].get<double>();
  CHECK(report["fast_split_check"]["widest_piece_deg"].get<double>() > 10.0);
  CHECK(moved > 0.05);
  CHECK(result.output.find("sampled coarsely: split finer (pieces up to ") != std::string::npos);
  const CommandResult simulated = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "out" / "reflector.obj") +
                                               " --method fast --json --out " + quoted(dir / "again.cgamma"));
  REQUIRE(simulated.exitCode == 0);
  const std::string json = simulated.output.substr(simulated.output.find('{'), simulated.output.rfind('}') - simulated.output.find('{') + 1);
  CHECK(nlohmann::json::parse(json)["fast_split_check"]["relative_change"].get<double>() == doctest::Approx(moved).epsilon(1e-3));
  // progress.csv: a header, the initial evaluation and one line per pass.
  std::string csv = slurp(dir / "out" / "progress.csv");
  CHECK(static_cast<int>(std::count(csv.begin(), csv.end(), '\n')) == report["passes"].get<int>() + 2);
  std::string log = slurp(dir / "log.jsonl");
  CHECK(static_cast<int>(std::count(log.begin(), log.end(), '\n')) == report["passes"].get<int>() + 1);
  // The written reflector is a valid mesh for `simulate`.
  CHECK(runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "out" / "heights.csv") +
                     " --method fast --out " + quoted(dir / "check.cgamma")).exitCode == 0);
  // report.json's surface block is what `info` reads from the written OBJ (to its float rounding).
  CommandResult info = runReflector("info --json " + quoted(dir / "out" / "reflector.obj"));
  REQUIRE(info.exitCode == 0);
  auto mesh = nlohmann::json::parse(info.output);
  const auto& surface = report["surface"];
  CHECK(surface["area_mm2"].get<double>() == doctest::Approx(mesh["area_mm2"].get<double>()).epsilon(1e-5));
  CHECK(surface["area_mm2"].get<double>() >= surface["projected_area_mm2"].get<double>());
  CHECK(surface["projected_area_mm2"].get<double>() == doctest::Approx(200.0 * 100.0).epsilon(1e-6));
  for (const char* key : {"max", "area_mean"}) {
    CAPTURE(key);
    CHECK(surface["slope_deg"][key].get<double>() == doctest::Approx(mesh["slope_deg"][key].get<double>()).epsilon(1e-4));
  }
  CHECK(surface["slope_deg"]["max"].get<double>() > 0.0);
  CHECK(surface["slope_deg"]["max"].get<double>() < 90.0);
  CHECK(result.output.find("surface    slopes up to ") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design under max_slope_deg writes and measures a reflector with no face steeper than the limit") {
  auto dir = freshTempDir("design-slope");
  const auto free = writeProblem(dir, R"({"max_evaluations": 300, "family_budget": 27})");
  std::string text = slurp(free);
  text.replace(text.find("\"case_height_mm\": 60,"), 21, "\"case_height_mm\": 60, \"max_slope_deg\": 15,");
  const auto bounded = dir / "bounded.json";
  std::ofstream(bounded) << text;
  std::map<std::string, double> steepest;
  for (const auto& run : {std::pair{std::string("free"), free}, {std::string("bounded"), bounded}}) {
    // (Plain names, not a structured binding: clang 14 cannot capture one in CAPTURE's lambda.)
    const std::string& name = run.first;
    const std::filesystem::path& problem = run.second;
    CAPTURE(name);
    const nlohmann::json report = designReport(problem, dir / name);
    steepest[name] = report["surface"]["slope_deg"]["max"].get<double>();
    // The written mesh (floats) reads back the same.
    auto mesh = nlohmann::json::parse(runReflector("info --json " + quoted(dir / name / "reflector.obj")).output);
    CHECK(mesh["slope_deg"]["max"].get<double>() == doctest::Approx(steepest[name]).epsilon(1e-4));
    // What simulate measures of the written heights is what the design measured (fast method):
    // the heights written are the limited ones.
    const double simulated = fastSimulatedError(problem, dir / name / "heights.csv", dir / (name + ".cgamma"));
    CHECK(simulated == doctest::Approx(report["final_error"]["error_used"].get<double>()).epsilon(1e-5));
  }
  CHECK(steepest["free"] > 20.0);  // the limit binds
  CHECK(steepest["bounded"] <= 15.0 + 1e-9);
  CHECK(steepest["bounded"] > 14.0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design under max_slope_deg writes a rotational profile.csv whose segments keep the limit too") {
  // A deep bowl start on the 32 x 32 circle, limited to 45 deg and written after one evaluation:
  // the faces alone kept the limit, the profile through the rings (the turned part) did not.
  auto dir = freshTempDir("design-profile-slope");
  std::ofstream(dir / "bowl.json") << R"({"name": "bowl", "border": {"type": "circle", "radius_mm": 80, "segments": 96},
    "case_height_mm": 60, "grid": {"nx": 32, "ny": 32, "max_nx": 32, "max_ny": 32}, "symmetry": "rotational",
    "max_slope_deg": 45, "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "paraboloid", "focus_mm": [0, 0, 50], "focal_length_mm": 10},
    "target": {"shape": {"shape": "plane", "height_mm": 20}}, "simulation": {"method": "fast"},
    "optimizer": {"algorithm": "paper"}})";
  CommandResult result =
      runReflector("design " + quoted(dir / "bowl.json") + " --max-evaluations 1 --quiet --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  std::istringstream rows(slurp(dir / "out" / "profile.csv"));
  std::vector<std::pair<double, double>> profile;
  for (std::string line; std::getline(rows, line);) {
    if (line.empty() || line[0] == '#' || line[0] == 'r') continue;
    profile.emplace_back(std::stod(line), std::stod(line.substr(line.find(',') + 1)));
  }
  REQUIRE(profile.size() > 40);  // every ring's radius: the limit moved the heights off the knots
  CHECK(profile.back().second == 0.0);  // the rim row
  double steepest = 0.0;
  for (std::size_t k = 1; k < profile.size(); ++k) {
    const double rise = std::abs(profile[k].second - profile[k - 1].second), run = profile[k].first - profile[k - 1].first;
    REQUIRE(run > 0.0);
    steepest = std::max(steepest, std::atan(rise / run) * 180.0 / reflector::kPi);
  }
  CHECK(steepest <= 45.0 + 1e-4);  // (rows to the nanometre)
  CHECK(steepest > 44.0);          // the limit binds
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(report["surface"]["slope_deg"]["max"].get<double>() <= 45.0 + 1e-9);
  std::filesystem::remove_all(dir);
}

namespace {
// A bilateral problem as given (the paper's split) and with grid.tessellation mirrored.
std::filesystem::path mirroredVariant(const std::filesystem::path& problem) {
  std::string text = slurp(problem);
  const std::string grid = "\"max_ny\": 8}";
  text.replace(text.find(grid), grid.size(), "\"max_ny\": 8, \"tessellation\": \"mirrored\"}");
  const auto mirrored = problem.parent_path() / "mirrored.json";
  std::ofstream(mirrored) << text;
  return mirrored;
}
}  // namespace

TEST_CASE("design with grid.tessellation mirrored writes a mirror-symmetric reflector and far field, and says so") {
  auto dir = freshTempDir("design-mirrored");
  const auto paper = writeProblem(dir, R"({"max_evaluations": 300, "family_budget": 27})");
  const auto mirrored = mirroredVariant(paper);
  std::map<std::string, double> asymmetry;
  for (const auto& run : {std::pair{std::string("paper"), paper}, {std::string("mirrored"), mirrored}}) {
    const std::string& name = run.first;
    const std::filesystem::path& problem = run.second;
    CAPTURE(name);
    const nlohmann::json report = designReport(problem, dir / name);
    CHECK(report["lattice"]["tessellation"].get<std::string>() == name);
    // The written OBJ is the mesh the design measured: simulated, it gives the report's final error.
    const double simulated = fastSimulatedError(problem, dir / name / "reflector.obj", dir / (name + ".cgamma"));
    CHECK(simulated == doctest::Approx(report["final_error"]["error_used"].get<double>()).epsilon(1e-4));
    // result.cgamma: the RMS of I(C) − I(−C) over its peak.
    const reflector::CGammaMatrix far = reflector::readPhotometricFile(dir / name / "result.cgamma").matrix;
    double peak = 0.0, sum = 0.0;
    for (double v : far.values) peak = std::max(peak, v);
    for (std::size_t i = 0; i < far.cCount(); ++i) {
      for (std::size_t j = 0; j < far.gammaCount(); ++j) sum += std::pow(far.at(i, j) - far.at((far.cCount() - i) % far.cCount(), j), 2);
    }
    asymmetry[name] = std::sqrt(sum / static_cast<double>(far.values.size())) / peak;
  }
  MESSAGE("C against -C, RMS over the peak: paper " << asymmetry["paper"] << ", mirrored " << asymmetry["mirrored"]);
  // (Measured: 0.092 and 0.021; what is left is the fast method's samples of the middle row's
  // planar cells right above the lamp, whose diagonal is not mirrored.)
  CHECK(asymmetry["paper"] > 3 * asymmetry["mirrored"]);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design resumed from a checkpoint ends where the uninterrupted run ends") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 2500, "family_budget": 81})");
  REQUIRE(runReflector("design " + quoted(problem) + " --quiet --out " + quoted(dir / "whole")).exitCode == 0);
  auto whole = nlohmann::json::parse(slurp(dir / "whole" / "report.json"));
  // Cut by the clock (mostly inside a pass), then resumed without a time budget.
  int cutByClock = 0;
  for (const char* seconds : {"0.02", "0.06", "0.15"}) {
    CAPTURE(seconds);
    auto cutDir = dir / (std::string("cut-") + seconds);
    CommandResult cut = runReflector("design " + quoted(problem) + " --quiet --max-seconds " + seconds + " --out " + quoted(cutDir));
    REQUIRE(cut.exitCode == 0);
    // ("time budget spent", or "... (in a pass: its best so far is the design)" when the cut
    // pass had already found a better surface.)
    const std::string reason = nlohmann::json::parse(slurp(cutDir / "report.json"))["finish_reason"];
    if (reason.rfind("time budget spent", 0) == 0) ++cutByClock;
    CommandResult resumed = runReflector("design " + quoted(problem) + " --quiet --resume --max-seconds 0 --out " + quoted(cutDir));
    INFO(resumed.output);
    REQUIRE(resumed.exitCode == 0);
    auto again = nlohmann::json::parse(slurp(cutDir / "report.json"));
    CHECK(again["finish_reason"] == whole["finish_reason"]);
    CHECK(again["evaluations"] == whole["evaluations"]);
    CHECK(again["passes"] == whole["passes"]);
    CHECK(again["final_error"]["error_used"].get<double>() == whole["final_error"]["error_used"].get<double>());
    CHECK(slurp(cutDir / "heights.csv") == slurp(dir / "whole" / "heights.csv"));
  }
  CHECK(cutByClock >= 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --resume refuses a checkpoint of another problem of the same name or of another method") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 300})");
  REQUIRE(runReflector("design " + quoted(problem) + " --quiet --out " + quoted(dir / "run")).exitCode == 0);
  // The budgets may change between a run and its resume.
  writeProblem(dir, R"({"max_evaluations": 600})");
  CommandResult more = runReflector("design " + quoted(problem) + " --quiet --resume --out " + quoted(dir / "run"));
  INFO(more.output);
  CHECK(more.exitCode == 0);
  // Another target under the same name: once accepted, the report mixing both runs.
  std::string text = slurp(problem);
  const std::string focal = "\"focal_length_mm\": 40";
  text.replace(text.find(focal), focal.size(), "\"focal_length_mm\": 20");
  std::ofstream(problem) << text;
  CommandResult other = runReflector("design " + quoted(problem) + " --quiet --resume --out " + quoted(dir / "run"));
  INFO(other.output);
  CHECK(other.exitCode == 2);
  CHECK(other.output.find("checkpoint.json: key 'problem_digest': belongs to another version of problem 'small'") != std::string::npos);
  // The fast run's checkpoint resumed by a traced run.
  writeProblem(dir, R"({"max_evaluations": 600})");
  CommandResult traced = runReflector("design " + quoted(problem) + " --quiet --resume --method trace --out " + quoted(dir / "run"));
  INFO(traced.output);
  CHECK(traced.exitCode == 2);
  CHECK(traced.output.find("key 'method': was written by a 'fast' run, not a 'trace' one") != std::string::npos);
  // A checkpoint of another cell split, or one from before the split was recorded (its cells were
  // the paper's) resumed by a mirrored run: its heights were searched on another mesh.
  const auto mirrored = mirroredVariant(problem);
  REQUIRE(runReflector("design " + quoted(mirrored) + " --quiet --out " + quoted(dir / "mirrored")).exitCode == 0);
  const std::string kept = slurp(dir / "mirrored" / "checkpoint.json");
  nlohmann::json edited = nlohmann::json::parse(kept);
  REQUIRE(edited["tessellation"] == "mirrored");
  REQUIRE(nlohmann::json::parse(slurp(dir / "run" / "checkpoint.json"))["tessellation"] == "paper");
  edited["tessellation"] = "paper";
  std::ofstream(dir / "mirrored" / "checkpoint.json") << edited.dump();
  CommandResult split = runReflector("design " + quoted(mirrored) + " --quiet --resume --out " + quoted(dir / "mirrored"));
  INFO(split.output);
  CHECK(split.exitCode == 2);
  CHECK(split.output.find("checkpoint.json: key 'tessellation': is 'paper', but this problem's cells are split 'mirrored'") !=
        std::string::npos);
  edited.erase("tessellation");
  std::ofstream(dir / "mirrored" / "checkpoint.json") << edited.dump();
  CommandResult old = runReflector("design " + quoted(mirrored) + " --quiet --resume --out " + quoted(dir / "mirrored"));
  INFO(old.output);
  CHECK(old.exitCode == 2);
  CHECK(old.output.find("key 'tessellation': is missing (a checkpoint from before cells could be mirrored)") != std::string::npos);
  // The checkpoint as written resumes.
  std::ofstream(dir / "mirrored" / "checkpoint.json") << kept;
  CommandResult again = runReflector("design " + quoted(mirrored) + " --quiet --resume --out " + quoted(dir / "mirrored"));
  INFO(again.output);
  CHECK(again.exitCode == 0);
  // A damaged checkpoint: the line, as a problem file's JSON error names it.
  std::ofstream(dir / "run" / "checkpoint.json") << "{\"x\":\n";
  CommandResult damaged = runReflector("design " + quoted(problem) + " --quiet --resume --out " + quoted(dir / "run"));
  INFO(damaged.output);
  CHECK(damaged.exitCode == 2);
  CHECK(damaged.output.find((dir / "run" / "checkpoint.json").string() + ":2: invalid JSON: syntax error") != std::string::npos);
  // A key given twice (a hand edit that meant to replace it): named, not the last kept silently.
  std::string twice = kept;
  REQUIRE(twice.front() == '{');
  twice.insert(1, "\"tessellation\": \"paper\", ");
  std::ofstream(dir / "mirrored" / "checkpoint.json") << twice;
  CommandResult duplicated = runReflector("design " + quoted(mirrored) + " --quiet --resume --out " + quoted(dir / "mirrored"));
  INFO(duplicated.output);
  CHECK(duplicated.exitCode == 2);
  CHECK(duplicated.output.find("checkpoint.json: key 'tessellation': appears twice in one object") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --resume refuses a checkpoint whose target file changed, naming the file, and writes nothing") {
  // (The problem's digest is of its own text: a target file replaced under its name was resumed,
  // and the history mixed errors against two targets.)
  auto dir = freshTempDir("design-inputs");
  auto problem = writeProblem(dir, R"({"max_evaluations": 300})");
  std::string text = slurp(problem);
  const std::string shape = R"("target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 10], "focal_length_mm": 40}, "rays": 20000, "seed": 3})";
  REQUIRE(text.find(shape) != std::string::npos);
  text.replace(text.find(shape), shape.size(), R"("target": {"file": "t.ies"})");
  std::ofstream(problem) << text;
  const std::string original = slurp(sourceDir() / "assets" / "lamps" / "project-downlight.ies");
  std::ofstream(dir / "t.ies") << original;
  const std::string run = "design " + quoted(problem) + " --quiet --out " + quoted(dir / "run");
  REQUIRE(runReflector(run).exitCode == 0);
  // The same file: resumed (with a larger budget).
  CommandResult same = runReflector(run + " --resume --max-evaluations 400");
  INFO(same.output);
  CHECK(same.exitCode == 0);
  // Another target under the same name: its candela halved (the lamp line's multiplier).
  std::string other = original;
  const std::string lampLine = "\n1 1000 1 ";  // (after TILT=NONE)
  REQUIRE(other.find(lampLine) != std::string::npos);
  other.replace(other.find(lampLine), lampLine.size(), "\n1 1000 0.5 ");
  std::ofstream(dir / "t.ies") << other;
  const std::string checkpoint = slurp(dir / "run" / "checkpoint.json"), report = slurp(dir / "run" / "report.json");
  CommandResult changed = runReflector(run + " --resume --max-evaluations 600");
  INFO(changed.output);
  CHECK(changed.exitCode == 2);
  CHECK(changed.output.find((dir / "run" / "checkpoint.json").string() +
                            ": key 'inputs_digest': a file the problem refers to changed since the run this checkpoint "
                            "continues (target.file 't.ies')") != std::string::npos);
  // … and only that: the problem's and the target file's warnings came before it.
  CHECK(changed.output.find("warning:") == std::string::npos);
  CHECK(slurp(dir / "run" / "checkpoint.json") == checkpoint);
  CHECK(slurp(dir / "run" / "report.json") == report);
  // A damaged checkpoint of the same inputs is refused before any warning too (the designer's
  // keys were checked after the warnings and the target).
  std::ofstream(dir / "t.ies") << original;
  nlohmann::json damaged = nlohmann::json::parse(checkpoint);
  REQUIRE(damaged["history"].size() >= 1);
  damaged["history"][0]["evaluations"] = 1000000000;
  std::ofstream(dir / "run" / "checkpoint.json") << damaged.dump(1);
  CommandResult refused = runReflector(run + " --resume --max-evaluations 600");
  INFO(refused.output);
  CHECK(refused.exitCode == 2);
  CHECK(refused.output.find("checkpoint.json: key 'history[0].evaluations': is 1000000000, more than the run's") != std::string::npos);
  CHECK(refused.output.find("warning:") == std::string::npos);
  std::ofstream(dir / "t.ies") << other;
  // A checkpoint written before the files were recorded resumes unchecked.
  nlohmann::json older = nlohmann::json::parse(checkpoint);
  REQUIRE(older.contains("inputs_digest"));
  REQUIRE(older["input_digests"].contains("target.file"));
  older.erase("inputs_digest");
  older.erase("input_digests");
  std::ofstream(dir / "run" / "checkpoint.json") << older.dump(1);
  CommandResult old = runReflector(run + " --resume --max-evaluations 600");
  INFO(old.output);
  CHECK(old.exitCode == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a run that finishes at the conic start's entry evaluates nothing after it") {
  // report.json's evaluations are its last history entry's: it re-evaluated the design under the
  // lattice search's smoothing first, one more (10 gave 12 with continuation, 11 with paper).
  auto dir = freshTempDir("design");
  const std::string problem = quoted(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  for (const char* algorithm : {"continuation", "paper"}) {
    INFO(algorithm);
    const std::filesystem::path out = dir / algorithm;
    CommandResult result = runReflector("design " + problem + " --method fast --optimizer " + algorithm +
                                        " --max-evaluations 10 --out " + quoted(out));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    const nlohmann::json report = nlohmann::json::parse(slurp(out / "report.json"));
    CHECK(report["finish_reason"] == "evaluation budget spent");
    CHECK(report["evaluations"] == report["history"].back()["evaluations"]);
    // (The paper's search's budget-cut pass hands out its best candidate as evaluated since
    // 2026-12-24: it measured the new base once more, 11; continuation's conic start keeps one
    // of its share for the plain evaluation of its grid's best: it came on top, 11.)
    const int expected = 10;
    CHECK(report["evaluations"].get<int>() == expected);
    // The terminal's line for the last entry gives its family, as the files do (it printed the
    // designer's current family, 0 after a conic start, where the files said 9).
    const std::string family = "family " + std::to_string(report["history"].back()["family_size"].get<std::uint64_t>()) +
                               "  evals " + std::to_string(expected) + " ";
    CHECK(result.output.find(family) != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --max-seconds without an evaluation budget runs until the clock, not the default 100 000 evaluations") {
  // report.json's budgets say what the run was given. (A fast 4 × 8 run's conic start alone
  // spends 65 000 evaluations: the default would end it seconds before a 20 s clock.)
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "conic_start": false, "tolerance_relative": 0})", 2, 4);
  auto budgets = [&](const std::string& options, const std::string& out) {
    CommandResult result = runReflector("design " + quoted(problem) + " --quiet " + options + " --out " + quoted(dir / out));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    return nlohmann::json::parse(slurp(dir / out / "report.json"));
  };
  nlohmann::json timed = budgets("--max-seconds 0.5", "timed");
  CHECK(timed["budgets"]["max_evaluations"].is_null());
  CHECK(timed["budgets"]["max_seconds"] == 0.5);
  CHECK(timed["budgets"]["max_rays"].is_null());
  CHECK(timed["finish_reason"].get<std::string>().rfind("time budget spent", 0) == 0);
  nlohmann::json counted = budgets("--max-seconds 30 --max-evaluations 3000", "counted");
  CHECK(counted["budgets"]["max_evaluations"] == 3000);
  CHECK(counted["finish_reason"] == "evaluation budget spent");
  // At most the budget: a pass whose Status ranking (4 evaluations here) would reach it is not begun.
  CHECK(counted["evaluations"].get<int>() <= 3000);
  CHECK(counted["evaluations"].get<int>() >= 3000 - 4);
  nlohmann::json untimed = budgets("--max-evaluations 3000", "untimed");
  CHECK(untimed["budgets"]["max_seconds"].is_null());
  // No time budget: the default evaluation budget (the same problem file, a tolerance that ends it).
  writeProblem(dir, R"({"algorithm": "continuation", "conic_start": false, "tolerance_relative": 0.5})", 2, 4);
  nlohmann::json plain = budgets("", "plain");
  CHECK(plain["budgets"]["max_evaluations"] == 100000);
  std::filesystem::remove_all(dir);
}

TEST_CASE("SIGINT stops design cleanly and writes the best so far") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 100000000, "tolerance_relative": 0})", 32, 64);
  std::string command = "timeout --preserve-status -s INT 2 " + quoted(reflectorBinary()) + " design " + quoted(problem) + " --quiet --out " +
                        quoted(dir / "out") + " > /dev/null 2>&1";
  int status = std::system(command.c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);  // as shells report an interrupted program (it exited 0)
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(report["finish_reason"] == "stopped");
  // A pass the stop cut is named so ("a pass the clock cut" said the clock did it).
  CHECK(report["design_source"].get<std::string>().find("the clock") == std::string::npos);
  CHECK(std::filesystem::exists(dir / "out" / "reflector.obj"));
  // SIGTERM: 143 (a second signal: design_run_test.cpp).
  const std::string binary = quoted(reflectorBinary()), out2 = quoted(dir / "out2");
  status = std::system(("timeout --preserve-status -s TERM 2 " + binary + " design " + quoted(problem) + " --quiet --out " +
                        out2 + " > /dev/null 2>&1").c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 143);
  CHECK(nlohmann::json::parse(slurp(dir / "out2" / "report.json"))["finish_reason"] == "stopped");
  std::filesystem::remove_all(dir);
}

TEST_CASE("a stop while the target is traced ends the run at once with nothing written") {
  // A traced one-stage run of a target of 10^10 rays: the first Ctrl-C went unheard through the
  // target's trace (helper-72: still tracing 30 s later, nothing said; a second one was needed).
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"algorithm": "paper", "two_stage": false})");
  std::string text = slurp(problem);
  text.replace(text.find(R"("rays": 20000)"), 13, R"("rays": 10000000000)");
  std::ofstream(problem) << text;
  const auto start = std::chrono::steady_clock::now();
  const std::string command = "timeout -k 30 --preserve-status -s INT 2 " + quoted(reflectorBinary()) + " design " +
                              quoted(problem) + " --method trace --quiet --out " + quoted(dir / "out") + " > " +
                              quoted(dir / "said.txt") + " 2>&1";
  const int status = std::system(command.c_str());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string said = slurp(dir / "said.txt");
  INFO(said);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  CHECK(seconds < 15.0);  // (the trace stops within a wave of paths of the signal)
  CHECK(said.find("stopped while tracing the target") != std::string::npos);
  CHECK(said.find("nothing written") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "out"));  // (the directory it made is removed again)
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --two-stage traces from the fast stage's design and reports both") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 6000, "max_rays": 2000000, "rays": {"start": 2000, "max": 8000}})");
  CommandResult result = runReflector("design " + quoted(problem) + " --method trace --two-stage --max-seconds 0 --threads 2 --out " +
                                      quoted(dir / "out") + " --log " + quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("fast stage ") != std::string::npos);
  CHECK(result.output.find("tracing from its design") != std::string::npos);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  REQUIRE(report.contains("fast_stage"));
  CHECK(report["fast_stage"]["evaluations"].get<int>() > 0);
  // The fast stage's passes show as they go, in the log and in progress.csv too (only its
  // summary line did: the terminal was silent for a quarter of the run).
  const auto& fastHistory = report["fast_stage"]["history"];
  REQUIRE(fastHistory.size() >= 2);
  CHECK(fastHistory.back()["pass"] == report["fast_stage"]["passes"]);
  CHECK(result.output.find("fast pass 0  2x4  exposed 4  evals 1  ") != std::string::npos);
  // The traced stage's lines measure against that stage's start, the fast design, and say so
  // (they said "rel" as report.json's relative_error, which is against the problem's start).
  CHECK(result.output.find("\npass 0  4x8  exposed 16/16  family 0  evals 1  Error_used ") != std::string::npos);
  CHECK(result.output.find("(stage rel 1.0000)") != std::string::npos);
  const std::size_t fastLine = result.output.find("fast pass 0  2x4  exposed 4  evals 1  Error_used ");
  REQUIRE(fastLine != std::string::npos);
  const std::string fastText = result.output.substr(fastLine, result.output.find('\n', fastLine) - fastLine);
  CHECK(fastText.find(" (rel 1.0000)") != std::string::npos);
  CHECK(result.output.find("fast pass " + std::to_string(report["fast_stage"]["passes"].get<int>()) + "  ") != std::string::npos);
  const std::string log = slurp(dir / "log.jsonl");
  std::size_t fastLines = 0, tracedLines = 0;
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    const auto entry = nlohmann::json::parse(line);
    CHECK((entry["stage"] == "fast" || entry["stage"] == "trace"));
    (entry["stage"] == "fast" ? fastLines : tracedLines) += 1;
  }
  CHECK(fastLines == fastHistory.size());
  CHECK(tracedLines == report["history"].size());
  const std::string csv = slurp(dir / "out" / "progress.csv");
  CHECK(csv.rfind("pass,nx,ny,exposed,error_used,bar,step_mm,smoothing_deg,family_size,evaluations,rays,seconds,event,stage\n", 0) == 0);
  CHECK(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')) == 1 + fastHistory.size() + report["history"].size());
  CHECK(csv.find(",initial,fast\n") != std::string::npos);
  CHECK(csv.find(",initial,trace\n") != std::string::npos);
  // The top-level counts are both stages' (the traced stage's last pass: its own count).
  const auto& history = report["history"];
  REQUIRE(!history.empty());
  CHECK(report["evaluations"].get<std::uint64_t>() ==
        report["fast_stage"]["evaluations"].get<std::uint64_t>() + history.back()["evaluations"].get<std::uint64_t>());
  // The evaluation budget is the run's, shared as the clock is: the fast stage a quarter, the
  // traced stage what it left (each stage had all 6000 until 2026-12-24: 12 001 in all).
  CHECK(report["fast_stage"]["evaluations"].get<std::uint64_t>() <= 1500 + 1);
  CHECK(report["evaluations"].get<std::uint64_t>() <= 6000 + 2);
  CHECK(report["budgets"]["max_evaluations"] == 6000);
  CHECK(report["design_source"].get<std::string>().size() > 0);
  CHECK(report["wall_seconds"].get<double>() > report["fast_stage"]["wall_seconds"].get<double>());
  CHECK(report["fast_stage"]["final_fast_error"].get<double>() < report["fast_stage"]["initial_fast_error"].get<double>());
  CHECK(report["method"] == "trace");
  CHECK(report["final_error"]["bar"].get<double>() > 0.0);
  CHECK(report["relative_error"].get<double>() < 1.0);

  // Resumed under the same budgets it ends at once with the same design and report: the
  // checkpoint carries the fast stage (a resume compared nothing with it and handed out the
  // traced stage's best, 3× worse on coarse paper-A, with no fast_stage in the report).
  const std::string heights = slurp(dir / "out" / "heights.csv");
  CommandResult resumed = runReflector("design " + quoted(problem) + " --method trace --two-stage --max-seconds 0 --threads 2 --resume --out " +
                                       quoted(dir / "out"));
  INFO(resumed.output);
  REQUIRE(resumed.exitCode == 0);
  auto again = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(again["final_error"] == report["final_error"]);
  CHECK(again["fast_stage"] == report["fast_stage"]);
  CHECK(again["evaluations"] == report["evaluations"]);
  CHECK(slurp(dir / "out" / "heights.csv") == heights);
  // A checkpoint of an earlier version holds no fast stage: the resume says it compares nothing.
  auto checkpoint = nlohmann::json::parse(slurp(dir / "out" / "checkpoint.json"));
  REQUIRE(checkpoint.contains("fast_stage"));
  {
    // Its fast stage's history counts no more than the stage did (a damaged one was restored as it stood).
    nlohmann::json damaged = checkpoint;
    REQUIRE(damaged["fast_stage"]["history"].size() >= 2);
    damaged["fast_stage"]["history"][1]["evaluations"] = 1000000000;
    std::ofstream(dir / "out" / "checkpoint.json") << damaged.dump(1);
    CommandResult refused = runReflector("design " + quoted(problem) + " --method trace --two-stage --max-seconds 0 --threads 2 --resume --out " +
                                         quoted(dir / "out"));
    INFO(refused.output);
    CHECK(refused.exitCode == 2);
    CHECK(refused.output.find("checkpoint.json: key 'fast_stage.history[1].evaluations': is 1000000000, more than the run's") !=
          std::string::npos);
  }
  checkpoint.erase("fast_stage");
  std::ofstream(dir / "out" / "checkpoint.json") << checkpoint.dump(1);
  CommandResult old = runReflector("design " + quoted(problem) + " --method trace --two-stage --max-seconds 0 --threads 2 --resume --out " +
                                   quoted(dir / "out"));
  INFO(old.output);
  CHECK(old.exitCode == 0);
  CHECK(old.output.find("holds no fast stage (written before checkpoints carried it, 2026-12-24, or by a run that was not "
                        "two-stage)") != std::string::npos);
  // A traced stage's checkpoint is not continued by a run with correction rounds (it searched on
  // with the whole budget and called that the rounds).
  CommandResult rounds = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 2 --threads 2 --resume --out " +
                                      quoted(dir / "out"));
  CHECK(rounds.exitCode == 2);
  CHECK(rounds.output.find("checkpoint.json: key 'stage': is missing") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a two-stage run stopped in its fast stage or its correction rounds resumes there and ends where the uninterrupted run ends") {
  // (Neither stage was checkpointed: a stop in the fast stage left the traced stage's checkpoint,
  // which a resume continued from the cut fast design, and a run with rounds could not resume.)
  auto dir = freshTempDir("design-stages");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "conic_start": false, "max_evaluations": 60000, "tolerance_relative": 0,
    "rays": {"start": 2000, "max": 8000}})", 8, 16);
  const std::string run = quoted(reflectorBinary()) + " design " + quoted(problem) + " --method trace --trace-corrections 4 --threads 2 --quiet --out ";
  REQUIRE(runReflector("design " + quoted(problem) + " --method trace --trace-corrections 4 --threads 2 --quiet --out " +
                       quoted(dir / "whole")).exitCode == 0);
  const auto whole = nlohmann::json::parse(slurp(dir / "whole" / "report.json"));
  REQUIRE(whole["fast_stage"]["corrections"].size() == 4);
  auto tracedAfter = [](const nlohmann::json& report) {
    std::vector<double> errors;
    for (const auto& round : report["fast_stage"]["corrections"]) errors.push_back(round["traced_after"].get<double>());
    return errors;
  };
  // Stopped once the checkpoint shows the stage (in the fast stage: after a pass; in the rounds:
  // after the start's trace or a round), whatever the machine's speed.
  for (const char* stage : {"fast", "corrections"}) {
    CAPTURE(stage);
    const auto out = dir / stage;
    const std::string checkpoint = quoted(out / "checkpoint.json");
    const std::string logged = " --log " + quoted(dir / (std::string(stage) + ".jsonl"));
    std::ofstream(dir / "stop.sh") << run << quoted(out) << logged << " > /dev/null 2>&1 &\npid=$!\n"
                                   << "for i in $(seq 1 3000); do grep -q '\"stage\": \"" << stage << "\"' " << checkpoint
                                   << " 2>/dev/null && break; sleep 0.01; done\nkill -INT $pid\nwait $pid\n";
    const int status = std::system(("bash " + quoted(dir / "stop.sh")).c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 130);
    const auto cut = nlohmann::json::parse(slurp(out / "report.json"));
    CHECK(cut["finish_reason"].get<std::string>().rfind("stopped", 0) == 0);
    // (In the fast stage it said "time budget spent" when the traced stage, on its moment of
    // clock, saw the clock before the stop.)
    const std::string savedText = slurp(out / "checkpoint.json");
    const auto saved = nlohmann::json::parse(savedText);
    REQUIRE(saved["stage"] == stage);  // the stop came in that stage
    CHECK(saved["trace_corrections"] == 4);
    if (saved["stage"] == "corrections") {
      // The round the stop cut is not counted (a stop in the last one said "4 correction rounds done").
      CHECK(cut["finish_reason"] == "stopped after " + std::to_string(saved["corrections"]["done"].get<int>()) + " of 4 correction rounds");
      const std::size_t reported = cut["fast_stage"].contains("corrections") ? cut["fast_stage"]["corrections"].size() : 0;
      CHECK(reported == saved["corrections"]["done"].get<std::size_t>());
    }
    // A stage checkpoint is the tracer's two-stage run's, with its own rounds.
    CommandResult fast = runReflector("design " + quoted(problem) + " --method fast --threads 2 --quiet --resume --out " + quoted(out));
    CHECK(fast.exitCode == 2);
    CHECK(fast.output.find("checkpoint.json: key 'stage': was written in a two-stage traced run's") != std::string::npos);
    CommandResult fewer = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 2 --threads 2 --quiet --resume --out " + quoted(out));
    CHECK(fewer.exitCode == 2);
    CHECK(fewer.output.find("key 'trace_corrections': is 4 in the run this checkpoint continues, 2 here") != std::string::npos);
    // A damaged one is refused naming the key from the file's top.
    nlohmann::json damaged = saved;
    if (saved["stage"] == "fast") {
      damaged["fast_designer"]["method"] = "trace";
    } else {
      damaged["corrections"]["rays"] = -5;
    }
    std::ofstream(out / "checkpoint.json") << damaged.dump(1);
    CommandResult bad = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 4 --threads 2 --quiet --resume --out " + quoted(out));
    CHECK(bad.exitCode == 2);
    CHECK(bad.output.find(saved["stage"] == "fast" ? "key 'fast_designer.method'" : "key 'corrections.rays': must be in [0, 9007199254740992]") !=
          std::string::npos);
    std::ofstream(out / "checkpoint.json") << savedText;
    CommandResult resumed = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 4 --threads 2 --resume --out " +
                                         quoted(out) + logged);
    INFO(resumed.output);
    REQUIRE(resumed.exitCode == 0);
    CHECK(resumed.output.find("fast stage small, resumed") != std::string::npos);
    const auto again = nlohmann::json::parse(slurp(out / "report.json"));
    CHECK(again["finish_reason"] == whole["finish_reason"]);
    CHECK(again["evaluations"] == whole["evaluations"]);
    CHECK(again["fast_stage"]["evaluations"] == whole["fast_stage"]["evaluations"]);
    CHECK(again["fast_stage"]["passes"] == whole["fast_stage"]["passes"]);
    CHECK(again["fast_stage"]["correction_rays"] == whole["fast_stage"]["correction_rays"]);
    CHECK(tracedAfter(again) == tracedAfter(whole));
    CHECK(again["final_error"]["error_used"].get<double>() == whole["final_error"]["error_used"].get<double>());
    CHECK(slurp(out / "heights.csv") == slurp(dir / "whole" / "heights.csv"));
    // The log holds each of the fast stage's passes once (the resumed run adds what follows its
    // checkpoint), the stopped run's traced measurement besides the resumed one's.
    const std::string log = slurp(dir / (std::string(stage) + ".jsonl"));
    std::size_t fastLines = 0;
    std::istringstream lines(log);
    for (std::string line; std::getline(lines, line);) fastLines += nlohmann::json::parse(line)["stage"] == "fast";
    CHECK(fastLines == again["fast_stage"]["history"].size());
    // (the same passes; their seconds differ)
    auto passes = [](const nlohmann::json& report) {
      std::vector<std::string> entries;
      for (auto entry : report["fast_stage"]["history"]) {
        entry.erase("seconds");
        entries.push_back(entry.dump());
      }
      return entries;
    };
    const std::vector<std::string> wholePasses = passes(whole), againPasses = passes(again);
    CHECK(againPasses.size() == wholePasses.size());
    CHECK((againPasses == wholePasses));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("correction rounds are not run on what the budget leaves when that does not cover a pass a round") {
  // 10 evaluations: the fast stage has 7 (1 − 2/8 of them), the rounds 3 between two: none runs
  // (each traced its start and its design for 1 evaluation of search; one "gained" 573.1 → 570.1
  // on the noise alone). 40: the rounds 10, 5 each, under the 18 a pass on the 4 x 8 level's 16
  // parameters needs (its start, its Status ranking, one more): none runs either (each ran no
  // pass and paid its traces).
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "rays": {"start": 2000, "max": 8000}})");
  for (const int budget : {10, 40}) {
    CAPTURE(budget);
    const std::filesystem::path out = dir / ("out" + std::to_string(budget));
    CommandResult result = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 2 --max-evaluations " +
                                        std::to_string(budget) + " --threads 1 --out " + quoted(out));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    auto report = nlohmann::json::parse(slurp(out / "report.json"));
    CHECK(report["finish_reason"] == "evaluation budget spent after 0 of 2 correction rounds");
    // (It said "no correction round traced better" of rounds that never ran.)
    CHECK(result.output.find("correction round traced better") == std::string::npos);
    if (report["design_source"] == "the fast stage's design") {
      CHECK(result.output.find("kept       the fast stage's design: no correction round ran") != std::string::npos);
    }
    CHECK(report["fast_stage"]["evaluations"].get<std::uint64_t>() <= static_cast<std::uint64_t>(budget) * 3 / 4 + 1);
    CHECK(report["evaluations"].get<std::uint64_t>() <= static_cast<std::uint64_t>(budget) + 1);
    // (No round ran: the fast stage's design, or the problem's start shape when it measures
    // better; it said "the correction rounds' best".)
    CHECK((report["design_source"] == "the fast stage's design" || report["design_source"] == "the start"));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("design under the fast method notes that the problem's two-stage keys act with the tracer only") {
  auto dir = freshTempDir("design");
  for (const char* block : {R"({"algorithm": "continuation", "two_stage": true, "max_evaluations": 200})",
                            R"({"algorithm": "continuation", "trace_corrections": 2, "max_evaluations": 200})"}) {
    CAPTURE(block);
    auto problem = writeProblem(dir, block);
    CommandResult result = runReflector("design " + quoted(problem) + " --method fast --threads 1 --out " + quoted(dir / "out"));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    // (Ignored unsaid until 2026-12-24, where --two-stage and --trace-corrections are refused.)
    const std::string key = std::string(block).find("trace_corrections") != std::string::npos ? "trace_corrections" : "two_stage";
    CHECK(result.output.find("note: " + problem.string() + ": key 'optimizer." + key +
                             "' acts with the tracer only: this fast run has one stage") != std::string::npos);
    CHECK(nlohmann::json::parse(slurp(dir / "out" / "report.json")).count("fast_stage") == 0);
    // … and it resumes as any fast run (a resume was refused as if it had correction rounds).
    CommandResult resumed = runReflector("design " + quoted(problem) + " --method fast --threads 1 --resume --out " + quoted(dir / "out"));
    INFO(resumed.output);
    CHECK(resumed.exitCode == 0);
  }
  // Continuation's own default (two stages when traced) is no key of the problem's: no note.
  auto plain = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 200})");
  CommandResult quiet = runReflector("design " + quoted(plain) + " --method fast --threads 1 --out " + quoted(dir / "out"));
  CHECK(quiet.exitCode == 0);
  CHECK(quiet.output.find("acts with the tracer only") == std::string::npos);
  // Continuation's keys under the paper's search: one note (ignored unsaid until 2026-12-25), not under --quiet.
  auto paper = writeProblem(dir, R"({"algorithm": "paper", "hop_mm": 3, "max_evaluations": 50})");
  for (const bool quietRun : {false, true}) {
    CommandResult noted = runReflector("design " + quoted(paper) + " --method fast --threads 1" + (quietRun ? " --quiet" : "") +
                                       " --out " + quoted(dir / (quietRun ? "paper-quiet" : "paper")));
    INFO(noted.output);
    CHECK(noted.exitCode == 0);
    CHECK((noted.output.find("note: " + paper.string() + ": key 'optimizer.hop_mm' acts in continuation's fast search only") !=
           std::string::npos) == !quietRun);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("a Ctrl-C while the correction rounds trace the target ends the run at once, its checkpoint kept") {
  // (The rounds' trace did not hear it: 40 M rays ran to their end, 5.7 s; helper-80.) A target of
  // 400 M rays, a minute or more, stopped once the rounds say they trace it.
  auto dir = freshTempDir("design-rounds-stop");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 3000, "rays": {"start": 2000, "max": 100000}})");
  {
    const std::string text = slurp(problem);
    const std::string rays = "\"rays\": 20000";
    REQUIRE(text.find(rays) != std::string::npos);
    std::ofstream(problem) << std::string(text).replace(text.find(rays), rays.size(), "\"rays\": 400000000");
  }
  const auto out = dir / "out";
  const auto printed = dir / "printed.txt";
  std::ofstream(dir / "stop.sh") << quoted(reflectorBinary()) << " design " << quoted(problem)
                                 << " --method trace --trace-corrections 2 --threads 2 --out " << quoted(out) << " > "
                                 << quoted(printed) << " 2>&1 &\npid=$!\n"
                                 << "for i in $(seq 1 3000); do grep -q 'correction rounds: tracing the target' " << quoted(printed)
                                 << " 2>/dev/null && break; sleep 0.01; done\nkill -INT $pid\nstart=$(date +%s)\nwait $pid\nstatus=$?\n"
                                 << "echo \"seconds $(( $(date +%s) - start ))\" >> " << quoted(printed) << "\nexit $status\n";
  const int status = std::system(("bash " + quoted(dir / "stop.sh")).c_str());
  const std::string said = slurp(printed);
  INFO(said);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  CHECK(said.find("reflector: stopped while the correction rounds traced the target (") != std::string::npos);
  CHECK(said.find("): nothing written; the checkpoint stays, --resume goes on from it") != std::string::npos);
  const std::size_t at = said.rfind("seconds ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stoi(said.substr(at + 8)) <= 10);  // (the whole trace: a minute or more)
  CHECK_FALSE(std::filesystem::exists(out / "report.json"));
  CHECK(nlohmann::json::parse(slurp(out / "checkpoint.json"))["stage"] == "fast");
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --trace-corrections runs its rounds after the fast stage and reports each") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 3000, "rays": {"start": 2000, "max": 100000}})");
  // An earlier run's checkpoint there is removed: such a run leaves none (it left its traced
  // stage's, whose finish reason disagreed with the report's).
  std::filesystem::create_directories(dir / "out");
  std::ofstream(dir / "out" / "checkpoint.json") << "{}";
  CommandResult result = runReflector("design " + quoted(problem) + " --method trace --trace-corrections 2 --max-seconds 0 --threads 2 --out " +
                                      quoted(dir / "out") + " --log " + quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("correction 1/2: traced ") != std::string::npos);
  CHECK(result.output.find("correction 2/2: traced ") != std::string::npos);
  CHECK(result.output.find("2 correction rounds: traced ") != std::string::npos);
  // The summary names the rounds' design, not the fast stage's (which it said the traced stage
  // "did not move from").
  CHECK(result.output.find("the traced stage did not move from it") == std::string::npos);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const auto& stage = report["fast_stage"];
  REQUIRE(stage["corrections"].size() == 2);
  std::uint64_t roundEvaluations = 0;
  for (const auto& round : stage["corrections"]) {
    CHECK(round["traced_after"].get<double>() > 0.0);
    CHECK(round["bar_after"].get<double>() > 0.0);
    roundEvaluations += round["evaluations"].get<std::uint64_t>();
  }
  CHECK(roundEvaluations > 0);
  // The log has a line per round, as the report's (it had the passes only), between the stages' lines.
  std::vector<nlohmann::json> logged;
  std::istringstream lines(slurp(dir / "log.jsonl"));
  for (std::string line; std::getline(lines, line);) logged.push_back(nlohmann::json::parse(line));
  std::vector<std::string> stages;
  int round = 0;
  for (nlohmann::json entry : logged) {
    if (stages.empty() || stages.back() != entry["stage"]) stages.push_back(entry["stage"]);
    if (entry["stage"] != "correction") continue;
    ++round;
    CHECK(entry["round"] == round);
    CHECK(entry["rounds"] == 2);
    entry.erase("stage");
    entry.erase("round");
    entry.erase("rounds");
    REQUIRE(round <= 2);
    CHECK(entry == stage["corrections"][static_cast<std::size_t>(round - 1)]);
  }
  CHECK(round == 2);
  CHECK(stages == std::vector<std::string>{"fast", "correction", "trace"});
  // The kept line names the design the rounds handed on (it said "the correction rounds' best"
  // when none was kept, under a design line naming the fast stage's design).
  for (const auto& corrected : stage["corrections"]) {
    // Kept within the bars: kept by less than the two traces' bars in quadrature.
    const double gain = corrected["traced_before"].get<double>() - corrected["traced_after"].get<double>();
    const double bars = std::hypot(corrected["bar_before"].get<double>(), corrected["bar_after"].get<double>());
    CHECK(corrected["kept_within_bars"].get<bool>() == (corrected["kept"].get<bool>() && gain < bars));
  }
  const bool anyKept = stage["corrections"][0]["kept"].get<bool>() || stage["corrections"][1]["kept"].get<bool>();
  CHECK((result.output.find("kept       the fast stage's design: no correction round traced better") != std::string::npos) == !anyKept);
  CHECK((result.output.find("kept       the correction rounds' best") != std::string::npos) == anyKept);
  CHECK(stage["correction_rays"].get<std::uint64_t>() == 3 * 100000);
  // Both stages and the rounds are counted; the traced stage only measures its start.
  CHECK(report["evaluations"].get<std::uint64_t>() ==
        stage["evaluations"].get<std::uint64_t>() + roundEvaluations + report["history"].back()["evaluations"].get<std::uint64_t>());
  CHECK(report["rays_traced"].get<std::uint64_t>() >= 3 * 100000);
  // The rounds share what the fast stage (three quarters here) left of the run's 3000.
  CHECK(stage["evaluations"].get<std::uint64_t>() <= 2250 + 1);
  CHECK(report["evaluations"].get<std::uint64_t>() <= 3000 + 3);
  // … and rays_traced_all has the target's trace and the two final measurements on top.
  CHECK(report["rays_traced_all"].get<std::uint64_t>() >= report["rays_traced"].get<std::uint64_t>() + 2 * report["final_rays"].get<std::uint64_t>());
  // The target (20 000 rays) is traced once, by the rounds: the traced stage measures against it
  // (it traced it again, and a stop during that second trace wrote nothing; helper-78).
  CHECK(report["rays_traced_all"].get<std::uint64_t>() - report["rays_traced"].get<std::uint64_t>() -
            2 * report["final_rays"].get<std::uint64_t>() - stage["correction_rays"].get<std::uint64_t>() ==
        20000);
  CHECK(report["passes"].get<int>() == 0);
  // The design: the best of the rounds, the traced stage's start, the fast design.
  CHECK(report["final_error"]["error_used"].get<double>() <
        stage["corrections"][0]["traced_before"].get<double>() + 3 * stage["corrections"][0]["bar_before"].get<double>());
  CHECK(report["finish_reason"] == "2 correction rounds done");
  // The terminal says what the report says (it printed the traced stage's own reason and count).
  CHECK(result.output.find("finished   2 correction rounds done: 0 passes, " +
                           std::to_string(report["evaluations"].get<std::uint64_t>()) + " evaluations") != std::string::npos);
  CHECK(report["budgets"]["max_seconds"].is_null());  // as given, not what the traced stage was left
  // The run's checkpoint is the rounds' last (there was none: such a run could not be resumed).
  auto checkpoint = nlohmann::json::parse(slurp(dir / "out" / "checkpoint.json"));
  CHECK(checkpoint["stage"] == "corrections");
  CHECK(checkpoint["corrections"]["done"] == 2);
  std::filesystem::remove_all(dir);
}

TEST_CASE("--max-evaluations takes what optimizer.max_evaluations takes, its largest being unlimited") {
  // (It stopped at 1e18, below the file's 2^63 - 1.)
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 200})");
  CommandResult top = runReflector("design " + quoted(problem) + " --quiet --threads 1 --max-seconds 0.5 --max-evaluations 9223372036854775807 --out " +
                                   quoted(dir / "top"));
  INFO(top.output);
  REQUIRE(top.exitCode == 0);
  CHECK(nlohmann::json::parse(slurp(dir / "top" / "report.json"))["budgets"]["max_evaluations"].is_null());
  CommandResult over = runReflector("design " + quoted(problem) + " --quiet --max-evaluations 9223372036854775808 --out " + quoted(dir / "over"));
  CHECK(over.exitCode == 2);
  CHECK(over.output.find("--max-evaluations: must be a whole number in [1, 9223372036854775807]") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design --help has an example") {
  CommandResult result = runReflector("design --help");
  CHECK(result.exitCode == 0);
  CHECK(result.output.find("Example") != std::string::npos);
  CHECK(result.output.find("--resume") != std::string::npos);
}

TEST_CASE("design refuses a bad optimizer block or option with exit 2 naming the key") {
  auto dir = freshTempDir("design");
  struct Bad {
    std::string optimizer, arguments, message;
  };
  for (const Bad& bad : {Bad{R"({"epsilon": 5})", "", "optimizer.epsilon"},
                         Bad{R"({"algorithm": "newton"})", "", "optimizer.algorithm"},
                         Bad{R"({"step_mm": -1})", "", "optimizer.step_mm"},
                         Bad{"{}", "--optimizer newton", "--optimizer"}, Bad{"{}", "--method slow", "--method"},
                         Bad{"{}", "--resume", "--resume"}, Bad{"{}", "--two-stage", "--two-stage"},
                         Bad{"{}", "--trace-corrections 2", "--trace-corrections"},
                         Bad{"{}", "--method trace --trace-corrections -1", "--trace-corrections"},
                         Bad{R"({"trace_corrections": 1.5})", "", "optimizer.trace_corrections"},
                         Bad{R"({"trace_corrections": 1})", "--method trace --resume", "no checkpoint in"},
                         // (The report used to overwrite it at the end.)
                         Bad{"{}", "--log " + quoted(dir / "out" / "report.json"), "is the design's own report.json"}}) {
    CAPTURE(bad.optimizer);
    CAPTURE(bad.arguments);
    auto problem = writeProblem(dir, bad.optimizer);
    CommandResult result = runReflector("design " + quoted(problem) + " " + bad.arguments + " --out " + quoted(dir / "out"));
    INFO(result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(bad.message) != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("demo runs the embedded paper-A (coarse) problem and says where the results are") {
  auto dir = freshTempDir("demo");
  CommandResult result = runReflector("demo --method fast --max-seconds 2 --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  // The embedded problem is the bundled file, byte for byte.
  CHECK(slurp(dir / "out" / "paper-A-coarse.json") == slurp(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json"));
  CHECK(result.output.find("results    in") != std::string::npos);
  for (const char* name : {"reflector.obj", "heights.csv", "result.ies", "result.ldt", "result.cgamma", "progress.csv"}) {
    CHECK(std::filesystem::exists(dir / "out" / name));
  }
  nlohmann::json report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(report.at("final_error").at("error_used").get<double>() <= report.at("initial_error").at("error_used").get<double>());
  // Two seconds (more under the sanitizers) are spent in the conic start: its best so far is the
  // design (what it reaches unhurried is measured in the README and tested in optimize/).
  CHECK(report.at("history").at(0).at("event") == "initial");
  const std::string reason = report.at("finish_reason");
  CHECK((reason.rfind("time budget spent", 0) == 0 || reason == "tolerance reached"));
  // The design a cut conic start hands out is in no history entry: the report says where it is from.
  const std::string source = report.at("design_source");
  if (reason.rfind("time budget spent (in the conic start: its best so far is the design", 0) == 0) {
    CHECK(source == "the conic start the clock cut");
  } else {
    CHECK((source == "the best entry of the history" || source == "a pass the clock cut" || source == "the start"));
  }
  CHECK(result.output.find(", " + source + "\n") != std::string::npos);
  // A bad option: exit 2 and nothing written.
  CommandResult bad = runReflector("demo --method bogus --out " + quoted(dir / "bad"));
  CHECK(bad.exitCode == 2);
  CHECK(bad.output.find("--method") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "bad"));
  // An output's place taken by a directory: refused before the problem is written, so nothing
  // is left behind (the problem file was).
  std::filesystem::create_directories(dir / "blocked" / "result.ies");
  CommandResult blocked = runReflector("demo --method fast --max-seconds 2 --out " + quoted(dir / "blocked"));
  CHECK(blocked.exitCode == 2);
  CHECK(blocked.output.find("demo: key '--out': '" + (dir / "blocked" / "result.ies").string() + "' is in the way") !=
        std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "blocked" / "paper-A-coarse.json"));
  // A problem file there that is not the embedded one is kept beside it, and said (it was
  // replaced without a word; helper-72); the embedded one again says nothing.
  std::ofstream(dir / "out" / "paper-A-coarse.json") << "{\"edited\": true}";
  CommandResult again = runReflector("demo --method fast --max-seconds 1 --quiet --out " + quoted(dir / "out"));
  INFO(again.output);
  CHECK(again.exitCode == 0);
  CHECK(slurp(dir / "out" / "paper-A-coarse.json.previous") == "{\"edited\": true}");
  CHECK(again.output.find("differed from the embedded problem: replaced by it, the earlier text kept as") != std::string::npos);
  // Again: the first one stays, the second goes beside it; an empty file is kept too.
  std::ofstream(dir / "out" / "paper-A-coarse.json") << "";
  CommandResult third = runReflector("demo --method fast --max-seconds 1 --quiet --out " + quoted(dir / "out"));
  CHECK(third.exitCode == 0);
  CHECK(slurp(dir / "out" / "paper-A-coarse.json.previous") == "{\"edited\": true}");
  CHECK(slurp(dir / "out" / "paper-A-coarse.json.previous.2").empty());
  CHECK(third.output.find("kept as " + (dir / "out" / "paper-A-coarse.json.previous.2").string()) != std::string::npos);
  std::filesystem::remove(dir / "out" / "paper-A-coarse.json.previous");
  std::filesystem::remove(dir / "out" / "paper-A-coarse.json.previous.2");
  CommandResult same = runReflector("demo --method fast --max-seconds 1 --quiet --out " + quoted(dir / "out"));
  CHECK(same.exitCode == 0);
  CHECK(same.output.find("differed") == std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "paper-A-coarse.json.previous"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a traced design's reflector.obj, re-simulated with a fresh seed, measures what report.json says") {
  auto dir = freshTempDir("design");
  auto problem = writeProblem(dir, R"({"max_evaluations": 150, "family_budget": 20, "rays": {"start": 4000, "max": 64000}})");
  CommandResult result = runReflector("design " + quoted(problem) + " --method trace --quiet --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const double final = report["final_error"]["error_used"].get<double>(), bar = report["final_error"]["bar"].get<double>();
  CHECK(bar > 0.0);
  CommandResult check = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "out" / "reflector.obj") +
                                     " --method trace --rays 64000 --seed 4242 --out " + quoted(dir / "check.cgamma"));
  INFO(check.output);
  REQUIRE(check.exitCode == 0);
  // "Error_2    X +- Y cd sr^0.5, ..."
  const std::size_t at = check.output.find("Error_2");
  REQUIRE(at != std::string::npos);
  std::istringstream line(check.output.substr(at + 7));
  double error = 0, freshBar = 0;
  std::string plusMinus;
  line >> error >> plusMinus >> freshBar;
  REQUIRE(plusMinus == "+-");
  // The mesh written (OBJ, 6 significant digits) is the design measured: the same error within the two bars.
  CHECK(std::abs(error - final) <= 4.0 * std::hypot(bar, freshBar) + 1e-3 * final);
  CHECK(error < report["initial_error"]["error_used"].get<double>());
  std::filesystem::remove_all(dir);
}

TEST_CASE("design refuses a border that a lattice it would double to cannot resolve, before the target's trace") {
  // A comb of 30 teeth 0.002 mm apart: 4 x 4 up to 32 x 32 tessellate, 64 x 64 does not, 128 x
  // 128 (the finest, the target's) does. The run reached 64 x 64 only after the target and the
  // coarser levels' passes, to end with "internal error" (exit 1).
  auto dir = freshTempDir("design-comb");
  std::string points;
  for (int k = 0; k < 30; ++k) {
    char pair[96];
    std::snprintf(pair, sizeof pair, "[%.3f, 0], [%.3f, 100], ", 0.002 * k, 0.002 * k + 100.0);
    points += pair;
  }
  points += "[100.06, -10], [-10, -10]";
  std::ofstream(dir / "comb.json") << R"({"name": "comb", "border": {"type": "polygon", "points_mm": [)" + points +
                                          R"(]}, "case_height_mm": 60, "grid": {"nx": 4, "ny": 4, "max_nx": 128, "max_ny": 128},
    "lamp": {"position_mm": [50, 0, 10]}, "target": {"shape": {"shape": "plane", "height_mm": 20}},
    "simulation": {"method": "fast"}})";
  CommandResult result = runReflector("design " + quoted(dir / "comb.json") + " --out " + quoted(dir / "out") + " --quiet");
  INFO(result.output);
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("comb.json: key 'border.points_mm': the 64 x 64 lattice cannot be tessellated near (") !=
        std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a start that meets the target exactly has no relative error: null, not 0") {
  // A mirror of reflectance 0 under the fast method: start and target send the bare lamp's light
  // alike, Error_used 0 at the start; 0 / 0 was reported as relative 0, a perfect score.
  auto dir = freshTempDir("design-zero-start");
  std::string text = slurp(writeProblem(dir, R"({"max_evaluations": 50})"));
  const std::string material = R"("reflectance": 0.9)";
  REQUIRE(text.find(material) != std::string::npos);
  text.replace(text.find(material), material.size(), R"("reflectance": 0)");
  std::ofstream(dir / "dark.json") << text;
  CommandResult result = runReflector("design " + quoted(dir / "dark.json") + " --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("(no relative error: the start's is 0, it meets the target)") != std::string::npos);
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(report["initial_error"]["error_used"].get<double>() == 0.0);
  CHECK(report["relative_error"].is_null());
  std::filesystem::remove_all(dir);
}

TEST_CASE("a traced target refused after the fast stage leaves nothing: its checkpoint goes too") {
  // A target grid of 0.015 deg about the nadir: the fast stage's exact direct light lights it,
  // 20 000 traced paths do not; the run is refused then, and left the fast stage's checkpoint.
  auto dir = freshTempDir("design-zero-traced-target");
  std::string text =
      slurp(writeProblem(dir, R"({"algorithm": "continuation", "two_stage": true, "max_evaluations": 200})"));
  for (const auto& [from, to] : {std::pair<std::string, std::string>{R"("method": "fast")", R"("method": "trace")"},
                                 {R"("target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90})",
                                  R"("target_grid": {"c_count": 4, "gamma_count": 2, "gamma_max_deg": 0.01})"}}) {
    REQUIRE(text.find(from) != std::string::npos);
    text.replace(text.find(from), from.size(), to);
  }
  std::ofstream(dir / "cap.json") << text;
  CommandResult result = runReflector("design " + quoted(dir / "cap.json") + " --out " + quoted(dir / "out") + " --quiet");
  INFO(result.output);
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("key 'target.shape': its far field is zero everywhere on the target grid") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "out"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("design refuses an output place taken by a directory before it runs, writing nothing") {
  // (It used to run the whole optimization, then fail at reflector.ply with reflector.obj and the
  // checkpoint written.)
  auto dir = freshTempDir("design-in-the-way");
  const auto problem = writeProblem(dir, R"({"max_evaluations": 300})");
  std::filesystem::create_directories(dir / "out" / "reflector.ply");
  CommandResult result = runReflector("design " + quoted(problem) + " --out " + quoted(dir / "out") + " --quiet");
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("reflector.ply' is in the way") != std::string::npos);
  std::size_t entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "out")) {
    CHECK(entry.path().filename() == "reflector.ply");
    ++entries;
  }
  CHECK(entries == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a problem that names no optimizer runs continuation, which reaches a plane target the paper's search stalls on") {
  // 3 × 3 on a 50 mm circle, 9 free heights: a plane at 10 mm towards a plane at 25 mm. Every
  // single height moved alone makes things worse, so the paper's search (the default before
  // 2026-12-23) ends at 0.59 of the start; continuation's conic start finds the plane.
  auto dir = freshTempDir("design-default");
  auto write = [&](const std::string& name, const std::string& optimizer) {
    auto path = dir / name;
    std::ofstream(path) << R"({"name": "nine", "border": {"type": "circle", "radius_mm": 50, "segments": 48},
      "case_height_mm": 40, "grid": {"nx": 3, "ny": 3, "max_nx": 3, "max_ny": 3}, "symmetry": "none",
      "lamp": {"position_mm": [0, 0, 5]}, "material": {"type": "mirror", "reflectance": 0.9},
      "start": {"shape": "plane", "height_mm": 10},
      "target": {"shape": {"shape": "plane", "height_mm": 25}},
      "simulation": {"method": "fast"})" + optimizer + "}";
    return path;
  };
  CommandResult plain = runReflector("design " + quoted(write("default.json", "")) + " --quiet --threads 2 --max-seconds 60 --out " +
                                     quoted(dir / "default"));
  INFO(plain.output);
  REQUIRE(plain.exitCode == 0);
  auto report = nlohmann::json::parse(slurp(dir / "default" / "report.json"));
  CHECK(report["algorithm"].get<std::string>() == "continuation");
  CHECK(report["relative_error"].get<double>() < 0.01);
  CommandResult paper = runReflector("design " + quoted(write("paper.json", R"(, "optimizer": {"algorithm": "paper"})")) +
                                     " --quiet --threads 2 --max-seconds 60 --out " + quoted(dir / "paper"));
  REQUIRE(paper.exitCode == 0);
  auto paperReport = nlohmann::json::parse(slurp(dir / "paper" / "report.json"));
  CHECK(paperReport["algorithm"].get<std::string>() == "paper");
  CHECK(paperReport["relative_error"].get<double>() > 0.3);
  std::filesystem::remove_all(dir);
}

TEST_CASE("--log has every history entry, a conic start's initial one too, and a bad --log is refused before any work") {
  auto dir = freshTempDir("design-log");
  // Continuation with the fast method: the conic start adds the initial entry and its own at once
  // (the log kept only the last).
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 3000})");
  CommandResult result = runReflector("design " + quoted(problem) + " --quiet --threads 2 --out " + quoted(dir / "out") +
                                      " --log " + quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const std::string log = slurp(dir / "log.jsonl");
  REQUIRE(report["history"].size() >= 2);
  CHECK(report["history"][0]["event"] == "initial");
  CHECK(static_cast<std::size_t>(std::count(log.begin(), log.end(), '\n')) == report["history"].size());
  CHECK(log.find("\"initial\"") != std::string::npos);
  // The terminal shows both too (it printed the newest only).
  CommandResult loud = runReflector("design " + quoted(problem) + " --threads 2 --out " + quoted(dir / "loud"));
  INFO(loud.output);
  REQUIRE(loud.exitCode == 0);
  const std::size_t initialLine = loud.output.find("pass 0  2x4  exposed 4  evals 1  Error_used ");
  CHECK(initialLine != std::string::npos);
  CHECK(loud.output.find("[initial]", initialLine) != std::string::npos);
  CHECK(loud.output.find("[conic start]") != std::string::npos);
  // A traced two-stage run with a log it cannot write: refused at once, before its fast stage.
  auto traced = writeProblem(dir, R"({"algorithm": "continuation", "two_stage": true, "max_seconds": 60})");
  CommandResult bad = runReflector("design " + quoted(traced) + " --method trace --threads 2 --out " + quoted(dir / "bad") +
                                   " --log " + quoted(dir / "no-such-dir" / "log.jsonl"));
  CHECK(bad.exitCode == 2);
  CHECK(bad.output.find("key '--log'") != std::string::npos);
  // ... and says why (it said only "cannot write 'x'"; helper-72): a missing directory, a directory.
  CHECK(bad.output.find("does not exist") != std::string::npos);
  CHECK(bad.output.find("fast stage") == std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "bad" / "report.json"));
  std::filesystem::create_directories(dir / "a-directory");
  CommandResult directory = runReflector("design " + quoted(traced) + " --method trace --threads 2 --out " + quoted(dir / "bad") +
                                         " --log " + quoted(dir / "a-directory"));
  CHECK(directory.exitCode == 2);
  CHECK(directory.output.find("key '--log': " + (dir / "a-directory").string() + ": cannot write: is a directory") !=
        std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a family too large to count is null in report.json and the log, empty in progress.csv") {
  // 8 × 8 without symmetry: 64 exposed vertices, Π (2 k_max + 1) beyond 2^64 − 1 (it was written
  // as 18446744073709551615, a sentinel that read as a count).
  auto dir = freshTempDir("design-family");
  auto path = dir / "wide.json";
  std::ofstream(path) << R"({"name": "wide", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 8, "ny": 8, "max_nx": 8, "max_ny": 8}, "symmetry": "none",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30}, "target": {"shape": {"shape": "plane", "height_mm": 40}},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90}, "simulation": {"method": "fast"},
    "optimizer": {"algorithm": "paper", "max_evaluations": 600}})";
  CommandResult result = runReflector("design " + quoted(path) + " --threads 2 --out " + quoted(dir / "out") + " --log " +
                                      quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("family > 1.8e19") != std::string::npos);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  REQUIRE(report["history"].size() >= 2);
  CHECK(report["history"][1]["family_size"].is_null());
  const std::string log = slurp(dir / "log.jsonl");
  CHECK(log.find("\"family_size\":null") != std::string::npos);
  CHECK(log.find("18446744073709551615") == std::string::npos);
  const std::string csv = slurp(dir / "out" / "progress.csv");
  CHECK(csv.find("18446744073709551615") == std::string::npos);
  CHECK(csv.find(",,") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a resumed run appends to its --log only what follows the checkpoint") {
  // (It wrote the restored history into the log again.)
  auto dir = freshTempDir("design-resume-log");
  auto problem = writeProblem(dir, R"({"max_evaluations": 2500, "family_budget": 81})");
  const std::string common = "design " + quoted(problem) + " --quiet --threads 2 --out " + quoted(dir / "out") + " --log " +
                             quoted(dir / "log.jsonl");
  REQUIRE(runReflector(common + " --max-seconds 0.15").exitCode == 0);  // cut by the clock
  const std::size_t before = nlohmann::json::parse(slurp(dir / "out" / "report.json"))["history"].size();
  CommandResult resumed = runReflector(common + " --max-seconds 0 --resume");
  INFO(resumed.output);
  REQUIRE(resumed.exitCode == 0);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const std::string log = slurp(dir / "log.jsonl");
  CHECK(report["history"].size() > before);
  CHECK(static_cast<std::size_t>(std::count(log.begin(), log.end(), '\n')) == report["history"].size());
  std::filesystem::remove_all(dir);
}

TEST_CASE("design says when a heights CSV start or target lies on other bounds than the border's") {
  // (mesh and simulate said so; design resampled silently.)
  auto dir = freshTempDir("design-csv-bounds");
  std::ofstream(dir / "far.csv") << "# reflector heights nx=2 ny=2 xmin=200 xmax=400 ymin=200 ymax=300\n30,30\n30,30\n";
  std::ofstream(dir / "p.json") << R"({"name": "csv", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "heights", "file": "far.csv"},
    "target": {"shape": {"shape": "heights", "file": "far.csv"}},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90}, "simulation": {"method": "fast"},
    "optimizer": {"algorithm": "paper", "max_evaluations": 20}})";
  CommandResult result = runReflector("design " + quoted(dir / "p.json") + " --quiet --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  std::size_t count = 0;
  for (std::size_t at = result.output.find("far.csv: its header's bounds x 200..400"); at != std::string::npos;
       at = result.output.find("far.csv: its header's bounds x 200..400", at + 1))
    ++count;
  CHECK(count == 2);  // the start and the target
  std::filesystem::remove_all(dir);
}

TEST_CASE("design warns, on the terminal and in report.json, of a target cut by its grid and of a design the lamp is not under") {
  // An uplight's target file on a 0–90° grid, and a start (so, with one evaluation, a design)
  // lying flat at z = 0 under a lamp at z = 10: the run reported success without a word.
  auto dir = freshTempDir("design");
  auto problem = dir / "uplight.json";
  std::ofstream(problem) << R"({"name": "uplight", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10], "flux_lm": 5000}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 0},
    "target": {"file": ")" + sharedData("photometry/ies/photon-v2_7.ies").string() + R"("},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast"}, "optimizer": {"algorithm": "paper"}})";
  CommandResult result = runReflector("design " + quoted(problem) + " --quiet --max-evaluations 1 --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("outside target_grid") != std::string::npos);
  CHECK(result.output.find("not under the design") != std::string::npos);
  auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  REQUIRE(report["warnings"].size() == 3);  // (the start's too: the lamp is not under it either)
  CHECK(report["warnings"][0].get<std::string>().find("not under the start shape") != std::string::npos);
  CHECK(report["warnings"][1].get<std::string>().find("outside target_grid") != std::string::npos);
  CHECK(report["warnings"][2].get<std::string>().find("not under the design") != std::string::npos);
  // An ordinary run has none.
  auto plain = writeProblem(dir, R"({"max_evaluations": 50})");
  REQUIRE(runReflector("design " + quoted(plain) + " --quiet --out " + quoted(dir / "plain")).exitCode == 0);
  CHECK(nlohmann::json::parse(slurp(dir / "plain" / "report.json"))["warnings"].empty());
}

TEST_CASE("report.json's final_seed and final_rays repeat a traced design's final measurement with simulate, to the bit") {
  auto dir = freshTempDir("design");
  std::string text = slurp(writeProblem(dir, R"({"max_evaluations": 20, "rays": {"max": 40000}})"));
  const std::string fast = R"("method": "fast")";
  REQUIRE(text.find(fast) != std::string::npos);
  text.replace(text.find(fast), fast.size(), R"("method": "trace")");
  const auto problem = dir / "traced.json";
  std::ofstream(problem) << text;
  const auto report = designReport(problem, dir / "out");
  REQUIRE(report["final_seed"].is_number_unsigned());
  CHECK(report["final_rays"].get<std::uint64_t>() == 40000);
  const auto withoutComments = [](const std::string& cgamma) {
    std::string kept, line;
    std::istringstream lines(cgamma);
    while (std::getline(lines, line)) {
      if (line.rfind("#", 0) != 0) kept += line + "\n";
    }
    return kept;
  };
  CommandResult again = runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "out" / "heights.csv") +
                                     " --method trace --rays 40000 --seed " + std::to_string(report["final_seed"].get<std::uint64_t>()) +
                                     " --out " + quoted(dir / "again.cgamma"));
  INFO(again.output);
  REQUIRE(again.exitCode == 0);
  CHECK(withoutComments(slurp(dir / "again.cgamma")) == withoutComments(slurp(dir / "out" / "result.cgamma")));
  // Another seed differs (the comparison can fail).
  REQUIRE(runReflector("simulate " + quoted(problem) + " --reflector " + quoted(dir / "out" / "heights.csv") +
                       " --method trace --rays 40000 --seed 5 --out " + quoted(dir / "other.cgamma")).exitCode == 0);
  CHECK(withoutComments(slurp(dir / "other.cgamma")) != withoutComments(slurp(dir / "out" / "result.cgamma")));
  // A fast design measures with no seed.
  CHECK(designReport(writeProblem(dir, R"({"max_evaluations": 20})"), dir / "fast")["final_seed"].is_null());
  // The largest optimizer seed still gives one simulate --seed takes (below 2^63).
  std::string big = slurp(problem);
  const std::string budget = R"("max_evaluations": 20)";
  REQUIRE(big.find(budget) != std::string::npos);
  big.replace(big.find(budget), budget.size(), R"("max_evaluations": 20, "seed": 9223372036854775807)");
  std::ofstream(dir / "big.json") << big;
  const auto bigReport = designReport(dir / "big.json", dir / "big");
  CHECK(bigReport["final_seed"].get<std::uint64_t>() == 1000002u);  // (2^63 - 1 + 1000003) mod 2^63
}

TEST_CASE("a fast design of a Phong material with a diffuse part says the fast method leaves it out, as simulate says it") {
  auto dir = freshTempDir("design");
  // The small problem with a Phong material: diffuse 0.05 (warned), then 0 (not warned).
  const std::string small = slurp(writeProblem(dir, R"({"max_evaluations": 20})"));
  const std::string mirror = R"("material": {"type": "mirror", "reflectance": 0.9})";
  REQUIRE(small.find(mirror) != std::string::npos);
  for (const char* diffuse : {"0.05", "0"}) {
    CAPTURE(diffuse);
    std::string text = small;
    text.replace(text.find(mirror), mirror.size(),
                 std::string(R"("material": {"type": "phong", "diffuse": )") + diffuse + R"(, "specular": 0.85, "exponent": 200})");
    const auto problem = dir / (std::string("phong-") + diffuse + ".json");
    std::ofstream(problem) << text;
    const auto out = dir / (std::string("out-") + diffuse);
    CommandResult result = runReflector("design " + quoted(problem) + " --max-evaluations 20 --out " + quoted(out));
    INFO(result.output);
    REQUIRE(result.exitCode == 0);
    const bool warned = std::string(diffuse) != "0";
    CHECK((result.output.find("warning: the fast method is perfectly specular: the Phong diffuse part is ignored") != std::string::npos) == warned);
    const auto report = nlohmann::json::parse(slurp(out / "report.json"));
    CHECK(report["warnings"].size() == (warned ? 1u : 0u));
  }
}

TEST_CASE("a rotational design writes profile.csv, which simulate reads back as the design's reflector") {
  auto dir = freshTempDir("design-profile");
  auto write = [&](const std::string& name, const std::string& symmetry) {
    auto path = dir / name;
    std::ofstream(path) << R"({"name": "spun", "border": {"type": "circle", "radius_mm": 50, "segments": 64},
      "case_height_mm": 40, "grid": {"nx": 8, "ny": 8, "max_nx": 8, "max_ny": 8}, "symmetry": ")" + symmetry + R"(",
      "lamp": {"position_mm": [0, 0, 8]}, "material": {"type": "mirror", "reflectance": 0.9},
      "start": {"shape": "sphere", "centre_mm": [0, 0, 0], "radius_mm": 45},
      "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 8], "focal_length_mm": 20}},
      "simulation": {"method": "fast"}, "optimizer": {"algorithm": "paper", "max_evaluations": 200}})";
    return path;
  };
  const auto spun = write("spun.json", "rotational");
  CommandResult design = runReflector("design " + quoted(spun) + " --threads 2 --out " + quoted(dir / "out"));
  INFO(design.output);
  REQUIRE(design.exitCode == 0);
  CHECK(design.output.find("heights.csv, profile.csv, result.cgamma") != std::string::npos);
  const std::string profile = slurp(dir / "out" / "profile.csv");
  CHECK(profile.rfind("# reflector profile axis_x=0 axis_y=0 nx=8 ny=8\n", 0) == 0);
  CHECK(profile.find("\n0,") != std::string::npos);   // the axis row
  CHECK(profile.find("\n50,0\n") != std::string::npos);  // the rim
  // Its Error_2 in quadrature: the C-averaged error and the C ripple.
  const auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  REQUIRE(report.contains("final_error2_split"));
  const double average = report["final_error2_split"]["c_average"].get<double>();
  const double ripple = report["final_error2_split"]["c_ripple"].get<double>();
  CHECK(average > 0.0);
  CHECK(ripple > 0.0);
  // (The design lies in the case: no penalty, Error_used is its Error_2.)
  CHECK(std::hypot(average, ripple) == doctest::Approx(report["final_error"]["error_used"].get<double>()).epsilon(1e-9));
  // The fast far field of the profile on its lattice is the written mesh's (a float32 OBJ: to 1e-5).
  auto error2 = [](const std::string& output) {
    const std::size_t at = output.find("Error_2    ");
    REQUIRE(at != std::string::npos);
    return std::stod(output.substr(at + 11));
  };
  CommandResult fromProfile = runReflector("simulate " + quoted(spun) + " --reflector " + quoted(dir / "out" / "profile.csv") +
                                           " --method fast --threads 2 --out " + quoted(dir / "p.cgamma"));
  INFO(fromProfile.output);
  REQUIRE(fromProfile.exitCode == 0);
  CHECK(fromProfile.output.find("a profile of") != std::string::npos);
  CHECK(fromProfile.output.find("C average ") != std::string::npos);
  CommandResult fromMesh = runReflector("simulate " + quoted(spun) + " --reflector " + quoted(dir / "out" / "reflector.obj") +
                                        " --method fast --threads 2 --out " + quoted(dir / "m.cgamma"));
  REQUIRE(fromMesh.exitCode == 0);
  CHECK(error2(fromProfile.output) == doctest::Approx(error2(fromMesh.output)).epsilon(1e-5));
  // On a finer lattice: another mesh of the same profile, closer to the turned part.
  CommandResult fine = runReflector("simulate " + quoted(spun) + " --reflector " + quoted(dir / "out" / "profile.csv") +
                                    " --lattice 32x32 --method fast --threads 2 --out " + quoted(dir / "f.cgamma"));
  INFO(fine.output);
  REQUIRE(fine.exitCode == 0);
  CHECK(fine.output.find("on a 32 x 32 lattice") != std::string::npos);
  // --lattice is for profiles only; a bad one names itself.
  for (const std::string& arguments : {" --reflector " + quoted(dir / "out" / "heights.csv") + " --lattice 32x32",
                                       " --reflector " + quoted(dir / "out" / "reflector.obj") + " --lattice 32x32",
                                       " --reflector " + quoted(dir / "out" / "profile.csv") + " --lattice 32"}) {
    CommandResult bad = runReflector("simulate " + quoted(spun) + arguments + " --method fast --out " + quoted(dir / "bad.cgamma"));
    INFO(bad.output);
    CHECK(bad.exitCode == 2);
    CHECK(bad.output.find("key '--lattice'") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "bad.cgamma"));
  }
  // A design that is not rotational into the same directory leaves no stale profile there.
  CommandResult flat = runReflector("design " + quoted(write("free.json", "none")) + " --quiet --threads 2 --out " + quoted(dir / "out"));
  INFO(flat.output);
  REQUIRE(flat.exitCode == 0);
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "profile.csv"));
  CHECK_FALSE(nlohmann::json::parse(slurp(dir / "out" / "report.json")).contains("final_error2_split"));
  CHECK(std::filesystem::exists(dir / "out" / "heights.csv"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a design into a directory another run is writing is refused at once") {
  // (Two designs into one --out both ran and mixed their checkpoints; one's results remained.)
  auto dir = freshTempDir("design-lock");
  std::filesystem::create_directory(dir / "out");
  const auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_seconds": 60})");
  const reflector::DirectoryLock held(dir / "out", "test", "--out");  // (this process, as the other run)
  const auto start = std::chrono::steady_clock::now();
  CommandResult second = runReflector("design " + quoted(problem) + " --quiet --threads 2 --out " + quoted(dir / "out"));
  INFO(second.output);
  CHECK(second.exitCode == 2);
  CHECK(second.output.find("is being written by another reflector run") != std::string::npos);
  CHECK(std::chrono::steady_clock::now() - start < std::chrono::seconds(20));
  CHECK_FALSE(std::filesystem::exists(dir / "out" / "report.json"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("--log - writes the JSON lines to stdout with --quiet, and is refused without it") {
  // (It made a file called "-" in the working directory.)
  auto dir = freshTempDir("design-log-stdout");
  const auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_evaluations": 3000})");
  CommandResult piped = runReflector("design " + quoted(problem) + " --quiet --threads 2 --log - --out " + quoted(dir / "out"));
  INFO(piped.output);
  REQUIRE(piped.exitCode == 0);
  const auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  std::istringstream lines(piped.output);
  std::string line;
  std::size_t count = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("warning: ", 0) == 0) continue;  // (stderr comes with stdout here)
    CHECK(nlohmann::json::parse(line).contains("event"));
    ++count;
  }
  CHECK(count == report["history"].size());
  CHECK_FALSE(std::filesystem::exists(std::filesystem::current_path() / "-"));
  // The report says what made it: the tool's version (as --version prints it) and the threads.
  const std::string version = runReflector("--version").output;
  CHECK(report["tool"]["version"].get<std::string>() + "\n" == version);
  CHECK(report["tool"]["threads"].get<int>() == 2);
  CHECK(report["tool"]["hardware_threads"].get<unsigned>() >= 1);
  // The cores the process may use (its CPU affinity), what --threads 0 runs on.
  CHECK(report["tool"]["threads_available"].get<int>() == reflector::defaultThreadCount());
  CommandResult loud = runReflector("design " + quoted(problem) + " --threads 2 --log - --out " + quoted(dir / "loud"));
  CHECK(loud.exitCode == 2);
  CHECK(loud.output.find("key '--log': '-' writes the JSON lines to stdout: add --quiet") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("design refuses outputs and a log that are the problem's own input files, and writes nothing") {
  // A problem file called report.json in --out became the report; a target result.ies there
  // became the design's far field; --log naming the problem file appended JSON lines to it.
  auto dir = freshTempDir("design-inputs");
  const std::string paperA = slurp(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json");
  std::ofstream(dir / "report.json") << paperA;
  CommandResult asReport = runReflector("design " + quoted(dir / "report.json") + " --method fast --max-seconds 1 --quiet --out " + quoted(dir));
  INFO(asReport.output);
  CHECK(asReport.exitCode == 2);
  CHECK(asReport.output.find("key '--out'") != std::string::npos);
  CHECK(asReport.output.find("is the problem file") != std::string::npos);
  CHECK(slurp(dir / "report.json") == paperA);
  // A target file where the design writes result.ies.
  auto problem = nlohmann::json::parse(paperA);
  problem["target"] = {{"file", "result.ies"}};
  std::filesystem::create_directory(dir / "own");
  std::ofstream(dir / "own" / "p.json") << problem.dump();
  std::filesystem::copy_file(sharedData("photometry/ies/photon-v2_1.ies"), dir / "own" / "result.ies");
  const std::string target = slurp(dir / "own" / "result.ies");
  CommandResult asTarget = runReflector("design " + quoted(dir / "own" / "p.json") + " --method fast --max-seconds 1 --quiet --out " + quoted(dir / "own"));
  INFO(asTarget.output);
  CHECK(asTarget.exitCode == 2);
  CHECK(asTarget.output.find("is the problem's target.file") != std::string::npos);
  CHECK(slurp(dir / "own" / "result.ies") == target);
  CHECK_FALSE(std::filesystem::exists(dir / "own" / "report.json"));
  // An output that is a link into a missing directory: refused before the run (written through
  // the link since outputs follow links, it failed after the run with half the outputs written).
  std::filesystem::create_directory(dir / "linked");
  std::filesystem::create_symlink(dir / "missing" / "x.ies", dir / "linked" / "result.ies");
  CommandResult dangling = runReflector("design " + quoted(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json") +
                                        " --method fast --max-seconds 1 --quiet --out " + quoted(dir / "linked"));
  INFO(dangling.output);
  CHECK(dangling.exitCode == 2);
  CHECK(dangling.output.find("key '--out'") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "linked" / "reflector.obj"));
  // The log: the problem file itself, and a link to it.
  std::ofstream(dir / "mine.json") << paperA;
  std::filesystem::create_symlink(dir / "mine.json", dir / "link.jsonl");
  for (const char* logName : {"mine.json", "link.jsonl"}) {
    CommandResult asLog = runReflector("design " + quoted(dir / "mine.json") + " --method fast --max-seconds 1 --quiet --log " +
                                       quoted(dir / logName) + " --out " + quoted(dir / "logged"));
    INFO(asLog.output);
    CHECK(asLog.exitCode == 2);
    CHECK(asLog.output.find("key '--log'") != std::string::npos);
    CHECK(slurp(dir / "mine.json") == paperA);
    CHECK_FALSE(std::filesystem::exists(dir / "logged"));
  }
}

TEST_CASE("report.json's warnings hold every warning the run printed, and a refused run leaves no empty log") {
  // The problem's own warnings (a lamp outside the border) and the start's (symmetrized) were
  // printed but not in the report.
  auto dir = freshTempDir("design-warnings");
  auto problem = dir / "p.json";
  std::ofstream(problem) << R"({"name": "warned", "border": {"type": "polygon", "points_mm": [[-100, -50], [100, -50], [100, 0], [0, 0], [0, 50], [-100, 50]]},
    "case_height_mm": 60, "grid": {"nx": 4, "ny": 4, "max_nx": 4, "max_ny": 4}, "symmetry": "none",
    "lamp": {"position_mm": [50, 30, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "plane", "height_mm": 20}},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast"}, "optimizer": {"algorithm": "paper", "max_evaluations": 5}})";
  CommandResult result = runReflector("design " + quoted(problem) + " --quiet --out " + quoted(dir / "out") + " --log " + quoted(dir / "log.jsonl"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  CHECK(result.output.find("outside the border polygon") != std::string::npos);
  const auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  bool recorded = false;
  for (const auto& warning : report["warnings"]) recorded |= warning.get<std::string>().find("outside the border polygon") != std::string::npos;
  CHECK(recorded);
  CHECK(std::filesystem::file_size(dir / "log.jsonl") > 0);  // a log written to stays
  // A log that is a dangling link is the user's: a refused run removed the link.
  std::filesystem::create_directory(dir / "logs");
  std::filesystem::create_symlink(dir / "logs" / "real.jsonl", dir / "linked.jsonl");
  CommandResult linked = runReflector("design " + quoted(problem) + " --quiet --resume --method trace --out " + quoted(dir / "out") +
                                      " --log " + quoted(dir / "linked.jsonl"));
  CHECK(linked.exitCode == 2);
  CHECK(std::filesystem::is_symlink(dir / "linked.jsonl"));
  // Refused after the log was opened (a resume with another method): no empty log is left.
  CommandResult refused = runReflector("design " + quoted(problem) + " --quiet --resume --method trace --out " + quoted(dir / "out") +
                                       " --log " + quoted(dir / "new.jsonl"));
  INFO(refused.output);
  CHECK(refused.exitCode == 2);
  CHECK_FALSE(std::filesystem::exists(dir / "new.jsonl"));
}

TEST_CASE("a traced continuation whose last schedule's passes the clock's shares cut short does not say it converged") {
  // 16 × 32 traced under 3 s: the pass's search gets a share of the clock too small for its
  // 256 parameters, gains nothing, and the run said "converged at the finest lattice" — which
  // tells the user more time would not help.
  auto dir = freshTempDir("design-cut-short");
  auto problem = writeProblem(dir, R"({"algorithm": "continuation", "max_seconds": 3})", 16, 32);
  CommandResult result = runReflector("design " + quoted(problem) + " --method trace --quiet --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const auto report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const std::string reason = report["finish_reason"].get<std::string>();
  INFO(reason);
  // (On a host slow enough for the run's own clock to end it first: "time budget spent".)
  CHECK((reason.rfind("cut short by the clock", 0) == 0 || reason.rfind("time budget spent", 0) == 0));
  CHECK(reason.find("converged") == std::string::npos);
  // Resumed under the same clock it ends as it ended (each resume of a cut-short run added a
  // pass with the time its clock had left); under a longer one it goes on.
  CommandResult same = runReflector("design " + quoted(problem) + " --method trace --quiet --resume --out " + quoted(dir / "out"));
  INFO(same.output);
  REQUIRE(same.exitCode == 0);
  const auto again = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(again["evaluations"] == report["evaluations"]);
  CHECK(again["finish_reason"] == report["finish_reason"]);
  CHECK(again["history"].size() == report["history"].size());
  CommandResult longer = runReflector("design " + quoted(problem) + " --method trace --quiet --resume --max-seconds 5 --out " +
                                      quoted(dir / "out"));
  INFO(longer.output);
  REQUIRE(longer.exitCode == 0);
  const auto more = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  CHECK(more["evaluations"].get<std::uint64_t>() > report["evaluations"].get<std::uint64_t>());
}

TEST_CASE("a stop after the search has ended is said in report.json and on the terminal, the outputs whole") {
  // Ctrl-C during the final measurement: the run wrote everything and reported its own finish
  // ("evaluation budget spent") but exited 130 with nothing saying why.
  auto dir = freshTempDir("design-late-stop");
  const auto out = dir / "out";
  // (One stage; the final measurements at 3 M rays take about a second, the search much less.)
  const std::string problem = quoted(writeProblem(dir, R"({"max_evaluations": 30, "rays": {"start": 2000, "max": 3000000}})"));
  const std::string checkpoint = quoted(out / "checkpoint.json");
  std::ofstream(dir / "stop.sh") << quoted(reflectorBinary()) << " design " << problem
                                 << " --method trace --threads 2 --out " << quoted(out)
                                 << " > " << quoted(dir / "log.txt") << " 2>&1 &\npid=$!\n"
                                 << "for i in $(seq 1 6000); do grep -q '\"finish_reason\": *\"evaluation budget spent\"' " << checkpoint
                                 << " 2>/dev/null && break; sleep 0.01; done\nkill -INT $pid\nwait $pid\n";
  const int status = std::system(("bash " + quoted(dir / "stop.sh")).c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  const auto report = nlohmann::json::parse(slurp(out / "report.json"));
  INFO(slurp(dir / "log.txt"));
  CHECK(report["finish_reason"] == "evaluation budget spent");
  CHECK(report["stopped_after_search"] == true);
  CHECK(slurp(dir / "log.txt").find("the stop came after the search had ended") != std::string::npos);
  CHECK(std::filesystem::exists(out / "reflector.obj"));
  // An ordinary run says false.
  CHECK(designReport(dir / "small.json", dir / "plain")["stopped_after_search"] == false);
}

TEST_CASE("design's report names what result.ies and result.ldt could not hold of the problem's name") {
  auto dir = freshTempDir("design-name");
  nlohmann::json problem = nlohmann::json::parse(slurp(sourceDir() / "assets" / "problems" / "coarse" / "paper-A.json"));
  problem["name"] = "Leuchte für die Straße \u2014 gerichtet";
  std::ofstream(dir / "p.json") << problem.dump();
  CommandResult result =
      runReflector("design " + quoted(dir / "p.json") + " --method fast --max-evaluations 10 --quiet --out " + quoted(dir / "out"));
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const nlohmann::json report = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  const std::string warnings = report["warnings"].dump();
  CHECK(warnings.find("result.ies: [LUMINAIRE] written in ASCII, as LM-63 files are: 'Leuchte fur die Strasse - gerichtet'") !=
        std::string::npos);
  CHECK(warnings.find("result.ldt: EULUMDAT text is Latin-1: the luminaire name written with '?' for 1 character") != std::string::npos);
  CHECK(warnings.find("result.cgamma") == std::string::npos);
  CHECK(result.output.find("result.ies: [LUMINAIRE] written in ASCII") != std::string::npos);
  std::filesystem::remove_all(dir);
}
