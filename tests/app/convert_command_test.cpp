#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <nlohmann/json.hpp>

#include "test_support.h"

using namespace reflector::test;

TEST_CASE("convert writes every format and resamples onto a requested grid") {
  auto dir = freshTempDir("convert");
  auto ies = sharedData("photometry/ies/photon-v2_1.ies").string();
  for (const char* out : {"a.ldt", "a.cgamma", "a.ies"}) {
    CommandResult result = runReflector("convert '" + ies + "' '" + (dir / out).string() + "'");
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK(std::filesystem::file_size(dir / out) > 100);
  }
  CommandResult resampled =
      runReflector("convert '" + ies + "' '" + (dir / "fine.cgamma").string() + "' --c-step 10 --gamma-step 2.5");
  INFO(resampled.output);
  REQUIRE(resampled.exitCode == 0);
  CommandResult info = runReflector("info --json '" + (dir / "fine.cgamma").string() + "'");
  auto json = nlohmann::json::parse(info.output);
  CHECK(json["c_angles"]["count"] == 36);
  CHECK(json["gamma_angles"]["count"] == 37);  // 0..90 every 2.5 degrees
  CHECK(resampled.output.find("warning") == std::string::npos);
  // A step that does not divide the range: its last step is said (0, 7, …, 84, 90).
  CommandResult uneven = runReflector("convert '" + ies + "' '" + (dir / "seven.cgamma").string() + "' --gamma-step 7");
  CHECK(uneven.exitCode == 0);
  CHECK(uneven.output.find("warning: --gamma-step 7 does not divide the input's gamma range 0..90 deg: the last step is 6 deg") !=
        std::string::npos);
  // Resampling keeps the flux within the interpolation error of a 5 degree grid.
  auto original = nlohmann::json::parse(runReflector("info --json '" + ies + "'").output);
  CHECK(json["flux_lm"]["total"].get<double>() ==
        doctest::Approx(original["flux_lm"]["total"].get<double>()).epsilon(0.01));
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert onto a coarser C step averages each cell: one plane is the C average, its flux kept") {
  // 8 planes, I = 100 + 80 cos C over 0..180: --c-step 360 wrote the C = 0 plane (180 cd), +80 % flux.
  auto dir = freshTempDir("convert-coarse");
  std::ofstream in(dir / "asym.cgamma");
  in.precision(17);
  in << "8 5\n0 45 90 135 180 225 270 315\n0 45 90 135 180\n";
  for (int c = 0; c < 360; c += 45) {
    for (int g = 0; g < 5; ++g) in << (g == 0 || g == 4 ? 100.0 : 100.0 + 80.0 * std::cos(c * std::numbers::pi / 180.0)) << " ";
    in << "\n";
  }
  in.close();
  CommandResult result = runReflector("convert " + quoted(dir / "asym.cgamma") + " " + quoted(dir / "one.cgamma") + " --c-step 360");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  auto one = nlohmann::json::parse(runReflector("info --json " + quoted(dir / "one.cgamma")).output);
  auto source = nlohmann::json::parse(runReflector("info --json " + quoted(dir / "asym.cgamma")).output);
  CHECK(one["flux_lm"]["total"].get<double>() == doctest::Approx(source["flux_lm"]["total"].get<double>()).epsilon(1e-6));
  CHECK(one["max_intensity_cd"]["value"].get<double>() == doctest::Approx(100.0).epsilon(1e-9));  // the C mean, exactly
  CHECK(result.output.find("the flux moved") == std::string::npos);  // (kept: nothing to say)
  // Cells holding one input plane are interpolated, which moves the flux: said, with how far
  // (22.5 deg planes onto 30 deg cells; helper-82).
  CommandResult moved = runReflector("convert " + quoted(sharedData("photometry/ies/radiance_examp1.ies")) + " " +
                                     quoted(dir / "coarse.ies") + " --c-step 30 --gamma-step 10");
  INFO(moved.output);
  REQUIRE(moved.exitCode == 0);
  CHECK(moved.output.find("resampled, the flux moved by -0.56 % (5296.29 -> 5266.54 lm)") != std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert says what the output cannot carry: a tilt table, a vertical range LM-63 does not allow") {
  auto dir = freshTempDir("convert-warn");
  CommandResult tilt = runReflector("convert " + quoted(sharedData("photometry/ies/photompy_tilt_include_v19.ies")) + " " +
                                    quoted(dir / "t.ies"));
  INFO(tilt.output);
  CHECK(tilt.exitCode == 0);
  CHECK(tilt.output.find("t.ies: the input's TILT=INCLUDE table is not converted: the output has none (TILT=NONE)") !=
        std::string::npos);
  std::ofstream(dir / "narrow.cgamma") << "1 3\n0\n10 45 90\n100 80 0\n";
  CommandResult narrow = runReflector("convert " + quoted(dir / "narrow.cgamma") + " " + quoted(dir / "n.ies"));
  INFO(narrow.output);
  CHECK(narrow.exitCode == 0);
  CHECK(narrow.output.find("n.ies: the input's vertical angles run 10..90 deg, where LM-63 type C allows 0-90, 90-180 or "
                           "0-180: written over 0..180 deg, its flux kept") != std::string::npos);
  // (Its last cell, the tool's, reaches 112.5°: the file runs to 180 so that it holds it.)
  CHECK(narrow.output.find("wrote " + (dir / "n.ies").string() + " (1 C x 6 gamma)") != std::string::npos);
  CHECK(slurp(dir / "n.ies").find("\r\n0 10 45 90 135 180\r\n") != std::string::npos);  // the vertical angles
  CommandResult ldt = runReflector("convert " + quoted(dir / "narrow.cgamma") + " " + quoted(dir / "n.ldt"));
  CHECK(ldt.exitCode == 0);
  CHECK(ldt.output.find("warning") == std::string::npos);  // (EULUMDAT has no such rule)
  // EULUMDAT's text fields hold 78 characters: photompy's sample A says in its [TEST] (153
  // characters) that its "candela" are mW/sr, past the cut.
  CommandResult cut = runReflector("convert " + quoted(sharedData("photometry/ies/photompy_sample_A.ies")) + " " + quoted(dir / "a.ldt"));
  INFO(cut.output);
  CHECK(cut.exitCode == 0);
  CHECK(cut.output.find("a.ldt: EULUMDAT holds 78 characters in a text field: the measurement report, 153 characters cut there") !=
        std::string::npos);
  // LM-63 files are ASCII: a Latin-1 [MANUFAC] is transliterated, one warning naming it.
  std::ofstream(dir / "latin1.ies", std::ios::binary)
      << "IESNA:LM-63-2002\r\n[TEST] t\r\n[MANUFAC] Soci\xe9t\xe9 \xc9" "clairage\r\n[_MARK\xc9] x\r\nTILT=NONE\r\n1 -1 1 3 1 1 2 0 0 0\r\n1 1 10\r\n"
         "0 45 90\r\n0\r\n100 80 0\r\n";
  CommandResult ascii = runReflector("convert " + quoted(dir / "latin1.ies") + " " + quoted(dir / "ascii.ies"));
  INFO(ascii.output);
  CHECK(ascii.exitCode == 0);
  CHECK(ascii.output.find("warning: " + (dir / "ascii.ies").string() +
                          ": [MANUFAC] written in ASCII, as LM-63 files are: 'Societe Eclairage'\n") != std::string::npos);
  CHECK(std::count(ascii.output.begin(), ascii.output.end(), '\n') == 2);  // the warning and "wrote"
  CHECK(slurp(dir / "ascii.ies").find("\r\n[MANUFAC] Societe Eclairage\r\n") != std::string::npos);
  CHECK(slurp(dir / "ascii.ies").find("\r\n[_MARKE] x\r\n") != std::string::npos);  // (a user keyword's name too: it lost the É)
  // EULUMDAT text is Latin-1: é stays, a character Latin-1 lacks becomes '?', with one warning.
  std::ofstream(dir / "cjk.ies", std::ios::binary)
      << "IESNA:LM-63-2002\r\n[TEST] t\r\n[MANUFAC] Lumi\xc3\xa8re \xe5\x85\x89\r\nTILT=NONE\r\n1 -1 1 3 1 1 2 0 0 0\r\n1 1 10\r\n"
         "0 45 90\r\n0\r\n100 80 0\r\n";
  CommandResult latin = runReflector("convert " + quoted(dir / "cjk.ies") + " " + quoted(dir / "cjk.ldt"));
  INFO(latin.output);
  CHECK(latin.exitCode == 0);
  CHECK(latin.output.find("warning: " + (dir / "cjk.ldt").string() +
                          ": EULUMDAT text is Latin-1: the company written with '?' for 1 character Latin-1 lacks\n") !=
        std::string::npos);
  CHECK(slurp(dir / "cjk.ldt").rfind("Lumi\xe8re ?\r\n", 0) == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert refuses bad requests with exit 2 and leaves existing output alone") {
  auto dir = freshTempDir("convert");
  auto sample = (sourceDir() / "assets/samples/downlight.cgamma").string();
  std::ofstream(dir / "keep.ies") << "previous content";
  struct Bad {
    std::string arguments, message;
  };
  for (const Bad& bad : {Bad{"convert '" + sample + "' '" + (dir / "keep.ies").string() + "' --c-step 7", "--c-step"},
                         Bad{"convert '" + sample + "' '" + (dir / "x.png").string() + "'", "unknown photometric format"},
                         Bad{"convert '" + (dir / "none.ies").string() + "' '" + (dir / "keep.ies").string() + "'",
                             "no such file"},
                         Bad{"convert '" + sample + "' '" + (dir / "no/dir/x.ies").string() + "'", "does not exist"},
                         Bad{"convert '" + sample + "'", "OUT"},
                         Bad{"convert '" + sample + "' '" + (dir / "keep.ies").string() + "' --gamma-step -1",
                             "--gamma-step"},
                         // 36000 × 9001 intensities (it ran 282 s in 13.8 GB and wrote 4.5 GB).
                         Bad{"convert '" + sample + "' '" + (dir / "keep.ies").string() + "' --c-step 0.01 --gamma-step 0.01",
                             "key '--c-step and --gamma-step': make 36000 C x"},
                         Bad{"convert '" + sample + "' '" + (dir / "keep.ies").string() + "' --gamma-step 0.001",
                             "not in range"}}) {
    INFO(bad.arguments);
    CommandResult result = runReflector(bad.arguments);
    INFO(result.output);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find(bad.message) != std::string::npos);
  }
  std::ifstream in(dir / "keep.ies");
  std::string content((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(content == "previous content");
  // The input as the output, by another name too (it was rewritten in place, exit 0; helper-72).
  std::filesystem::copy_file(sample, dir / "self.cgamma");
  const std::string before = slurp(dir / "self.cgamma");
  for (const std::string& output : {(dir / "self.cgamma").string(), (dir / "." / "self.cgamma").string()}) {
    CommandResult self = runReflector("convert '" + (dir / "self.cgamma").string() + "' '" + output + "'");
    INFO(self.output);
    CHECK(self.exitCode == 2);
    CHECK(self.output.find("key 'OUT': '" + output + "' is the input file: it would be overwritten") != std::string::npos);
  }
  CHECK(slurp(dir / "self.cgamma") == before);
  // --gamma-step on one gamma angle: said (it was ignored without a word; helper-72).
  std::ofstream(dir / "one.cgamma") << "1 1\n0\n0\n100\n";
  CommandResult one = runReflector("convert '" + (dir / "one.cgamma").string() + "' '" + (dir / "one.ldt").string() + "' --gamma-step 5");
  INFO(one.output);
  CHECK(one.exitCode == 0);
  CHECK(one.output.find("note: --gamma-step 5: the input has one gamma angle (0 deg): nothing to resample in gamma") !=
        std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert onto a coarser grid keeps a 0-90 degree file one hemisphere") {
  // photon-v2_9.IES, γ 0–90°: at a 10° step its last cell read to 95°, +5 % of flux (17.5 → 70 lm upward).
  auto dir = freshTempDir("convert");
  const std::string ies = quoted(sharedData("photometry/ies/photon-v2_9.IES"));
  REQUIRE(runReflector("convert " + ies + " " + quoted(dir / "c.cgamma") + " --c-step 90 --gamma-step 10").exitCode == 0);
  auto info = nlohmann::json::parse(runReflector("info --json " + quoted(dir / "c.cgamma")).output);
  auto original = nlohmann::json::parse(runReflector("info --json " + ies).output);
  INFO(info.dump());
  CHECK(info["flux_lm"]["upward"].get<double>() == 0.0);
  CHECK(original["flux_lm"]["upward"].get<double>() == 0.0);
  CHECK(info["flux_lm"]["total"].get<double>() == doctest::Approx(original["flux_lm"]["total"].get<double>()).epsilon(0.03));
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert says when the output drops the light of cells past the horizon, and writes a .cgamma's candela as absolute") {
  // The tool's own 0-90 deg grid: the last cell reaches half a step past 90 deg (30.34 lm, 13.33
  // of them upward); an IES or EULUMDAT file ending at 90 deg holds one hemisphere (17.01 lm).
  // convert said only "wrote ...", and the LDT had one made-up lamp of 17.0 lm (relative).
  auto dir = freshTempDir("convert-horizon");
  std::ofstream(dir / "c.cgamma") << "2 2\n0 180\n0 90\n1 2 3 4\n";
  for (const char* out : {"c.ies", "c.ldt"}) {
    CommandResult result = runReflector("convert " + quoted(dir / "c.cgamma") + " " + quoted(dir / out));
    INFO(result.output);
    CHECK(result.exitCode == 0);
    CHECK(result.output.find("warning: " + (dir / "c.cgamma").string() +
                             ": its gamma cells reach past 90 deg, where an IES or EULUMDAT file ending there holds one "
                             "hemisphere: " + (dir / out).string() + " reads back 17.0093 lm of its 30.3379 lm (-43.9 %), the "
                             "light past the horizon dropped") != std::string::npos);
    auto info = nlohmann::json::parse(runReflector("info --json " + quoted(dir / out)).output);
    CHECK(info["flux_lm"]["total"].get<double>() == doctest::Approx(17.0093).epsilon(1e-5));
    CHECK(info["lamp"]["absolute"] == true);
  }
  CHECK(slurp(dir / "c.ldt").find("\r\n1\r\n-1\r\nunknown\r\n") != std::string::npos);  // one lamp set, lamp count -1
  // A .cgamma output keeps the cells: nothing to say.
  CommandResult same = runReflector("convert " + quoted(dir / "c.cgamma") + " " + quoted(dir / "d.cgamma"));
  CHECK(same.exitCode == 0);
  CHECK(same.output.find("warning") == std::string::npos);
  // A file bounded at the horizon (an IES one) loses nothing: no warning.
  CommandResult bounded =
      runReflector("convert " + quoted(sharedData("photometry/ies/photon-v2_9.IES")) + " " + quoted(dir / "b.ldt"));
  CHECK(bounded.exitCode == 0);
  CHECK(bounded.output.find("warning") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("convert names the input once in an EULUMDAT reader's warning") {
  // photometric-viewer_no_symmetry.ldt says Dc = 90 for its 10 deg planes; the warning read
  // "warning: X.ldt: X.ldt:5: Dc = 90 ...".
  auto dir = freshTempDir("convert-dc");
  const std::filesystem::path inputPath = sharedData("photometry/ldt/photometric-viewer_no_symmetry.ldt");
  const std::string input = inputPath.string();
  CommandResult result = runReflector("convert " + quoted(inputPath) + " " + quoted(dir / "x.ies"));
  INFO(result.output);
  CHECK(result.exitCode == 0);
  CHECK(result.output.find("warning: " + input + ":5: Dc = 90") != std::string::npos);
  CHECK(result.output.find(input + ": " + input) == std::string::npos);
  // An input whose name begins a warning's own text is still named: a file called "line" whose
  // reader says "line 11: …" (the check was for the bare path, without its colon).
  {
    std::string text = slurp(sharedData("photometry/ies/photon-v2_9.IES"));
    text.replace(text.find("1  1  94"), 8, "1  0.5  94");
    std::ofstream(dir / "line", std::ios::binary) << text;
  }
  const std::filesystem::path here = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  CommandResult bare = runReflector("convert line x2.ies");
  std::filesystem::current_path(here);
  INFO(bare.output);
  CHECK(bare.exitCode == 0);
  CHECK(bare.output.find("warning: line: line 11: ballast-lamp photometric factor 0.5 is applied") != std::string::npos);
  std::filesystem::remove_all(dir);
}
