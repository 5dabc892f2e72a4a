// `reflector info` on every third-party file in ../shared/data/photometry reports the header facts
// listed in its SOURCES.md — run through the real binary, as a user would.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <optional>
#include <thread>

#include "test_support.h"

using namespace reflector::test;

namespace {

nlohmann::json infoJson(const std::filesystem::path& path) {
  CommandResult result = runReflector("info --json '" + path.string() + "'");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  return nlohmann::json::parse(result.output);
}

struct Facts {
  const char* file;
  const char* version;
  int storedC;
  double cFirst, cLast;
  int gammaCount;
  double gammaFirst, gammaLast;
  std::optional<double> lumens;  // total rated lamp lumens; nullopt for absolute photometry
  double multiplier;
  double maxCandela;
  const char* symmetry;
};

}  // namespace

TEST_CASE("info reports the SOURCES.md facts of every shared IES file") {
  const Facts facts[] = {
      {"photon-v2_1.ies", "LM-63-1995", 7, 0, 90, 19, 0, 90, 2700, 1, 480.5, "quadrant"},
      {"photon-v2_7.ies", "LM-63-1995", 7, 0, 90, 37, 0, 180, 4450, 1, 1057.8, "quadrant"},
      {"photon-v2_9.IES", "IESNA91", 1, 0, 0, 29, 0, 90, 5000, 1, 573, "rotational"},
      {"photon-v2_L1768-65BR30FL_FL55.ies", "LM-63-1995", 9, 0, 180, 73, 0, 180, 635, 0.1, 581.3, "C0-C180"},
      {"radiance_examp1.ies", "IESNA95", 5, 0, 90, 73, 0, 180, 5800, 1, 1065.2, "quadrant"},
      {"luxcore_ASA_15M_R2.ies", "LM-63-2002", 73, 0, 180, 37, 0, 90, 13000, 1, 6019, "C0-C180"},
      {"photompy_sample_A.ies", "LM-63-2002", 17, 0, 360, 37, 0, 180, std::nullopt, 1.32, 114 * 1.32, "none"},
      {"photompy_LLIA001477-003.ies", "LM-63-2002", 9, 0, 180, 361, 0, 180, std::nullopt, 1, 33.25, "C0-C180"},
      {"photompy_tilt_include_v19.ies", "LM-63-2019", 3, 0, 90, 5, 0, 90, std::nullopt, 1, 10000, "quadrant"},
      {"eulumdat-rs_ABSOLUTE_LED.ies", "LM-63-2002", 37, 0, 360, 19, 0, 90, std::nullopt, 1, 3500, "none"},
  };
  for (const Facts& expected : facts) {
    INFO(expected.file);
    nlohmann::json info = infoJson(sharedData(std::string("photometry/ies/") + expected.file));
    CHECK(info["format"] == "ies");
    CHECK(info["version"] == expected.version);
    CHECK(info["c_angles"]["stored_count"] == expected.storedC);
    CHECK(info["c_angles"]["stored_first_deg"].get<double>() == doctest::Approx(expected.cFirst));
    CHECK(info["c_angles"]["stored_last_deg"].get<double>() == doctest::Approx(expected.cLast));
    CHECK(info["gamma_angles"]["count"] == expected.gammaCount);
    CHECK(info["gamma_angles"]["first_deg"].get<double>() == doctest::Approx(expected.gammaFirst));
    CHECK(info["gamma_angles"]["last_deg"].get<double>() == doctest::Approx(expected.gammaLast));
    CHECK(info["symmetry"] == expected.symmetry);
    CHECK(info["lamp"]["absolute"] == !expected.lumens.has_value());
    if (expected.lumens) CHECK(info["lamp"]["lumens"].get<double>() == doctest::Approx(*expected.lumens));
    CHECK(info["lamp"]["multiplier"].get<double>() == doctest::Approx(expected.multiplier));
    CHECK(info["max_intensity_cd"]["value"].get<double>() == doctest::Approx(expected.maxCandela).epsilon(1e-6));
    // The C range is expanded to the full circle and the flux split adds up.
    CHECK(info["c_angles"]["first_deg"].get<double>() == 0.0);
    double total = info["flux_lm"]["total"], down = info["flux_lm"]["downward"], up = info["flux_lm"]["upward"];
    CHECK(total > 0);
    CHECK(down + up == doctest::Approx(total));
  }
}

TEST_CASE("info reports type B files without converting them, and convert refuses them") {
  for (const char* name : {"photompy_type_b_symmetric.ies", "photompy_type_b_full.ies"}) {
    INFO(name);
    auto path = sharedData(std::string("photometry/ies/") + name);
    nlohmann::json info = infoJson(path);
    CHECK(info["version"] == "LM-63-2019");
    CHECK(info["photometric_type"] == "B");
    CHECK(info["lamp"]["absolute"] == true);
    CHECK(info["max_intensity_cd"]["value"].get<double>() == doctest::Approx(25000));
    CommandResult convert = runReflector("convert '" + path.string() + "' /tmp/reflector-type-b.ldt");
    CHECK(convert.exitCode == 2);
    CHECK(convert.output.find("type B") != std::string::npos);
    CHECK_FALSE(std::filesystem::exists("/tmp/reflector-type-b.ldt"));
  }
  nlohmann::json full = infoJson(sharedData("photometry/ies/photompy_type_b_full.ies"));
  CHECK(full["vertical_angles"]["first_deg"].get<double>() == doctest::Approx(-90));
  CHECK(full["vertical_angles"]["last_deg"].get<double>() == doctest::Approx(90));
}

TEST_CASE("info reports the SOURCES.md facts of every shared EULUMDAT file") {
  struct LdtFacts {
    const char* file;
    const char* symmetry;
    int cCount, storedC, gammaCount;
    double gammaLast;
    double lampFlux;
    bool absolute;
  };
  const LdtFacts facts[] = {
      {"photometric-viewer_no_symmetry.ldt", "none", 24, 24, 37, 90, 1000, true},
      {"photometric-viewer_symmetry_about_vertical_axis.ldt", "rotational", 36, 1, 37, 90, 1000, true},
      {"photometric-viewer_symmetry_to_c0c180.ldt", "C0-C180", 36, 19, 37, 90, 1000, true},
      {"photometric-viewer_symmetry_to_c90c270.ldt", "C90-C270", 36, 19, 37, 90, 1000, true},
      {"photometric-viewer_symmetry_to_c0c90c180c270.ldt", "quadrant", 36, 10, 37, 90, 1000, true},
      {"eulumdat-luminance_sample_01.ldt", "rotational", 24, 1, 37, 180, 4828, false},
      {"eulumdat-luminance_sample_02.ldt", "C0-C180", 0, 0, 0, 0, 2112, false},
      {"eulumdat-luminance_sample_03.ldt", "C90-C270", 0, 0, 0, 0, 609, false},
      {"eulumdat-luminance_sample_04.ldt", "quadrant", 0, 0, 0, 0, 12334, false},
      {"eulumdat-luminance_sample_05.ldt", "none", 0, 0, 0, 0, 9639, false},
      {"eulumdat-ugr_sample_11.ldt", "quadrant", 24, 7, 37, 0, 1000, false},
  };
  for (const LdtFacts& expected : facts) {
    INFO(expected.file);
    nlohmann::json info = infoJson(sharedData(std::string("photometry/ldt/") + expected.file));
    CHECK(info["format"] == "eulumdat");
    CHECK(info["symmetry"] == expected.symmetry);
    if (expected.cCount > 0) {
      CHECK(info["c_angles"]["count"] == expected.cCount);
      CHECK(info["c_angles"]["stored_count"] == expected.storedC);
      CHECK(info["gamma_angles"]["count"] == expected.gammaCount);
    }
    if (expected.gammaLast > 0) CHECK(info["gamma_angles"]["last_deg"].get<double>() == doctest::Approx(expected.gammaLast));
    CHECK(info["lamp"]["absolute"] == expected.absolute);
    if (!expected.absolute) CHECK(info["lamp"]["lumens"].get<double>() == doctest::Approx(expected.lampFlux));
  }
  // no_symmetry: the listed C angles (0..345 in 15 degree steps) win over Dc = 90.
  nlohmann::json noSymmetry = infoJson(sharedData("photometry/ldt/photometric-viewer_no_symmetry.ldt"));
  CHECK(noSymmetry["c_angles"]["last_deg"].get<double>() == doctest::Approx(345));
  CHECK_FALSE(noSymmetry["warnings"].empty());
}

TEST_CASE("the LDT luminous flux agrees with the header light output ratio") {
  // SOURCES.md: sample_01 LOR 100.3 %, DFF 89.35 %; sample_11 LOR 65.04 % (header 64.97), DFF 99.89 %.
  struct Ratio {
    const char* file;
    double lampFlux, lor, dff;
  };
  for (const Ratio& expected : {Ratio{"eulumdat-luminance_sample_01.ldt", 4828, 100.3, 89.35},
                                Ratio{"eulumdat-ugr_sample_11.ldt", 1000, 65.04, 99.89}}) {
    INFO(expected.file);
    nlohmann::json info = infoJson(sharedData(std::string("photometry/ldt/") + expected.file));
    double total = info["flux_lm"]["total"], down = info["flux_lm"]["downward"];
    // The cell rule differs from a trapezoid integral by a fraction of a percent on 5 degree grids.
    CHECK(100 * total / expected.lampFlux == doctest::Approx(expected.lor).epsilon(0.01));
    CHECK(100 * down / total == doctest::Approx(expected.dff).epsilon(0.01));
  }
}

TEST_CASE("info on bad input exits 2 with the file named, never a signal") {
  auto dir = freshTempDir("info");
  std::ofstream(dir / "truncated.ies") << "IESNA:LM-63-2002\n[TEST] x\nTILT=NONE\n1 1000 1 19 5 1 2 0 0 0\n1 1 10\n0 5 10\n";
  std::ofstream(dir / "absurd.cgamma") << "1000000000 1000000000\n0 0\n";
  std::ofstream(dir / "nan.cgamma") << "1 2\n0\n0 90\nnan 1\n";
  std::ofstream(dir / "empty.ldt").close();
  for (const char* name : {"truncated.ies", "absurd.cgamma", "nan.cgamma", "empty.ldt", "missing.ies"}) {
    INFO(name);
    CommandResult result = runReflector("info '" + (dir / name).string() + "'");
    INFO(result.output);
    CHECK(result.signal == 0);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(name) != std::string::npos);
    // One message, one line.
    CHECK(std::count(result.output.begin(), result.output.end(), '\n') == 1);
  }
  // A heights CSV is named as one, not misread as EULUMDAT.
  std::ofstream(dir / "heights.csv") << "# reflector heights nx=2 ny=2 xmin=-1 xmax=1 ymin=-1 ymax=1\n-,-\n-,-\n";
  CommandResult csv = runReflector("info '" + (dir / "heights.csv").string() + "'");
  CHECK(csv.exitCode == 2);
  CHECK(csv.output.find("heights.csv: a heights CSV: info reads photometric files") != std::string::npos);
  // With a byte-order mark too; and a CSV of neither kind is named so (both read as EULUMDAT before).
  std::ofstream(dir / "bom.csv") << "\xEF\xBB\xBF# reflector heights nx=2 ny=2 xmin=-1 xmax=1 ymin=-1 ymax=1\n-,-\n-,-\n";
  CommandResult bom = runReflector("info '" + (dir / "bom.csv").string() + "'");
  CHECK(bom.exitCode == 2);
  CHECK(bom.output.find("bom.csv: a heights CSV: info reads") != std::string::npos);
  std::ofstream(dir / "plain.csv") << "radius_mm,height_mm\n0,40\n";
  CommandResult plain = runReflector("info '" + (dir / "plain.csv").string() + "'");
  CHECK(plain.exitCode == 2);
  CHECK(plain.output.find("plain.csv:1: neither a heights CSV") != std::string::npos);
  // JSON files are told apart for the hint: a design's report and checkpoint are no problem files.
  std::ofstream(dir / "report.json") << R"({"initial_error": {}, "final_error": {}, "relative_error": 0.1})";
  std::ofstream(dir / "checkpoint.json") << R"({"format": "reflector design checkpoint 2", "problem": "p"})";
  std::ofstream(dir / "problem.json") << R"({"border": {}})";
  for (const auto& [name, kind] : {std::pair{"report.json", "a design's report"}, std::pair{"checkpoint.json", "a design's checkpoint"},
                                   std::pair{"problem.json", "a problem file"}}) {
    CommandResult json = runReflector("info '" + (dir / name).string() + "'");
    INFO(json.output);
    CHECK(json.exitCode == 2);
    CHECK(json.output.find(std::string(name) + ": " + kind + ": info reads photometric files") != std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("info reads a pipe with a writer, and refuses a named pipe nothing writes to and a UTF-16 file at once, exit 2") {
  auto dir = freshTempDir("info");
  const std::filesystem::path fifo = dir / "lamp.ies";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Should the refusal regress, the command blocks on the FIFO: after 20 s a writer opened and
  // closed lets it go (and the checks below fail) instead of the test hanging.
  std::atomic<bool> finished{false};
  std::thread watchdog([&] {
    for (int k = 0; k < 200 && !finished; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (finished) return;
    const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) ::close(writer);
  });
  CommandResult result = runReflector("info " + quoted(fifo));
  finished = true;
  watchdog.join();
  INFO(result.output);
  CHECK(result.exitCode == 2);
  CHECK(result.output == "reflector: " + fifo.string() + ": is a pipe that gave nothing to read (no writer, or one that wrote nothing)\n");
  // A pipe with a writer, as a shell's process substitution gives: read as the file would be.
  const std::string downlight = quoted(sourceDir() / "assets" / "lamps" / "project-downlight.ies");
  CommandResult file = runReflector("info " + downlight);
  std::string piped;
  FILE* shell = ::popen(("bash -c \"" + quoted(reflectorBinary()) + " info <(cat " + downlight + ")\" 2>&1").c_str(), "r");
  REQUIRE(shell != nullptr);
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, shell)) > 0;) piped.append(buffer, n);
  const int status = ::pclose(shell);
  INFO(piped);
  CHECK((WIFEXITED(status) && WEXITSTATUS(status) == 0));
  REQUIRE(file.exitCode == 0);
  // (All but the first line, which names the file: /dev/fd/63 there.)
  CHECK(piped.substr(piped.find('\n')) == file.output.substr(file.output.find('\n')));
  // The other formats too, piped to /dev/stdin (.cgamma and EULUMDAT were read twice, the second
  // read of the pipe empty: "is a pipe that gave nothing to read"; helper-76).
  for (const std::filesystem::path& lamp : {sourceDir() / "assets" / "samples" / "downlight.cgamma",
                                            sourceDir() / "assets" / "lamps" / "project-downlight.ldt",
                                            sourceDir() / "assets" / "lamps" / "project-downlight.ies"}) {
    const CommandResult direct = runReflector("info " + quoted(lamp));
    const CommandResult stdinPipe = runReflector("info /dev/stdin", "cat " + quoted(lamp) + " | ");
    const std::string said = lamp.string() + ": " + stdinPipe.output;
    INFO(said);
    CHECK(stdinPipe.exitCode == 0);
    REQUIRE(direct.exitCode == 0);
    CHECK(stdinPipe.output.substr(stdinPipe.output.find('\n')) == direct.output.substr(direct.output.find('\n')));
  }

  std::ofstream(dir / "u16.ldt", std::ios::binary) << std::string("\xFF\xFE" "c\0o\0\n\0" "1\0\n\0", 12);
  CommandResult utf16 = runReflector("info " + quoted(dir / "u16.ldt"));
  CHECK(utf16.exitCode == 2);
  CHECK(utf16.output == "reflector: " + (dir / "u16.ldt").string() + ": UTF-16 text is not supported: save it as ASCII/Latin-1/UTF-8\n");
  std::filesystem::remove_all(dir);
}

TEST_CASE("info refuses --case-height for a photometric file: it applies to meshes") {
  // (It was ignored.)
  CommandResult result = runReflector("info " + quoted(sharedData("photometry/ies/photon-v2_1.ies")) + " --case-height 60");
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("key '--case-height': applies to meshes") != std::string::npos);
}
