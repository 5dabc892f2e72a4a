#include "photometry/photometric_io.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "core/error.h"
#include "core/file_io.h"
#include "photometry/eulumdat.h"
#include "photometry/ies.h"
#include "test_support.h"

using namespace reflector;

namespace {

std::vector<std::filesystem::path> sharedFiles(const std::string& folder) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(test::sharedData("photometry/" + folder)))
    files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

bool isTypeC(const std::filesystem::path& path) {
  // The two photompy type-B files are refused for conversion by design (see ies.h).
  return path.filename().string().find("type_b") == std::string::npos;
}

// Every value of the original, at its own angles, against the round-tripped distribution.
void checkSameDistribution(const CGammaMatrix& original, const CGammaMatrix& roundTrip, const std::string& what) {
  INFO(what);
  INFO(original.toString());
  INFO(roundTrip.toString());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < original.cCount(); ++i) {
    for (std::size_t j = 0; j < original.gammaCount(); ++j) {
      double expected = original.at(i, j);
      double value = roundTrip.sameGrid(original) ? roundTrip.at(i, j)
                                                  : interpolate(roundTrip, original.cAngles[i], original.gammaAngles[j]);
      if (std::abs(value - expected) > 1e-4 * std::abs(expected) + 1e-12) ++bad;
    }
  }
  CHECK(bad == 0);
}

}  // namespace

// Every shared file of folder through `first`, back through `second` and through .cgamma.
void checkRoundTrips(const std::string& folder, const std::string& first, const std::string& second) {
  auto dir = test::freshTempDir("photometric-io");
  for (const auto& path : sharedFiles(folder)) {
    if (!isTypeC(path)) continue;
    const std::string name = path.filename().string();
    PhotometricFile original = readPhotometricFile(path);
    writePhotometricFile(dir / ("a" + first), original);
    PhotometricFile viaFirst = readPhotometricFile(dir / ("a" + first));
    writePhotometricFile(dir / ("b" + second), viaFirst);
    PhotometricFile back = readPhotometricFile(dir / ("b" + second));
    checkSameDistribution(original.matrix, viaFirst.matrix, name + " -> " + first);
    checkSameDistribution(original.matrix, back.matrix, name + " -> " + first + " -> " + second);
    writePhotometricFile(dir / "c.cgamma", original);
    checkSameDistribution(original.matrix, readPhotometricFile(dir / "c.cgamma").matrix, name + " -> .cgamma");
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("round trips IES -> EULUMDAT -> IES and through .cgamma keep every value to 1e-4") {
  checkRoundTrips("ies", ".ldt", ".ies");
}

TEST_CASE("round trips EULUMDAT -> IES -> EULUMDAT and through .cgamma keep every value to 1e-4") {
  checkRoundTrips("ldt", ".ies", ".ldt");
}

TEST_CASE("conversion keeps the flux and the lamp lumens") {
  auto dir = test::freshTempDir("photometric-io");
  for (const auto& path : {test::sharedData("photometry/ies/photon-v2_L1768-65BR30FL_FL55.ies"),
                           test::sharedData("photometry/ldt/eulumdat-ugr_sample_11.ldt")}) {
    PhotometricFile original = readPhotometricFile(path);
    for (const char* extension : {".ies", ".ldt"}) {
      writePhotometricFile(dir / (std::string("x") + extension), original);
      PhotometricFile copy = readPhotometricFile(dir / (std::string("x") + extension));
      INFO(path.filename().string() << " -> " << extension);
      CHECK(luminousFlux(copy.matrix) == doctest::Approx(luminousFlux(original.matrix)).epsilon(1e-4));
      REQUIRE(copy.lampLumens.has_value());
      CHECK(*copy.lampLumens == doctest::Approx(*original.lampLumens).epsilon(1e-6));
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("absolute photometry stays absolute through .cgamma: candela with no lamp lumens get a negative EULUMDAT lamp count") {
  // photometric-viewer_no_symmetry.ldt (2 lamps, absolute) -> .cgamma -> .ldt read back as one
  // lamp of 3721 lm, relative; IES wrote the same matrix with lumens -1.
  auto dir = test::freshTempDir("photometric-io");
  const PhotometricFile original = readPhotometricFile(test::sharedData("photometry/ldt/photometric-viewer_no_symmetry.ldt"));
  REQUIRE(original.absolutePhotometry);
  writePhotometricFile(dir / "a.cgamma", original);
  const PhotometricFile cgamma = readPhotometricFile(dir / "a.cgamma");
  CHECK_FALSE(cgamma.lampLumens.has_value());
  writePhotometricFile(dir / "b.ldt", cgamma);
  const EulumdatFile ldt = parseEulumdat(readFile(dir / "b.ldt"), "b.ldt");
  REQUIRE(ldt.lampSets.size() == 1);
  CHECK(ldt.lampSets[0].lampCount == -1);
  const PhotometricFile back = readPhotometricFile(dir / "b.ldt");
  CHECK(back.absolutePhotometry);
  CHECK_FALSE(back.lampLumens.has_value());
  checkSameDistribution(original.matrix, back.matrix, "no_symmetry.ldt -> .cgamma -> .ldt");
  writePhotometricFile(dir / "c.ies", cgamma);
  CHECK(parseIes(readFile(dir / "c.ies"), "c.ies", dir).lumensPerLamp == -1.0);  // (as the IES writer had it)
  // A file with a rated lamp (a design's result: its lamp's flux) stays relative.
  PhotometricFile design = cgamma;
  design.lampLumens = 1000.0;
  design.lampCount = 1;
  writePhotometricFile(dir / "d.ldt", design);
  const EulumdatFile relative = parseEulumdat(readFile(dir / "d.ldt"), "d.ldt");
  CHECK(relative.lampSets.at(0).lampCount == 1);
  CHECK(relative.lampSets.at(0).totalFluxLm == 1000.0);
  CHECK_FALSE(readPhotometricFile(dir / "d.ldt").absolutePhotometry);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a written IES file holds LM-63-2002 keywords: older and EULUMDAT ones mapped or as user keywords, none empty") {
  auto dir = test::freshTempDir("photometric-io");
  SUBCASE("IESNA95 examp1: [DATE] is the issue date, [FIXT] a user keyword, the empty [BALL] dropped") {
    writePhotometricFile(dir / "a.ies", readPhotometricFile(test::sharedData("photometry/ies/radiance_examp1.ies")));
    const std::string text = readFile(dir / "a.ies");
    const IesFile ies = parseIes(text, "a.ies", dir);
    CHECK(ies.keyword("ISSUEDATE") == "02/21/95");
    CHECK_FALSE(ies.keyword("DATE"));
    CHECK_FALSE(ies.keyword("_DATE"));  // (moved, not written twice)
    CHECK(ies.keyword("_FIXT") == "Extruded aluminum housing");
    CHECK(ies.keyword("_LUMINOUSGEOMETRY") == "examp1.mgf");
    CHECK(ies.keyword("_WATT") == "63.7");
    for (const char* bare : {"FIXT", "OPTC", "LUMINOUSGEOMETRY", "BALL", "_BALL", "PROJECT", "ALGN", "WATT"}) {
      INFO(bare);
      CHECK_FALSE(ies.keyword(bare));
    }
    CHECK(text.find("]\r\n") == std::string::npos);  // no keyword without a value
    // Back to EULUMDAT the date is the date/user field.
    writePhotometricFile(dir / "a.ldt", readPhotometricFile(test::sharedData("photometry/ies/radiance_examp1.ies")));
    CHECK(parseEulumdat(readFile(dir / "a.ldt"), "a.ldt").dateUser == "02/21/95");
  }
  SUBCASE("an EULUMDAT company is the [MANUFAC], not a [COMPANY] beside it") {
    writePhotometricFile(dir / "s.ies", readPhotometricFile(test::sharedData("photometry/ldt/eulumdat-luminance_sample_01.ldt")));
    const IesFile ies = parseIes(readFile(dir / "s.ies"), "s.ies", dir);
    CHECK(ies.keyword("MANUFAC") == "company");  // (sample_01's company field reads "company")
    CHECK_FALSE(ies.keyword("COMPANY"));
    CHECK_FALSE(ies.keyword("_COMPANY"));
    // Its luminaire name is the [LUMINAIRE], once (it came again as [_LUMINAIRE_NAME]).
    CHECK(ies.keyword("LUMINAIRE") == "sample_01");
    CHECK_FALSE(ies.keyword("_LUMINAIRE_NAME"));
    // … and back in EULUMDAT it is the name again.
    writePhotometricFile(dir / "s.ldt", readPhotometricFile(dir / "s.ies"));
    CHECK(parseEulumdat(readFile(dir / "s.ldt"), "s.ldt").luminaireName == "sample_01");
  }
  SUBCASE("an IES [COMPANY] without [MANUFAC] is the EULUMDAT company") {
    // (It wrote "unknown" there.)
    std::ofstream(dir / "c.ies") << "IESNA:LM-63-1995\n[TEST] t\n[COMPANY] Acme\nTILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n100 0\n";
    writePhotometricFile(dir / "c.ldt", readPhotometricFile(dir / "c.ies"));
    CHECK(parseEulumdat(readFile(dir / "c.ldt"), "c.ldt").company == "Acme");
    // … also beside an empty [MANUFAC], as the IES writer takes it.
    std::ofstream(dir / "e.ies") << "IESNA:LM-63-1995\n[TEST] t\n[MANUFAC]\n[COMPANY] Acme\nTILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n100 0\n";
    writePhotometricFile(dir / "e.ldt", readPhotometricFile(dir / "e.ies"));
    CHECK(parseEulumdat(readFile(dir / "e.ldt"), "e.ldt").company == "Acme");
  }
  SUBCASE("an IES [COMPANY] is the manufacturer when there is no [MANUFAC], else a user keyword") {
    const std::string body = "TILT=NONE\n1 1000 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n0\n100 0\n";
    std::ofstream(dir / "c.ies") << "IESNA:LM-63-1995\n[TEST] t\n[COMPANY] Acme\n[DATE] 1999-01-02\n[ISSUEDATE]\n" << body;
    writePhotometricFile(dir / "c2.ies", readPhotometricFile(dir / "c.ies"));
    IesFile ies = parseIes(readFile(dir / "c2.ies"), "c2.ies", dir);
    CHECK(ies.keyword("MANUFAC") == "Acme");
    CHECK(ies.keyword("ISSUEDATE") == "1999-01-02");  // (an empty [ISSUEDATE] is none)
    CHECK_FALSE(ies.keyword("_COMPANY"));
    std::ofstream(dir / "m.ies") << "IESNA:LM-63-1995\n[TEST] t\n[MANUFAC] Maker\n[COMPANY] Seller\n" << body;
    writePhotometricFile(dir / "m2.ies", readPhotometricFile(dir / "m.ies"));
    ies = parseIes(readFile(dir / "m2.ies"), "m2.ies", dir);
    CHECK(ies.keyword("MANUFAC") == "Maker");
    CHECK(ies.keyword("_COMPANY") == "Seller");
    CHECK(ies.keyword("ISSUEDATE") == todayUtc());  // (no date at all: today's)
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("EULUMDAT grid fields an IES file keeps as user keywords are dropped when the written grid differs") {
  // sample_02 (24 C x 37 gamma, Dc 15, Dg 5) resampled to 12 C x 19 gamma said [_C_PLANES_MC] 24,
  // [_C_PLANE_STEP_DC_DEG] 15, [_GAMMA_ANGLES_NG] 37, [_GAMMA_STEP_DG_DEG] 5.
  auto dir = test::freshTempDir("photometric-io");
  PhotometricFile file = readPhotometricFile(test::sharedData("photometry/ldt/eulumdat-luminance_sample_02.ldt"));
  writePhotometricFile(dir / "same.ies", file);
  const IesFile same = parseIes(readFile(dir / "same.ies"), "same.ies", dir);
  CHECK(same.keyword("_C_PLANES_MC") == "24");  // the grid as it is: kept
  CHECK(same.keyword("_C_PLANE_STEP_DC_DEG") == "15");
  CHECK(same.keyword("_GAMMA_ANGLES_NG") == "37");
  CHECK(same.keyword("_GAMMA_STEP_DG_DEG") == "5");
  std::vector<double> cAngles, gammaAngles;
  for (int k = 0; k < 12; ++k) cAngles.push_back(30.0 * k);
  for (int k = 0; k <= 18; ++k) gammaAngles.push_back(10.0 * k);
  file.matrix = resampleByCells(file.matrix, cAngles, gammaAngles, file.matrix.horizonBounded);
  writePhotometricFile(dir / "coarse.ies", file);
  const IesFile coarse = parseIes(readFile(dir / "coarse.ies"), "coarse.ies", dir);
  for (const char* stale : {"_C_PLANES_MC", "_C_PLANE_STEP_DC_DEG", "_GAMMA_ANGLES_NG", "_GAMMA_STEP_DG_DEG"}) {
    INFO(stale);
    CHECK_FALSE(coarse.keyword(stale));
  }
  // Back to EULUMDAT the grid is the matrix's.
  writePhotometricFile(dir / "coarse.ldt", readPhotometricFile(dir / "coarse.ies"));
  const EulumdatFile ldt = parseEulumdat(readFile(dir / "coarse.ldt"), "coarse.ldt");
  CHECK(ldt.cPlaneCount == 12);
  CHECK(ldt.cPlaneStep == 30);
  CHECK(ldt.gammaCount == 19);
  CHECK(ldt.gammaStep == 10);
  std::filesystem::remove_all(dir);
}

TEST_CASE("conversion carries the luminaire's dimensions, wattage and names to the other format") {
  auto dir = test::freshTempDir("photometric-io");
  SUBCASE("IES -> EULUMDAT") {
    // Opening 0.813 × 0.063 ft (width along C90, length along C0), 55.695 W.
    const auto path = test::sharedData("photometry/ies/photompy_LLIA001477-003.ies");
    writePhotometricFile(dir / "a.ldt", readPhotometricFile(path));
    EulumdatFile ldt = parseEulumdat(readFile(dir / "a.ldt"), "a.ldt");
    CHECK(ldt.luminousLength == doctest::Approx(0.063 * 304.8));
    CHECK(ldt.luminousWidth == doctest::Approx(0.813 * 304.8));
    CHECK(ldt.luminaireLength == doctest::Approx(0.063 * 304.8));  // IES knows only the opening
    CHECK(ldt.luminaireWidth == doctest::Approx(0.813 * 304.8));
    CHECK(ldt.luminousHeightC0 == 0.0);
    REQUIRE(ldt.lampSets.size() == 1);
    CHECK(ldt.lampSets[0].wattage == doctest::Approx(55.695));
    CHECK(ldt.lampSets[0].lampType == "Three Excimer lamps tilted in 45 degree position");
    CHECK(ldt.measurementReport == "LLIA001477-003");
    CHECK(ldt.luminaireNumber == "Lumenizer 300 45deg");
    CHECK(ldt.dateUser == "7/23/2021");
  }
  SUBCASE("a round IES opening written the older way (width -d, length 0) is a diameter; converted data keeps no false provenance") {
    // photon-v2_1.ies: width -0.262 m, length 0 (ERCO, Cooper and Lithonia write round openings
    // so). It became a 0 x 262 mm rectangle in EULUMDAT, and came back as width +0.262 m.
    const auto path = test::sharedData("photometry/ies/photon-v2_1.ies");
    writePhotometricFile(dir / "r.ldt", readPhotometricFile(path));
    EulumdatFile ldt = parseEulumdat(readFile(dir / "r.ldt"), "r.ldt");
    CHECK(ldt.luminousLength == doctest::Approx(262.0));
    CHECK(ldt.luminousWidth == 0.0);
    CHECK(ldt.luminaireLength == doctest::Approx(262.0));
    CHECK(ldt.luminaireWidth == 0.0);
    // The IES has no [ISSUEDATE] but LM-63-1995's [DATE], its issue date: the LDT's date field
    // (it read "reflector", then today's date).
    CHECK(ldt.dateUser == "02.12.2004");
    // Nor a [LAMP]: the lamp type is its [LAMPCAT], and fields it lacks are unknown, never the
    // tool's name (its file name, report and number read "reflector").
    REQUIRE(ldt.lampSets.size() == 1);
    CHECK(ldt.lampSets[0].lampType == "TC-F 36W");
    CHECK(ldt.company == "ERCO Leuchten GmbH");
    for (const std::string& field : {ldt.fileName, ldt.measurementReport, ldt.luminaireNumber}) CHECK(field != "reflector");
    writePhotometricFile(dir / "r.ies", readPhotometricFile(dir / "r.ldt"));
    IesFile back = parseIes(readFile(dir / "r.ies"), "r.ies", dir);
    CHECK(back.width == doctest::Approx(-0.262));
    CHECK(back.length == doctest::Approx(-0.262));
    // A converted measurement is not "computed": the test lab is the source's, else unknown.
    CHECK(back.keyword("TESTLAB") == "unknown");
    writePhotometricFile(dir / "self.ies", readPhotometricFile(path));
    CHECK(parseIes(readFile(dir / "self.ies"), "self.ies", dir).keyword("TESTLAB") == "unknown");
  }
  SUBCASE("EULUMDAT -> IES -> EULUMDAT") {
    // A round luminous area (width 0) of 530 mm, 59 mm high; 30.7 W.
    const auto path = test::sharedData("photometry/ldt/eulumdat-luminance_sample_01.ldt");
    const PhotometricFile original = readPhotometricFile(path);
    writePhotometricFile(dir / "a.ies", original);
    const std::string text = readFile(dir / "a.ies");
    IesFile ies = parseIes(text, "a.ies", dir);
    CHECK(ies.unitsType == 2);
    CHECK(ies.width == doctest::Approx(-0.53));  // round: width = length = −diameter
    CHECK(ies.length == doctest::Approx(-0.53));
    CHECK(ies.height == doctest::Approx(0.059));
    CHECK(ies.inputWatts == doctest::Approx(30.7));
    CHECK(ies.keyword("TEST") == "39566");
    CHECK(ies.keyword("LUMCAT") == "sample_01");
    CHECK(ies.keyword("LUMINAIRE") == "sample_01");
    CHECK(ies.keyword("LAMP") == "LED-Modul");
    CHECK(ies.keyword("ISSUEDATE") == "01.11.2025/WI");
    CHECK(text.find("[_MEASUREMENT_REPORT]") == std::string::npos);  // moved, not written twice
    // Back to EULUMDAT: every header field as it was, those IES lacks from its user keywords.
    writePhotometricFile(dir / "b.ldt", readPhotometricFile(dir / "a.ies"));
    EulumdatFile before = parseEulumdat(readFile(path), "before.ldt"), after = parseEulumdat(readFile(dir / "b.ldt"), "b.ldt");
    CHECK(after.typeIndicator == before.typeIndicator);
    CHECK(after.measurementReport == before.measurementReport);
    CHECK(after.luminaireName == before.luminaireName);
    CHECK(after.luminaireNumber == before.luminaireNumber);
    CHECK(after.fileName == before.fileName);
    CHECK(after.dateUser == before.dateUser);
    CHECK(after.luminaireLength == before.luminaireLength);
    CHECK(after.luminaireWidth == before.luminaireWidth);
    CHECK(after.luminaireHeight == before.luminaireHeight);
    CHECK(after.luminousLength == before.luminousLength);
    CHECK(after.luminousWidth == before.luminousWidth);
    CHECK(after.luminousHeightC270 == before.luminousHeightC270);
    CHECK(after.downwardFluxFraction == before.downwardFluxFraction);
    CHECK(after.lightOutputRatio == before.lightOutputRatio);
    REQUIRE(after.lampSets.size() == 1);
    CHECK(after.lampSets[0].lampType == before.lampSets[0].lampType);
    CHECK(after.lampSets[0].colourTemperature == before.lampSets[0].colourTemperature);
    CHECK(after.lampSets[0].wattage == before.lampSets[0].wattage);
    CHECK(after.directRatios == before.directRatios);
  }
  SUBCASE("a rectangular area keeps its sides; the mean height; every lamp set's wattage") {
    PhotometricFile file = readPhotometricFile(test::sharedData("photometry/ldt/eulumdat-ugr_sample_11.ldt"));
    auto set = [&](const std::string& key, const std::string& value) {
      auto found = std::find_if(file.metadata.begin(), file.metadata.end(), [&](const auto& e) { return e.first == key; });
      REQUIRE(found != file.metadata.end());
      found->second = value;
    };
    set("luminous area length/diameter (mm)", "600");
    set("luminous area width (mm)", "300");
    set("luminous area height C0 (mm)", "10");
    set("luminous area height C90 (mm)", "20");
    set("luminous area height C180 (mm)", "10");
    set("luminous area height C270 (mm)", "20");
    set("lamp sets", "2");
    set("lamp set 1 wattage (W)", "40");
    file.metadata.emplace_back("lamp set 2 wattage (W)", "12.5");
    PhotometricFile carried = carryMetadata(file, PhotometricFormat::Ies);
    writePhotometricFile(dir / "r.ies", file);
    IesFile ies = parseIes(readFile(dir / "r.ies"), "r.ies", dir);
    CHECK(ies.length == doctest::Approx(0.6));
    CHECK(ies.width == doctest::Approx(0.3));
    CHECK(ies.height == doctest::Approx(0.015));
    CHECK(ies.inputWatts == doctest::Approx(52.5));
    // A file that already has the other format's facts keeps its own.
    PhotometricFile again = carryMetadata(carried, PhotometricFormat::Ies);
    CHECK(again.metadata.size() == carried.metadata.size());
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("the format comes from the extension, else from the content") {
  auto dir = test::freshTempDir("photometric-io");
  std::filesystem::copy_file(test::sourceDir() / "assets/samples/downlight.cgamma", dir / "noext");
  CHECK(readPhotometricFile(dir / "noext").format == PhotometricFormat::CGamma);
  std::filesystem::copy_file(test::sharedData("photometry/ies/photon-v2_1.ies"), dir / "lamp.txt");
  CHECK(readPhotometricFile(dir / "lamp.txt").format == PhotometricFormat::Ies);
  std::filesystem::copy_file(test::sharedData("photometry/ldt/eulumdat-ugr_sample_11.ldt"), dir / "lum.dat");
  CHECK(readPhotometricFile(dir / "lum.dat").format == PhotometricFormat::Eulumdat);
  // Uppercase extensions count (photon-v2_9.IES).
  CHECK(readPhotometricFile(test::sharedData("photometry/ies/photon-v2_9.IES")).format == PhotometricFormat::Ies);
  CHECK_THROWS_WITH(formatForExtension("x.png"), doctest::Contains("unknown photometric format '.png'"));
  // An output named as a directory, or with no extension (it said "unknown photometric format ''").
  CHECK_THROWS_WITH(formatForExtension(dir), doctest::Contains("is a directory: name a file in it"));
  CHECK_THROWS_WITH(formatForExtension(dir / "result"), doctest::Contains("result: has no extension: name it .cgamma, .ies or .ldt"));
  // A name ending in a separator is no file ("has no extension" said otherwise).
  CHECK_THROWS_WITH(formatForExtension("nowhere/x.ies/"), doctest::Contains("x.ies/: ends in a separator: name a file (.cgamma, .ies or .ldt)"));
  // Neither IES nor .cgamma by its content and no extension that names a format: the EULUMDAT
  // reader's message says why it was read as EULUMDAT.
  std::ofstream(dir / "notes.txt") << "hello\nworld\n";
  CHECK_THROWS_WITH_AS(readPhotometricFile(dir / "notes.txt"),
                       doctest::Contains("(read as EULUMDAT: the extension '.txt' names no format"), InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("UTF-16 files are refused as UTF-16, not as binary data") {
  auto dir = test::freshTempDir("photometric-io");
  // An IES and an EULUMDAT text saved as UTF-16: little endian with its mark, big endian without.
  auto utf16 = [](const std::string& text, bool bigEndian, bool mark) {
    std::string out = mark ? (bigEndian ? "\xFE\xFF" : "\xFF\xFE") : "";
    for (char ch : text) out += bigEndian ? std::string{'\0', ch} : std::string{ch, '\0'};
    return out;
  };
  const std::string ies = test::slurp(test::sharedData("photometry/ies/photon-v2_1.ies"));
  const std::string ldt = test::slurp(test::sharedData("photometry/ldt/eulumdat-luminance_sample_01.ldt"));
  const std::pair<std::string, std::string> files[] = {{"le.ies", utf16(ies, false, true)}, {"be.ies", utf16(ies, true, false)},
                                                       {"le.ldt", utf16(ldt, false, true)}, {"be.ldt", utf16(ldt, true, false)}};
  for (const auto& [name, content] : files) {
    std::ofstream(dir / name, std::ios::binary) << content;
    CHECK_THROWS_WITH_AS(readPhotometricFile(dir / name),
                         ((dir / name).string() + ": UTF-16 text is not supported: save it as ASCII/Latin-1/UTF-8").c_str(),
                         InputError);
  }
  // The readers say so too, at line 1.
  CHECK_THROWS_WITH_AS(parseIes(utf16(ies, false, true), "u.ies", dir), "u.ies:1: UTF-16 text is not supported: save it as ASCII/Latin-1/UTF-8",
                       InputError);
  CHECK_THROWS_WITH_AS(parseEulumdat(utf16(ldt, true, false), "u.ldt"), "u.ldt:1: UTF-16 text is not supported: save it as ASCII/Latin-1/UTF-8",
                       InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("an IES file is written in ASCII, a warning naming each keyword transliterated") {
  auto dir = test::freshTempDir("photometric-io");
  PhotometricFile file = readPhotometricFile(test::sourceDir() / "assets/samples/downlight.cgamma");
  file.manufacturer = "Soci\u00e9t\u00e9 \u00c9clairage";
  file.metadata = {{"LUMINAIRE", "Pendelleuchte \u00d8 30 cm, 5\u00b0"}, {"LAMP", "LED"}, {"note", "\u65e5\u672c"}};
  std::vector<std::string> warnings;
  writePhotometricFile(dir / "out.ies", file, &warnings);
  const std::string text = readFile(dir / "out.ies");
  CHECK(std::none_of(text.begin(), text.end(), [](char ch) { return static_cast<unsigned char>(ch) >= 0x80; }));
  CHECK(text.find("[MANUFAC] Societe Eclairage\r\n") != std::string::npos);
  CHECK(text.find("[LUMINAIRE] Pendelleuchte O 30 cm, 5deg\r\n") != std::string::npos);
  CHECK(text.find("[_NOTE] ??\r\n") != std::string::npos);
  CHECK(warnings == std::vector<std::string>{"[MANUFAC] written in ASCII, as LM-63 files are: 'Societe Eclairage'",
                                             "[LUMINAIRE] written in ASCII, as LM-63 files are: 'Pendelleuchte O 30 cm, 5deg'",
                                             "[_NOTE] written in ASCII, as LM-63 files are: '?" "?'"});
  // EULUMDAT stays Latin-1, its standard's encoding: the same text there keeps its accents.
  writePhotometricFile(dir / "out.ldt", file);
  CHECK(readFile(dir / "out.ldt").rfind("Soci\xe9t\xe9 \xc9" "clairage\r\n", 0) == 0);
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad files are refused with the file named, and a failed write spoils nothing") {
  auto dir = test::freshTempDir("photometric-io");
  std::ofstream(dir / "empty.ies").close();
  CHECK_THROWS_WITH_AS(readPhotometricFile(dir / "empty.ies"), doctest::Contains("empty.ies: empty file"), InputError);
  {
    std::ofstream out(dir / "garbage.ldt", std::ios::binary);
    for (int k = 0; k < 4096; ++k) out.put(static_cast<char>((k * 7919) % 256));
  }
  CHECK_THROWS_WITH_AS(readPhotometricFile(dir / "garbage.ldt"), doctest::Contains("garbage.ldt"), InputError);
  CHECK_THROWS_WITH_AS(readPhotometricFile(dir / "missing.ies"), doctest::Contains("no such file"), InputError);

  PhotometricFile file = readPhotometricFile(test::sourceDir() / "assets/samples/downlight.cgamma");
  writePhotometricFile(dir / "keep.ies", file);
  std::string before = readFile(dir / "keep.ies");
  CHECK_THROWS_AS(writePhotometricFile(dir / "nodir" / "x.ies", file), InputError);
  CHECK_THROWS_AS(writePhotometricFile(dir / "keep.png", file), InputError);
  CHECK(readFile(dir / "keep.ies") == before);
  std::filesystem::remove_all(dir);
}

TEST_CASE("writePhotometricFile names what an EULUMDAT or IES file's text could not hold") {
  auto dir = test::freshTempDir("photometric-io");
  PhotometricFile file = readPhotometricFile(test::sharedData("photometry/ldt/photometric-viewer_no_symmetry.ldt"));
  file.luminaireName = "Leuchte \u2014 " + std::string(80, 'x');  // a dash Latin-1 lacks; 91 characters
  std::vector<std::string> warnings;
  writePhotometricFile(dir / "a.ldt", file, &warnings);
  REQUIRE(warnings.size() == 2);
  CHECK(warnings[0].find("EULUMDAT holds 78 characters in a text field: the luminaire name") == 0);
  CHECK(warnings[1].find("EULUMDAT text is Latin-1: the luminaire name written with '?' for 1 character") == 0);
  CHECK(readFile(dir / "a.ldt").find("Leuchte ? xxx") != std::string::npos);
  warnings.clear();
  writePhotometricFile(dir / "a.ies", file, &warnings);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("[LUMINAIRE] written in ASCII, as LM-63 files are: 'Leuchte - xxx") == 0);
  warnings.clear();
  writePhotometricFile(dir / "a.cgamma", file, &warnings);
  CHECK(warnings.empty());
  // Text each format holds as it is: nothing said.
  file.luminaireName = "Leuchte 1";
  writePhotometricFile(dir / "b.ldt", file, &warnings);
  writePhotometricFile(dir / "b.ies", file, &warnings);
  CHECK(warnings.empty());
  std::filesystem::remove_all(dir);
}
