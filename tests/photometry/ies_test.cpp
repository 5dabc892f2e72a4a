#include "photometry/ies.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/file_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

std::filesystem::path iesPath(const std::string& name) {
  return test::sharedData("photometry/ies/" + name);
}

IesFile readShared(const std::string& name) {
  std::filesystem::path path = iesPath(name);
  return parseIes(readFile(path), path.string(), path.parent_path());
}

// The keywords LM-63-2002 defines.
const std::set<std::string> kLm63_2002Keywords = {
    "TEST",         "TESTLAB",   "TESTDATE",      "NEARFIELD",    "MANUFAC",   "LUMCAT",    "LUMINAIRE",
    "LAMPCAT",      "LAMP",      "BALLAST",       "BALLASTCAT",   "MAINTCAT",  "DISTRIBUTION", "FLASHAREA",
    "COLORCONSTANT", "LAMPPOSITION", "ISSUEDATE", "OTHER",        "SEARCH",    "MORE"};

PhotometricFile readSharedCommon(const std::string& name) {
  return toPhotometricFile(readShared(name), iesPath(name).string());
}

IesFile parseText(std::string_view text, const std::filesystem::path& base = "/nonexistent") {
  return parseIes(text, "test.ies", base);
}

PhotometricFile commonFromText(std::string_view text) {
  return toPhotometricFile(parseText(text), "test.ies");
}

double rawMax(const IesFile& ies) {
  return *std::max_element(ies.candela.begin(), ies.candela.end());
}

std::string metadataValue(const PhotometricFile& file, std::string_view key) {
  for (const auto& [name, value] : file.metadata)
    if (name == key) return value;
  return "<absent>";
}

// The value of plane C (degrees) at γ index j; a one-plane matrix answers for every C.
double valueAtPlane(const CGammaMatrix& m, double cDeg, std::size_t gammaIndex) {
  if (m.cCount() == 1) return m.at(0, gammaIndex);
  double c = wrapDegrees360(cDeg);
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    if (std::abs(m.cAngles[i] - c) < 1e-6 || std::abs(m.cAngles[i] - c + 360.0) < 1e-6)
      return m.at(i, gammaIndex);
  }
  FAIL("no C plane at " << cDeg << " in " << m.toString());
  return 0.0;
}

bool relativelyClose(double a, double b, double tolerance) {
  return std::abs(a - b) <= tolerance * std::max(std::abs(a), std::abs(b));
}

// Header facts from SOURCES.md (and the files themselves), one row per shared file.
struct SharedFacts {
  const char* name;
  const char* version;
  int lamps;
  double lumensPerLamp, multiplier;
  std::size_t nV;
  double vFirst, vLast;
  std::size_t nH;
  double hFirst, hLast;
  int type, units;
  double width, length, height, inputWatts;
  double maxCandela;  // raw maximum × multiplier
};

const SharedFacts kSharedFiles[] = {
    {"photon-v2_1.ies", "LM-63-1995", 1, 2700, 1, 19, 0, 90, 7, 0, 90, 1, 2, -0.262, 0, 0, 39, 480.5},
    {"photon-v2_7.ies", "LM-63-1995", 1, 4450, 1, 37, 0, 180, 7, 0, 90, 1, 2, 1.15, 0.045, 0, 61, 1057.8},
    {"photon-v2_9.IES", "IESNA91", 1, 5000, 1, 29, 0, 90, 1, 0, 0, 1, 1, -0.667, 0, 0, 94, 573},
    {"photon-v2_L1768-65BR30FL_FL55.ies", "LM-63-1995", 1, 635, 0.1, 73, 0, 180, 9, 0, 180, 1, 1, -0.42, 0, 0,
     69, 581.3},
    {"radiance_examp1.ies", "IESNA95", 2, 2900, 1, 73, 0, 180, 5, 0, 90, 1, 1, 0.85, 4.04, 0.292, 63.7,
     1065.2},
    {"luxcore_ASA_15M_R2.ies", "LM-63-2002", 1, 13000, 1, 37, 0, 90, 73, 0, 180, 1, 1, 1.24, 1.24, 0, 185,
     6019},
    {"photompy_sample_A.ies", "LM-63-2002", 1, -1, 1.32, 37, 0, 180, 17, 0, 360, 1, 1, 0.05, 0.05, 0, 12.6,
     114 * 1.32},
    {"photompy_LLIA001477-003.ies", "LM-63-2002", 1, -1, 1, 361, 0, 180, 9, 0, 180, 1, 1, 0.813, 0.063, 0,
     55.695, 33.25},
    {"photompy_type_b_symmetric.ies", "LM-63-2019", 1, -1, 1, 5, 0, 90, 5, 0, 90, 2, 1, 0.3, 0.4, 0, 100,
     25000},
    {"photompy_type_b_full.ies", "LM-63-2019", 1, -1, 1, 5, -90, 90, 5, 0, 90, 2, 1, 0.5, 0.6, 0, 200, 25000},
    {"photompy_tilt_include_v19.ies", "LM-63-2019", 1, -1, 1, 5, 0, 90, 3, 0, 90, 1, 2, 0.5, 0.6, 0, 400,
     10000},
    {"eulumdat-rs_ABSOLUTE_LED.ies", "LM-63-2002", 1, -1, 1, 19, 0, 90, 37, 0, 360, 1, 2, 0.2, 0.2, 0.1, 25,
     3500},
};

// The type C files, with the symmetry their horizontal range stands for and the number of C
// planes after expansion.
struct TypeCExpansion {
  const char* name;
  CSymmetry symmetry;
  std::size_t fullCCount;
};
const TypeCExpansion kTypeCFiles[] = {
    {"photon-v2_1.ies", CSymmetry::Quadrant, 24},
    {"photon-v2_7.ies", CSymmetry::Quadrant, 24},
    {"photon-v2_9.IES", CSymmetry::Rotational, 1},
    {"photon-v2_L1768-65BR30FL_FL55.ies", CSymmetry::BilateralC0C180, 16},
    {"radiance_examp1.ies", CSymmetry::Quadrant, 16},
    {"luxcore_ASA_15M_R2.ies", CSymmetry::BilateralC0C180, 144},
    {"photompy_sample_A.ies", CSymmetry::None, 16},
    {"photompy_LLIA001477-003.ies", CSymmetry::BilateralC0C180, 16},
    {"photompy_tilt_include_v19.ies", CSymmetry::Quadrant, 8},
    {"eulumdat-rs_ABSOLUTE_LED.ies", CSymmetry::None, 36},
};

// A small valid file; the malformed cases below change one thing in it. Line numbers:
// 1 version, 2-3 keywords, 4 TILT, 5-6 numeric header, 7 vertical, 8 horizontal, 9-10 candela.
const std::string kValidLines[] = {
    "IESNA:LM-63-2002", "[TEST] t", "[MANUFAC] m", "TILT=NONE", "1 1000 1 3 2 1 2 0 0 0",
    "1 1 10",           "0 45 90",  "0 90",        "100 80 0",  "100 70 0"};

// The valid file with line `lineNumber` (1-based) replaced; an empty replacement drops it.
std::string validWith(std::size_t lineNumber = 0, const std::string& replacement = "", bool drop = false) {
  std::string text;
  for (std::size_t k = 0; k < std::size(kValidLines); ++k) {
    if (k + 1 == lineNumber) {
      if (!drop) text += replacement + "\n";
    } else {
      text += kValidLines[k] + "\n";
    }
  }
  return text;
}

// Builds a full matrix on a 15° × 5° grid from intensity(C, γ) in candela.
template <typename Intensity>
CGammaMatrix gridMatrix(Intensity intensity, double cOffset = 0.0) {
  CGammaMatrix m = makeGridMatrix(24, 37);
  for (double& c : m.cAngles) c += cOffset;
  for (std::size_t i = 0; i < m.cCount(); ++i)
    for (std::size_t j = 0; j < m.gammaCount(); ++j) m.at(i, j) = intensity(m.cAngles[i], m.gammaAngles[j]);
  return m;
}

std::vector<std::string> linesOf(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find("\r\n", start);
    if (end == std::string::npos) end = text.size();
    lines.push_back(text.substr(start, end - start));
    start = end + 2;
  }
  return lines;
}

}  // namespace

TEST_SUITE("ies") {
  TEST_CASE("every shared IES file has the header facts SOURCES.md lists") {
    std::set<std::string> listed;
    for (const SharedFacts& facts : kSharedFiles) listed.insert(facts.name);
    for (const auto& entry : std::filesystem::directory_iterator(test::sharedData("photometry/ies"))) {
      INFO(entry.path().filename().string());
      CHECK(listed.count(entry.path().filename().string()) == 1);
    }

    for (const SharedFacts& facts : kSharedFiles) {
      INFO(facts.name);
      IesFile ies = readShared(facts.name);
      CHECK(ies.version == facts.version);
      CHECK(ies.lampCount == facts.lamps);
      CHECK(ies.lumensPerLamp == doctest::Approx(facts.lumensPerLamp));
      CHECK(ies.candelaMultiplier == doctest::Approx(facts.multiplier));
      REQUIRE(ies.verticalAngles.size() == facts.nV);
      CHECK(ies.verticalAngles.front() == facts.vFirst);
      CHECK(ies.verticalAngles.back() == facts.vLast);
      REQUIRE(ies.horizontalAngles.size() == facts.nH);
      CHECK(ies.horizontalAngles.front() == facts.hFirst);
      CHECK(ies.horizontalAngles.back() == facts.hLast);
      CHECK(ies.candela.size() == facts.nV * facts.nH);
      CHECK(ies.photometricType == facts.type);
      CHECK(ies.unitsType == facts.units);
      CHECK(ies.width == doctest::Approx(facts.width));
      CHECK(ies.length == doctest::Approx(facts.length));
      CHECK(ies.height == doctest::Approx(facts.height));
      CHECK(ies.inputWatts == doctest::Approx(facts.inputWatts));
      CHECK(ies.ballastFactor == 1.0);
      CHECK(rawMax(ies) * ies.candelaMultiplier == doctest::Approx(facts.maxCandela));
      CHECK(ies.tilt.kind ==
            (std::string(facts.name) == "photompy_tilt_include_v19.ies" ? "INCLUDE" : "NONE"));
      if (facts.type == 1) {
        PhotometricFile file = toPhotometricFile(ies, facts.name);
        CHECK(file.format == PhotometricFormat::Ies);
        CHECK(file.version == facts.version);
        CHECK(peakIntensity(file.matrix).value == doctest::Approx(facts.maxCandela));
        CHECK(file.lampCount == facts.lamps);
        CHECK(file.multiplier == doctest::Approx(facts.multiplier));
        CHECK(file.absolutePhotometry == (facts.lumensPerLamp == -1));
        if (facts.lumensPerLamp > 0) {
          REQUIRE(file.lampLumens.has_value());
          CHECK(*file.lampLumens == doctest::Approx(facts.lamps * facts.lumensPerLamp));
        } else {
          CHECK_FALSE(file.lampLumens.has_value());
        }
        CHECK(file.storedCCount == facts.nH);
        CHECK(file.storedGammaCount == facts.nV);
        CHECK(file.storedCFirst == facts.hFirst);
        CHECK(file.storedCLast == facts.hLast);
        CHECK(file.storedGammaFirst == facts.vFirst);
        CHECK(file.storedGammaLast == facts.vLast);
        CHECK(metadataValue(file, "units") == (facts.units == 1 ? "feet" : "metres"));
        const double metres = facts.units == 1 ? 0.3048 : 1.0;
        CHECK(std::stod(metadataValue(file, "width (m)")) == doctest::Approx(facts.width * metres));
        CHECK(std::stod(metadataValue(file, "length (m)")) == doctest::Approx(facts.length * metres));
        CHECK(std::stod(metadataValue(file, "input watts (W)")) == doctest::Approx(facts.inputWatts));
      }
    }
  }

  TEST_CASE("Photon-v2's checks of 1.ies, 7.ies and L1768 hold on the raw arrays") {
    IesFile one = readShared("photon-v2_1.ies");
    CHECK(one.firstLine == "IESNA:LM-63-1995");
    CHECK(one.keyword("TEST") == "3310_1 BY: ERCO / LUM650");
    CHECK(one.keyword("MANUFAC") == "ERCO Leuchten GmbH");
    CHECK(one.keyword("LUMCAT") == "83479000");
    CHECK(one.keyword("LAMPCAT") == "TC-F 36W");
    CHECK(one.keyword("DATE") == "02.12.2004");  // written "[DATE]02.12.2004", no space
    const std::size_t last1H = one.horizontalAngles.size() - 1, last1V = one.verticalAngles.size() - 1;
    CHECK(one.rawCandela(0, 0) == doctest::Approx(197.8));
    CHECK(one.rawCandela(0, 1) == doctest::Approx(213.8));
    CHECK(one.rawCandela(0, 2) == doctest::Approx(275.2));
    CHECK(one.rawCandela(0, last1V) == doctest::Approx(1.1));
    CHECK(one.rawCandela(2, 2) == doctest::Approx(250.0));
    CHECK(one.rawCandela(2, 5) == doctest::Approx(412.3));
    CHECK(one.rawCandela(last1H, 1) == doctest::Approx(197.4));
    CHECK(one.rawCandela(last1H, 3) == doctest::Approx(193.2));
    CHECK(one.rawCandela(last1H, last1V) == doctest::Approx(0.0));
    PhotometricFile oneCommon = toPhotometricFile(one, "1.ies");
    CHECK(oneCommon.manufacturer == "ERCO Leuchten GmbH");
    CHECK(oneCommon.luminaireName == "Panarc Corridor luminaire");

    IesFile seven = readShared("photon-v2_7.ies");
    const std::size_t last7V = seven.verticalAngles.size() - 1;
    for (std::size_t v = 0; v < 3; ++v) CHECK(seven.rawCandela(0, v) == 0.0);
    for (std::size_t h : {std::size_t{0}, std::size_t{2}, seven.horizontalAngles.size() - 1})
      CHECK(seven.rawCandela(h, last7V) == doctest::Approx(1054.2));

    IesFile l1768 = readShared("photon-v2_L1768-65BR30FL_FL55.ies");
    CHECK(l1768.candelaMultiplier == doctest::Approx(0.1));
    const std::size_t lastLH = l1768.horizontalAngles.size() - 1, lastLV = l1768.verticalAngles.size() - 1;
    CHECK(l1768.rawCandela(0, 0) == 5453);
    CHECK(l1768.rawCandela(0, 1) == 5669);
    CHECK(l1768.rawCandela(0, 2) == 5798);
    CHECK(l1768.rawCandela(2, 2) == 5640);
    CHECK(l1768.rawCandela(2, 5) == 5084);
    CHECK(l1768.rawCandela(lastLH, 1) == 5178);
    CHECK(l1768.rawCandela(lastLH, 3) == 4400);
    CHECK(l1768.rawCandela(lastLH, lastLV) == 0);
    // [LUMINAIRE] continues on a [MORE] line.
    CHECK(l1768.keyword("LUMINAIRE") == "HALO 5 IN SCOOP WALL WASHER IN VERTICAL POSITION");
    // The common view applies the multiplier: 5453 raw × 0.1.
    PhotometricFile l1768Common = toPhotometricFile(l1768, "L1768.ies");
    CHECK(l1768Common.matrix.at(0, 0) == doctest::Approx(545.3));
    CHECK(l1768Common.luminaireName == "HALO 5 IN SCOOP WALL WASHER IN VERTICAL POSITION");
  }

  TEST_CASE("the other headers: IESNA91, IESNA95 with an SCCSid line, [MORE] runs, 2002 keywords") {
    IesFile nine = readShared("photon-v2_9.IES");
    CHECK(nine.firstLine == "IESNA91");
    CHECK(nine.warnings.empty());
    CHECK(nine.keyword("OTHER") == "Version: 7/1/97 - 12:00:00");
    CHECK(nine.keyword("MANUFAC") == "LITHONIA ARCHITECTURAL OUTDOOR");

    IesFile examp1 = readShared("radiance_examp1.ies");
    CHECK(examp1.firstLine == "IESNA95");
    REQUIRE(examp1.freeTextLines.size() == 1);
    CHECK(examp1.freeTextLines[0] == "SCCSid \"@(#)examp1.ies 1.2 4/27/95 LBL\"");
    CHECK(examp1.keyword("BALL") == "");  // an empty keyword is still a keyword
    CHECK(examp1.keyword("WATT") == "63.7");
    CHECK_FALSE(examp1.warnings.empty());  // the non-standard first line is reported, not refused
    PhotometricFile examp1Common = toPhotometricFile(examp1, "examp1.ies");
    CHECK(metadataValue(examp1Common, "header line") == examp1.freeTextLines[0]);
    CHECK(metadataValue(examp1Common, "ballast-lamp photometric factor") == "1");
    CHECK(*examp1Common.lampLumens == doctest::Approx(5800));
    CHECK(std::stod(metadataValue(examp1Common, "height (m)")) == doctest::Approx(0.292 * 0.3048));

    IesFile asa = readShared("luxcore_ASA_15M_R2.ies");
    CHECK(asa.keyword("LAMP") ==
          "ONE 150-WATT CLEAR ED23.5 CERAMIC METAL HALIDE PULSE START, HORIZONTAL POS.");
    CHECK(asa.keyword("_LAMPLUMENS") == "13000");
    CHECK(asa.keyword("TESTLAB") == "ACUITY BRANDS LIGHTING CONYERS LAB");
    CHECK(asa.keywords.size() == 21);

    IesFile llia = readShared("photompy_LLIA001477-003.ies");
    CHECK(llia.keyword("LUMINAIRE") ==
          "Molded plastic housing with internal fan and unmarked control circuit");
    int others = 0;
    for (const auto& [key, value] : llia.keywords) others += key == "OTHER";
    CHECK(others == 3);
    CHECK(llia.keywords.back().first == "_RADIATIONTYPE");
    CHECK(llia.keyword("_INTENSITYUNITS") == "mW/sr");
  }

  TEST_CASE("photompy: sample_A's future-use field, TAB and multiplier") {
    IesFile sample = readShared("photompy_sample_A.ies");
    CHECK(sample.tilt.kind == "NONE");
    CHECK(sample.futureUse == 1.0);
    CHECK(sample.keyword("_TOTALLUMINAIRELUMENS") == "91.6");
    // "[OTHER] 120.05 VAC, 191.0 mA, 12.60 W, 0.549 PF<TAB>": the TAB is trailing white space.
    CHECK(sample.keyword("OTHER") == "120.05 VAC, 191.0 mA, 12.60 W, 0.549 PF");
    PhotometricFile file = toPhotometricFile(sample, "sample_A.ies");
    CHECK(metadataValue(file, "future use") == "1");
    CHECK(metadataValue(file, "tilt") == "NONE");
    CHECK(file.matrix.at(0, 0) == doctest::Approx(114 * 1.32));
    CHECK(file.warnings.empty());  // the 360° plane repeats the 0° plane exactly
  }

  TEST_CASE("photompy: type B files parse with a quadrant horizontal range and are refused as C-gamma") {
    for (const char* name : {"photompy_type_b_symmetric.ies", "photompy_type_b_full.ies"}) {
      INFO(name);
      IesFile ies = readShared(name);
      CHECK(ies.photometricType == 2);
      CHECK(horizontalSymmetry(ies) == CSymmetry::Quadrant);
      CHECK(ies.horizontalAngles.front() == 0);
      CHECK(ies.horizontalAngles.back() == 90);
      CHECK(describeFileGenerationType(ies.futureUse) == "undefined");
      CHECK(ies.keyword("FILEGENINFO").has_value());
      CHECK_THROWS_AS(toPhotometricFile(ies, name), InputError);
      CHECK_THROWS_WITH(
          toPhotometricFile(ies, name),
          doctest::Contains((std::string(name) + ":12: photometric type B (2) is not supported").c_str()));
      CHECK_THROWS_WITH(toPhotometricFile(ies, name), doctest::Contains("this tool reads type C only"));
    }
    IesFile full = readShared("photompy_type_b_full.ies");
    CHECK(full.verticalAngles.front() == -90);
    CHECK(full.verticalAngles.back() == 90);
    IesFile symmetric = readShared("photompy_type_b_symmetric.ies");
    CHECK(symmetric.verticalAngles.front() == 0);
    CHECK(symmetric.rawCandela(0, 0) == 25000);
  }

  TEST_CASE("photompy: TILT=INCLUDE table and the LM-63-2019 file generation type") {
    IesFile tilt = readShared("photompy_tilt_include_v19.ies");
    CHECK(tilt.tilt.kind == "INCLUDE");
    CHECK(tilt.tilt.lampGeometry == 1);
    REQUIRE(tilt.tilt.angles.size() == 7);
    CHECK(tilt.tilt.angles.front() == 0);
    CHECK(tilt.tilt.angles.back() == 90);
    REQUIRE(tilt.tilt.factors.size() == 7);
    CHECK(tilt.tilt.factors.front() == 1.0);
    CHECK(tilt.tilt.factors.back() == 0.75);
    CHECK(tilt.dataStartLine == 16);
    CHECK(tilt.futureUse == 1.1);
    PhotometricFile file = toPhotometricFile(tilt, "tilt.ies");
    CHECK(metadataValue(file, "file generation type") == "1.10000 (test at an accredited lab)");
    CHECK(metadataValue(file, "tilt") == "INCLUDE");
    REQUIRE(file.warnings.size() == 1);
    CHECK(file.warnings[0].find("not applied") != std::string::npos);
    CHECK(file.luminaireName == "Test fixture with tilt-sensitive lamp");

    // LM-63-2019 Table 2, all ten values (SOURCES.md quotes photompy's test reading the digits as
    // flags, 1.01000 "simulated" and 1.00010 "interpolated": the standard's table says otherwise,
    // as eulumdat-rs encodes it).
    CHECK(describeFileGenerationType(1.00001) == "undefined");
    CHECK(describeFileGenerationType(1.00010) == "computer simulation");
    CHECK(describeFileGenerationType(1.00000) == "test at an unaccredited lab");
    CHECK(describeFileGenerationType(1.00100) == "test at an unaccredited lab, lumen scaled");
    CHECK(describeFileGenerationType(1.01000) == "test at an unaccredited lab, interpolated angle set");
    CHECK(describeFileGenerationType(1.01100) == "test at an unaccredited lab, interpolated angle set, lumen scaled");
    CHECK(describeFileGenerationType(1.10000) == "test at an accredited lab");
    CHECK(describeFileGenerationType(1.10100) == "test at an accredited lab, lumen scaled");
    CHECK(describeFileGenerationType(1.11000) == "test at an accredited lab, interpolated angle set");
    CHECK(describeFileGenerationType(1.11100) == "test at an accredited lab, interpolated angle set, lumen scaled");
    // Not in the table: digits that are not one of its combinations, or not a whole 10^-5.
    CHECK(describeFileGenerationType(1.00011) == "unrecognised");
    CHECK(describeFileGenerationType(1.10011) == "unrecognised");
    CHECK(describeFileGenerationType(1.000105) == "unrecognised");
    CHECK(describeFileGenerationType(0.99999) == "unrecognised");
    CHECK(describeFileGenerationType(2.0) == "unrecognised");
  }

  TEST_CASE("expanding each horizontal range gives a full C range with the range's symmetry") {
    for (const TypeCExpansion& expected : kTypeCFiles) {
      INFO(expected.name);
      IesFile ies = readShared(expected.name);
      PhotometricFile file = toPhotometricFile(ies, expected.name);
      const CGammaMatrix& m = file.matrix;
      CHECK(file.symmetry == expected.symmetry);
      REQUIRE(m.cCount() == expected.fullCCount);
      CHECK(m.cAngles.front() == 0.0);
      CHECK(m.gammaAngles == ies.verticalAngles);
      if (m.cCount() > 1) {
        // Evenly spaced over the whole circle: the last plane is one step short of 360°.
        CHECK(m.cAngles.back() == doctest::Approx(360.0 - 360.0 / static_cast<double>(m.cCount())));
      }
      // Every stored plane holds raw × multiplier (ballast factor 1 in every shared file).
      for (std::size_t h = 0; h < ies.horizontalAngles.size(); ++h)
        for (std::size_t v = 0; v < ies.verticalAngles.size(); ++v)
          CHECK(valueAtPlane(m, ies.horizontalAngles[h], v) ==
                doctest::Approx(ies.rawCandela(h, v) * ies.candelaMultiplier));
      // Mirrored planes equal their stored planes.
      for (std::size_t i = 0; i < m.cCount(); ++i) {
        const double c = m.cAngles[i];
        for (std::size_t j = 0; j < m.gammaCount(); ++j) {
          const double value = m.at(i, j);
          switch (expected.symmetry) {
            case CSymmetry::BilateralC0C180:
              CHECK(valueAtPlane(m, 360.0 - c, j) == value);
              break;
            case CSymmetry::Quadrant:
              CHECK(valueAtPlane(m, 180.0 - c, j) == value);
              CHECK(valueAtPlane(m, 180.0 + c, j) == value);
              CHECK(valueAtPlane(m, 360.0 - c, j) == value);
              break;
            default:
              break;
          }
        }
      }
    }
    // The L1768 case spelled out: I(360 − C) = I(C), e.g. C = 337.5 holds the C = 22.5 plane.
    PhotometricFile l1768 = readSharedCommon("photon-v2_L1768-65BR30FL_FL55.ies");
    CHECK(valueAtPlane(l1768.matrix, 337.5, 2) == doctest::Approx(5757 * 0.1));
  }

  TEST_CASE("BilateralC90C270 and open 0-to-more-than-180 ranges expand; other ranges are refused") {
    const std::string header = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n";
    PhotometricFile c90 = commonFromText(header +
                                         "1 -1 1 2 3 1 2 0 0 0\n1 1 0\n"
                                         "0 90\n90 180 270\n10 1\n20 2\n30 3\n");
    CHECK(c90.symmetry == CSymmetry::BilateralC90C270);
    CHECK(c90.matrix.cAngles == std::vector<double>{0, 90, 180, 270});
    CHECK(valueAtPlane(c90.matrix, 0, 0) == 20);  // I(C) = I(180 − C)
    CHECK(valueAtPlane(c90.matrix, 270, 0) == 30);

    PhotometricFile open =
        commonFromText(header + "1 -1 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n0 120 240\n1 1\n2 2\n3 3\n");
    CHECK(open.symmetry == CSymmetry::None);
    CHECK(open.matrix.cAngles == std::vector<double>{0, 120, 240});
    CHECK(open.warnings.empty());  // (0, 120, 240: the circle in steps of 120, its 360 left out)

    // Ranges LM-63 does not name are read as given, with a warning naming the line (unsaid before).
    PhotometricFile shortCircle =
        commonFromText(header + "1 -1 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n0 100 200\n1 1\n2 2\n3 3\n");
    CHECK(shortCircle.matrix.cAngles == std::vector<double>{0, 100, 200});
    REQUIRE(shortCircle.warnings.size() == 1);
    CHECK(shortCircle.warnings[0].find("line 7: horizontal angles 0..200 end short of 360") != std::string::npos);
    PhotometricFile oddGamma = commonFromText(header + "1 -1 1 3 1 1 2 0 0 0\n1 1 0\n10 55 100\n0\n1 1 1\n");
    REQUIRE(oddGamma.warnings.size() == 1);
    CHECK(oddGamma.warnings[0].find("line 6: vertical angles 10..100 are not an LM-63 type C range (0..90, 90..180 or 0..180)") !=
          std::string::npos);
    PhotometricFile oneRow = commonFromText(header + "1 -1 1 1 1 1 2 0 0 0\n1 1 0\n90\n0\n1\n");
    REQUIRE(oneRow.warnings.size() == 1);  // (a single row at the horizon is no LM-63 range either)
    CHECK(oneRow.warnings[0].find("vertical angles 90..90 are not an LM-63 type C range") != std::string::npos);
    for (const char* gamma : {"0 45 90", "90 135 180", "0 90 180"}) {
      CAPTURE(gamma);
      CHECK(commonFromText(header + "1 -1 1 3 1 1 2 0 0 0\n1 1 0\n" + gamma + "\n0\n1 1 1\n").warnings.empty());
    }

    PhotometricFile differing360 =
        commonFromText(header + "1 -1 1 2 3 1 2 0 0 0\n1 1 0\n0 90\n0 180 360\n1 1\n2 2\n3 3\n");
    CHECK(differing360.matrix.cAngles == std::vector<double>{0, 180});
    REQUIRE(differing360.warnings.size() == 1);
    CHECK(differing360.warnings[0].find("360 degree plane differs") != std::string::npos);

    CHECK_THROWS_WITH(
        commonFromText(validWith(8, "0 120")),
        doctest::Contains("test.ies:8: horizontal angles 0..120 are not an LM-63 type C range"));
    CHECK_THROWS_WITH(commonFromText(header + "1 -1 1 2 1 1 2 0 0 0\n1 1 0\n0 90\n45\n1 1\n"),
                      doctest::Contains("test.ies:7: horizontal angles 45..45"));
    CHECK_THROWS_WITH(commonFromText(header + "1 -1 1 2 2 1 2 0 0 0\n1 1 0\n0 90\n45 135\n1 1\n1 1\n"),
                      doctest::Contains("test.ies:7: horizontal angles 45..135"));
  }

  TEST_CASE("the matrix is raw x candela multiplier x ballast factor") {
    PhotometricFile file = commonFromText(validWith(5, "1 1000 2 3 2 1 2 0 0 0") + "");
    CHECK(file.matrix.at(0, 0) == doctest::Approx(200));
    PhotometricFile withBallast = commonFromText(
        "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n1 1000 2 3 2 1 2 0 0 0\n0.9 1 10\n0 45 90\n0 90\n100 80 "
        "0\n100 70 0\n");
    CHECK(withBallast.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9));
    CHECK(withBallast.matrix.at(0, 1) == doctest::Approx(80 * 2 * 0.9));
    CHECK(*withBallast.multiplier == 2);
    CHECK(metadataValue(withBallast, "ballast factor") == "0.9");
    CHECK(*withBallast.lampLumens == 1000);
  }

  TEST_CASE("LM-63-1986/1991 multiply the candela by the ballast-lamp photometric factor; later revisions do not") {
    // LM-63-1986 and 1991: every candela value × the factor; LM-63-1995 made the field "future
    // use" (1). The factor was read and shown but never applied, without a word.
    const std::string body = "TILT=NONE\n1 1000 2 3 1 1 2 0 0 0\n0.9 0.5 10\n0 45 90\n0\n100 80 0\n";
    for (const std::string& version : {std::string("IESNA91\n[TEST] t\n"), std::string("IESNA:LM-63-1991\n[TEST] t\n"),
                                       std::string("Acme labels\n")}) {
      INFO(version);
      PhotometricFile file = commonFromText(version + body);
      CHECK(file.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9 * 0.5));
      CHECK(file.matrix.at(0, 1) == doctest::Approx(80 * 2 * 0.9 * 0.5));
      REQUIRE(file.warnings.size() == 1);
      const int line = version == "Acme labels\n" ? 4 : 5;
      CHECK(file.warnings[0] == "line " + std::to_string(line) +
                                    ": ballast-lamp photometric factor 0.5 is applied, as " + file.version +
                                    " says: every candela value is multiplied by it");
    }
    PhotometricFile unit = commonFromText("IESNA91\n[TEST] t\n" + body.substr(0, body.find("0.9 0.5")) + "1 1 10" +
                                          body.substr(body.find(" 10\n") + 3));
    CHECK(unit.matrix.at(0, 0) == doctest::Approx(200));
    CHECK(unit.warnings.empty());
    // LM-63-1995 (and IESNA95, read like it): reserved, not applied, said when it is not 1.
    PhotometricFile later = commonFromText("IESNA:LM-63-1995\n[TEST] t\n" + body);
    CHECK(later.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9));
    REQUIRE(later.warnings.size() == 1);
    CHECK(later.warnings[0] ==
          "line 5: ballast-lamp photometric factor 0.5 is not applied: LM-63-1995 reserves the field (future use, 1)");
    PhotometricFile ninetyFive = commonFromText("IESNA95\n[TEST] t\n" + body);
    CHECK(ninetyFive.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9));
    CHECK(ninetyFive.warnings.back() ==
          "line 5: ballast-lamp photometric factor 0.5 is not applied: LM-63-1995 reserves the field (future use, 1), and this "
          "IESNA95 file is read as LM-63-1995");
    // A first line naming LM-63-1986 (whose files have none) is read as it says: applied, no
    // "read as LM-63-2002" beside it.
    PhotometricFile named86 = commonFromText("IESNA:LM-63-1986\n[TEST] t\n" + body);
    CHECK(named86.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9 * 0.5));
    REQUIRE(named86.warnings.size() == 1);
    CHECK(named86.warnings[0].find("is applied, as LM-63-1986 says") != std::string::npos);
    // LM-63-2002's future use: as written, no warning.
    PhotometricFile modern = commonFromText("IESNA:LM-63-2002\n[TEST] t\n" + body);
    CHECK(modern.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9));
    CHECK(modern.warnings.empty());
    // A factor that is not positive darkens nothing: not applied, said.
    PhotometricFile zero = commonFromText("IESNA91\n[TEST] t\n" + body.substr(0, body.find("0.9 0.5")) + "0.9 0 10" +
                                          body.substr(body.find(" 10\n") + 3));
    CHECK(zero.matrix.at(0, 0) == doctest::Approx(100 * 2 * 0.9));
    REQUIRE(zero.warnings.size() == 1);
    CHECK(zero.warnings[0] == "line 5: ballast-lamp photometric factor 0 is not applied: it must be positive");
  }

  TEST_CASE(
      "numbers may be separated by commas and wrap across lines anywhere; LM-63-1986 has no first line") {
    IesFile wrapped = parseText(
        "IES:LM-63-2019\n[TEST] t\nTILT=NONE\n1,1000\n1 3\n2,1,2,0\n0 0 1 1.00001\n10 0,45\n90 0 90 100 "
        "80\n0,100\n70\n0\n");
    CHECK(wrapped.version == "LM-63-2019");
    CHECK(wrapped.candela == std::vector<double>{100, 80, 0, 100, 70, 0});
    CHECK(wrapped.verticalAnglesLine == 8);
    CHECK(wrapped.horizontalAnglesLine == 9);

    IesFile old = parseText(
        "Acme lighting test 12\r\nA label line\r\nTILT=NONE\r\n1 1000 1 3 1 1 2 0 0 0\r\n1 1 0\r\n"
        "0 45 90\r\n0\r\n10 5 0\r\n");
    CHECK(old.version == "LM-63-1986");
    CHECK(old.firstLine.empty());
    CHECK(old.freeTextLines == std::vector<std::string>{"Acme lighting test 12", "A label line"});
    CHECK(old.warnings.empty());
    CHECK(commonFromText("Acme\nTILT=NONE\n1 1000 1 3 1 1 2 0 0 0\n1 1 0\n0 45 90\n0\n10 5 0\n").symmetry ==
          CSymmetry::Rotational);

    // A UTF-8 byte order mark and CR-only line endings.
    IesFile bom = parseText(
        "\xEF\xBB\xBFIESNA:LM-63-1995\r[TEST] t\rTILT=NONE\r1 1000 1 1 1 1 2 0 0 0\r1 1 0\r0\r0\r5\r");
    CHECK(bom.version == "LM-63-1995");
    CHECK(bom.dataStartLine == 4);
  }

  TEST_CASE("TILT=<file> is read beside the IES file; a missing one names both files") {
    std::filesystem::path dir = test::freshTempDir("ies-tilt");
    {
      std::ofstream tiltFile(dir / "lamp.tlt", std::ios::binary);
      tiltFile << "2\n3\n0, 45, 90\n1 0.9 0.8\n";
    }
    const std::string body = "1 1000 1 3 2 1 2 0 0 0\n1 1 10\n0 45 90\n0 90\n100 80 0\n100 70 0\n";
    IesFile ies = parseText("IESNA:LM-63-2002\n[TEST] t\nTILT=lamp.tlt\n" + body, dir);
    CHECK(ies.tilt.kind == "lamp.tlt");
    CHECK(ies.tilt.lampGeometry == 2);
    CHECK(ies.tilt.angles == std::vector<double>{0, 45, 90});
    CHECK(ies.tilt.factors == std::vector<double>{1, 0.9, 0.8});
    CHECK(ies.candela.size() == 6);

    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\n[TEST] t\nTILT=missing.tlt\n" + body, dir),
                      doctest::Contains("test.ies:3: TILT file 'missing.tlt' not found"));
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\n[TEST] t\nTILT=missing.tlt\n" + body, dir),
                      doctest::Contains((dir / "missing.tlt").string().c_str()));
    {
      std::ofstream badTilt(dir / "bad.tlt", std::ios::binary);
      badTilt << "1\n3\n0 45 30\n1 1 1\n";
    }
    CHECK_THROWS_WITH(
        parseText("IESNA:LM-63-2002\nTILT=bad.tlt\n" + body, dir),
        doctest::Contains(
            ((dir / "bad.tlt").string() + ":3: TILT angles must ascend strictly: 30 after 45").c_str()));
    // ... and the IES file that names it, with its line.
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\nTILT=bad.tlt\n" + body, dir),
                      doctest::Contains("(the TILT file named by test.ies:2)"));
    {
      std::ofstream extraTilt(dir / "extra.tlt", std::ios::binary);
      extraTilt << "1\n3\n0 45 90\n1 1 1\n7\n";
    }
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\nTILT=extra.tlt\n" + body, dir),
                      doctest::Contains("unexpected '7' after the TILT table (the TILT file named by test.ies:2)"));
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\nTILT=.\n" + body, dir),
                      doctest::Contains("not a regular file"));
    std::filesystem::remove_all(dir);
  }

  TEST_CASE("malformed input is an InputError naming the file and the line") {
    CHECK_NOTHROW(commonFromText(validWith()));

    // Truncated: the message says how many values were expected and found.
    CHECK_THROWS_WITH(
        parseText(validWith(10, "", true)),
        doctest::Contains("test.ies:9: expected 6 candela values (2 horizontal x 3 vertical angles), "
                          "found 3"));
    CHECK_THROWS_WITH(parseText(validWith(7, "0 45")),  // the angles run on into the next line
                      doctest::Contains("test.ies:8: vertical angles must ascend strictly: 0 after 45"));
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3 2 1 2 0 0 0\n1 1 10\n0 45"),
                      doctest::Contains("test.ies:5: expected 3 vertical angles, found 2"));
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\nTILT=NONE\n1 1000 1 3"),
                      doctest::Contains("test.ies:3: expected the number of horizontal angles"));

    // Wrong, negative and absurd counts.
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 -3 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: the number of vertical angles '-3' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 3 0 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: the number of horizontal angles '0' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 2.5 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: expected the number of vertical angles (an integer)"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 1000000000 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: 1000000000 vertical x 2 horizontal angles need"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 1e9 1e9 1 2 0 0 0")), doctest::Contains("cannot fit"));
    CHECK_THROWS_WITH(parseText(validWith(5, "0 1000 1 3 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: the number of lamps '0' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 0 1 3 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: lumens per lamp 0 must be positive, or -1"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 0 3 2 1 2 0 0 0")),
                      doctest::Contains("test.ies:5: candela multiplier 0 must be positive"));
    CHECK_THROWS_WITH(
        parseText(validWith(5, "1 1000 1 3 2 4 2 0 0 0")),
        doctest::Contains("test.ies:5: the photometric type (1 = C, 2 = B, 3 = A) '4' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 3 2 1 3 0 0 0")),
                      doctest::Contains("test.ies:5: the units type (1 = feet, 2 = metres) '3' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(6, "0 1 10")), doctest::Contains("test.ies:6: ballast factor 0"));
    // A luminous opening beyond 10 km (1e300 was written to EULUMDAT as 1e+303 mm; helper-72);
    // a round one (negative) of a real size reads.
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 3 2 1 2 1e300 0 0")),
                      doctest::Contains("test.ies:5: luminous opening width 1e+300 m is beyond 10 km"));
    CHECK_THROWS_WITH(parseText(validWith(5, "1 1000 1 3 2 1 1 0 40000 0")),
                      doctest::Contains("test.ies:5: luminous opening length 40000 ft is beyond 10 km"));
    CHECK_NOTHROW(parseText(validWith(5, "1 1000 1 3 2 1 2 -0.2 -0.2 0.1")));
    CHECK_THROWS_WITH(parseText(validWith(6, "1 1 -5")), doctest::Contains("test.ies:6: input watts -5"));

    // Non-numbers, NaN and infinity.
    CHECK_THROWS_WITH(
        parseText(validWith(9, "100 abc 0")),
        doctest::Contains("test.ies:9: expected the candela value at horizontal 0, vertical 45 (a finite "
                          "number), found 'abc'"));
    CHECK_THROWS_WITH(parseText(validWith(9, "100 nan 0")), doctest::Contains("test.ies:9:"));
    CHECK_THROWS_WITH(parseText(validWith(10, "100 inf 0")), doctest::Contains("test.ies:10:"));
    CHECK_THROWS_WITH(parseText(validWith(7, "0 1e999 90")), doctest::Contains("test.ies:7:"));
    CHECK_THROWS_WITH(parseText(validWith(9, "100 -80 0")),
                      doctest::Contains("test.ies:9: negative candela value -80"));
    // Above 1e12 cd (after the multiplier): the line, not the matrix's indices after expansion.
    CHECK_THROWS_WITH(parseText(validWith(9, "100 1e13 0")),
                      doctest::Contains("test.ies:9: candela value 1e+13 at horizontal 0, vertical 45 (times the "
                                        "multiplier and ballast factor) is above 1e12 cd"));

    // Unsorted and out-of-range angles.
    CHECK_THROWS_WITH(parseText(validWith(7, "0 90 45")),
                      doctest::Contains("test.ies:7: vertical angles must ascend strictly: 45 after 90"));
    CHECK_THROWS_WITH(parseText(validWith(8, "0 0")),
                      doctest::Contains("test.ies:8: horizontal angles must ascend strictly: 0 after 0"));
    CHECK_THROWS_WITH(parseText(validWith(7, "0 45 190")),
                      doctest::Contains("test.ies:7: vertical angle 190 is outside [0, 180]"));
    CHECK_THROWS_WITH(parseText(validWith(8, "0 400")),
                      doctest::Contains("test.ies:8: horizontal angle 400 is outside [0, 360]"));

    // Trailing data: the counts are wrong.
    CHECK_THROWS_WITH(parseText(validWith() + "5\n"),
                      doctest::Contains("test.ies:11: unexpected '5' after the 6"));

    // Empty, binary, no TILT.
    CHECK_THROWS_WITH(parseText(""), doctest::Contains("test.ies:1: empty file"));
    CHECK_THROWS_WITH(parseText(" \r\n\t\n"), doctest::Contains("test.ies:1: empty file"));
    std::string binary = "IESNA:LM-63-2002\n[TEST] ";
    binary += '\0';
    binary += "\x01\x02zz";
    CHECK_THROWS_WITH(parseText(binary), doctest::Contains("test.ies:2: binary data"));
    CHECK_THROWS_WITH(parseText(validWith(4, "", true)),
                      doctest::Contains("test.ies:4: numbers before any TILT= line"));
    CHECK_THROWS_WITH(parseText("IESNA:LM-63-2002\n[TEST] t\n[MANUFAC] m\n"),
                      doctest::Contains("test.ies:3: no TILT= line found"));
    CHECK_THROWS_WITH(parseText(validWith(4, "TILT=")), doctest::Contains("test.ies:4: TILT= names nothing"));

    // TILT=INCLUDE tables.
    CHECK_THROWS_WITH(
        parseText(validWith(4, "TILT=INCLUDE\n4\n1\n0\n1")),
        doctest::Contains("test.ies:5: the TILT lamp-to-luminaire geometry (1, 2 or 3) '4' is outside"));
    CHECK_THROWS_WITH(parseText(validWith(4, "TILT=INCLUDE\n1\n1000000000")),
                      doctest::Contains("test.ies:6: 1000000000 TILT angles and factors cannot fit"));
    CHECK_THROWS_WITH(parseText(validWith(4, "TILT=INCLUDE\n1\n3\n0 90 45\n1 1 1")),
                      doctest::Contains("test.ies:7: TILT angles must ascend strictly"));
  }

  TEST_CASE("a broken angle list names the declared count that may not match, with its line") {
    // 3 -> 4 vertical angles: the first horizontal angle (0) is read as the fourth vertical one.
    CHECK_THROWS_WITH_AS(parseText(validWith(5, "1 1000 1 4 2 1 2 0 0 0")),
                         "test.ies:8: vertical angles must ascend strictly: 0 after 90 (4 vertical angles declared on "
                         "line 5: is the count too large?)",
                         InputError);
    // 3 -> 2 vertical angles: the third (90) is read as the first horizontal one.
    CHECK_THROWS_WITH_AS(parseText(validWith(5, "1 1000 1 2 2 1 2 0 0 0")),
                         "test.ies:8: horizontal angles must ascend strictly: 0 after 90 (2 horizontal angles declared "
                         "on line 5: is the count too large, or the 2 vertical angles declared on line 5 too few?)",
                         InputError);
    // A TILT table with 3 angles declared and 2 given: the first factor follows the angles.
    CHECK_THROWS_WITH_AS(parseText(validWith(4, "TILT=INCLUDE\n1\n3\n0 45\n1 0.9")),
                         "test.ies:8: TILT angles must ascend strictly: 1 after 45 (3 TILT angles declared on line 6: is "
                         "the count too large?)",
                         InputError);
    // 3 angles and 2 factors: the lamp count is read as the third factor and every header field
    // after it one place off, so the fault the header finds names the table (it did not).
    CHECK_THROWS_WITH_AS(parseText(validWith(4, "TILT=INCLUDE\n1\n3\n0 45 90\n1 0.9")),
                         "test.ies:9: the units type (1 = feet, 2 = metres) '0' is outside [1, 2] (after the "
                         "TILT=INCLUDE table of 3 TILT angles declared on line 6: does it give as many factors?)",
                         InputError);
    // 3 angles and 4 factors: the fourth is read as the number of lamps.
    CHECK_THROWS_WITH_AS(parseText(validWith(4, "TILT=INCLUDE\n1\n3\n0 45 90\n1 0.9 0.8 0.7")),
                         "test.ies:8: expected the number of lamps (an integer), found '0.7' (after the TILT=INCLUDE "
                         "table of 3 TILT angles declared on line 6: does it give as many factors?)",
                         InputError);
    // A sound table and a fault in the header below it: no question about the table (helper-75).
    std::string ballast = validWith(4, "TILT=INCLUDE\n1\n3\n0 45 90\n1 0.9 0.8");
    ballast.replace(ballast.find("1 1 10"), 6, "0 1 10");
    CHECK_THROWS_WITH_AS(parseText(ballast), "test.ies:10: ballast factor 0 must be positive", InputError);
    // Without a table the same fault has no such note.
    CHECK_THROWS_WITH_AS(parseText(validWith(5, "1000 1 1 3 2 1 0 0 0 0")),
                         "test.ies:5: the units type (1 = feet, 2 = metres) '0' is outside [1, 2]", InputError);
  }

  TEST_CASE("looksLikeIes recognises the IES first lines and keyword lines") {
    CHECK(looksLikeIes("IESNA:LM-63-2002\r\n"));
    CHECK(looksLikeIes("IESNA91\n"));
    CHECK(looksLikeIes("  \r\nIES:LM-63-2019\n"));
    CHECK(looksLikeIes("\xEF\xBB\xBF[TEST] x\n"));
    CHECK(looksLikeIes(readFile(iesPath("radiance_examp1.ies"))));
    CHECK_FALSE(looksLikeIes(""));
    CHECK_FALSE(looksLikeIes("2 3\n0 90\n0 45 90\n"));
    CHECK_FALSE(looksLikeIes("[no closing bracket\n]"));
    CHECK_FALSE(looksLikeIes("# a .cgamma comment\n"));
  }

  TEST_CASE("parse, formatIes, parse keeps every candela value of every type C shared file") {
    for (const TypeCExpansion& entry : kTypeCFiles) {
      INFO(entry.name);
      PhotometricFile original = readSharedCommon(entry.name);
      std::string text = formatIes(original);
      IesFile written = parseText(text);
      PhotometricFile reread = toPhotometricFile(written, "written.ies");
      CHECK(reread.version == "LM-63-2002");
      CHECK(written.candelaMultiplier == 1.0);
      CHECK(written.ballastFactor == 1.0);
      CHECK(written.unitsType == 2);
      CHECK(written.lampCount == *original.lampCount);
      CHECK(reread.absolutePhotometry == original.absolutePhotometry);
      if (original.lampLumens) CHECK(*reread.lampLumens == doctest::Approx(*original.lampLumens));
      CHECK(reread.manufacturer == original.manufacturer);
      CHECK(reread.luminaireName == original.luminaireName);
      CHECK(written.width == doctest::Approx(std::stod(metadataValue(original, "width (m)"))));
      CHECK(written.inputWatts == doctest::Approx(std::stod(metadataValue(original, "input watts (W)"))));
      REQUIRE(reread.matrix.gammaAngles == original.matrix.gammaAngles);
      std::size_t mismatches = 0;
      for (std::size_t i = 0; i < original.matrix.cCount(); ++i) {
        for (std::size_t j = 0; j < original.matrix.gammaCount(); ++j) {
          const double expected = original.matrix.at(i, j);
          const double found = valueAtPlane(reread.matrix, original.matrix.cAngles[i], j);
          if (!relativelyClose(expected, found, 1e-4) && !(expected == 0 && found == 0)) ++mismatches;
        }
      }
      CHECK(mismatches == 0);
      for (const std::string& line : linesOf(text)) CHECK(line.size() <= 80);
      // Every keyword survives (repeated ones as often as they appear), long ones wrapped onto
      // [MORE] lines and joined back, under its LM-63-2002 name: LM-63-1995's [DATE] as the
      // [ISSUEDATE] (when the file has none), a keyword LM-63-2002 does not define as a user
      // keyword ([FIXT] → [_FIXT]); an empty one ([BALL] of examp1) is no fact and not written.
      const IesFile source = readShared(entry.name);
      std::vector<bool> matched(written.keywords.size(), false);
      for (const auto& keyword : source.keywords) {
        INFO(keyword.first);
        if (keyword.second.empty()) {
          for (const auto& [name, value] : written.keywords) CHECK((name != keyword.first && name != "_" + keyword.first));
          continue;
        }
        std::pair<std::string, std::string> expected = keyword;
        if (keyword.first == "DATE" && !source.keyword("ISSUEDATE")) expected.first = "ISSUEDATE";
        else if (!kLm63_2002Keywords.contains(keyword.first) && keyword.first.front() != '_')
          expected.first = "_" + keyword.first;
        bool found = false;
        for (std::size_t k = 0; k < written.keywords.size() && !found; ++k) {
          if (!matched[k] && written.keywords[k] == expected) found = matched[k] = true;
        }
        CHECK(found);
      }
      // A file labelled LM-63-2002 holds its keywords or user ones, never an empty one.
      for (const auto& writtenKeyword : written.keywords) {
        const std::string& writtenName = writtenKeyword.first;  // (clang-14: INFO captures no structured binding)
        INFO(writtenName);
        CHECK((kLm63_2002Keywords.contains(writtenName) || writtenName.front() == '_'));
        CHECK_FALSE(writtenKeyword.second.empty());
      }
    }
  }

  TEST_CASE("formatIes pads a gamma range LM-63 does not allow, the flux as the file reads back unchanged") {
    // Type C allows 0–90, 90–180 and 0–180 only; target_grid.gamma_max_deg 120 made 0–120. A whole
    // step from the range's end: dark rows; within a step: one row carrying the end cell's light
    // to its edge (dark rows there cut the 0–80 table's last cell [70, 90] to [70, 85]: −8.7 %).
    struct Case {
      std::vector<double> angles, written;
    };
    for (const Case& c : {Case{{0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120},
                               {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 180}},
                          Case{{0, 10, 20, 30, 40, 50, 60}, {0, 10, 20, 30, 40, 50, 60, 70, 90}},
                          Case{{30, 40, 50, 60}, {0, 20, 30, 40, 50, 60, 70, 90}},
                          Case{{100, 110, 120, 130, 140, 150}, {90, 100, 110, 120, 130, 140, 150, 160, 180}},
                          Case{{0, 20, 40, 60, 80}, {0, 20, 40, 60, 80, 90}},
                          Case{{20, 60, 100}, {0, 20, 60, 100, 140, 180}},
                          Case{{95, 135, 175}, {0, 55, 95, 135, 175, 180}},
                          Case{{0, 30, 60, 88}, {0, 30, 60, 88, 116, 180}},  // the last cell reaches 102°
                          Case{{45}, {0, 45, 180}},
                          Case{{90}, {0, 90, 180}},
                          Case{{0}, {0, 180}},
                          Case{{60, 70, 80, 90}, {0, 50, 60, 70, 80, 90, 100, 180}},  // its last cell reaches 95°
                          Case{{90, 105, 120}, {0, 75, 90, 105, 120, 135, 180}},
                          Case{{0, 10, 20, 30, 40, 50, 60, 70, 80, 90}, {0, 10, 20, 30, 40, 50, 60, 70, 80, 90}}}) {
      CAPTURE(c.angles.front());
      CAPTURE(c.angles.back());
      PhotometricFile file;
      file.source = "t";
      file.matrix = makeGridMatrix(8, c.angles.size(), c.angles.front(), c.angles.back(), 100.0);
      file.matrix.gammaAngles = c.angles;
      for (std::size_t j = 0; j < c.angles.size(); ++j) file.matrix.at(3, j) = 140.0 + static_cast<double>(j);  // not rotational
      file.absolutePhotometry = true;
      const PhotometricFile back = toPhotometricFile(parseText(formatIes(file)), "t.ies");
      CHECK(back.matrix.gammaAngles == c.written);
      CHECK(withLm63VerticalRange(file.matrix).gammaAngles == c.written);
      // (A table written 0–90 as it is reads back as one hemisphere: the tool's own last cell
      // reached half a step past the horizon. That case is the documented convention.)
      const bool plainHemisphere = c.angles.front() == 0.0 && c.angles.back() == 90.0;
      if (!plainHemisphere) CHECK(luminousFlux(back.matrix) == doctest::Approx(luminousFlux(file.matrix)).epsilon(1e-9));
      // A pole row added is one direction: the same value in every C plane.
      for (std::size_t j = 0; j < back.matrix.gammaCount(); ++j) {
        const double angle = back.matrix.gammaAngles[j];
        if ((angle != 0.0 && angle != 180.0) || std::find(c.angles.begin(), c.angles.end(), angle) != c.angles.end()) continue;
        for (std::size_t i = 1; i < back.matrix.cCount(); ++i) CHECK(back.matrix.at(i, j) == doctest::Approx(back.matrix.at(0, j)));
      }
    }
    // The same 60–90° table read from a file (one hemisphere): its last cell ends at 90°, 0–90° kept.
    CGammaMatrix bounded = makeGridMatrix(8, 4, 60.0, 90.0, 100.0);
    bounded.horizonBounded = true;
    CHECK(withLm63VerticalRange(bounded).gammaAngles == std::vector<double>{0, 50, 60, 70, 80, 90});
  }

  TEST_CASE("formatIes writes the LM-63-2002 layout with the most compact horizontal range") {
    auto gammaFactor = [](double gamma) { return std::sin(radians(gamma)); };
    struct Case {
      const char* name;
      CGammaMatrix matrix;
      std::size_t nH;
      double hFirst, hLast;
    };
    const Case cases[] = {
        {"rotational", gridMatrix([&](double, double g) { return 100 + 50 * gammaFactor(g); }), 1, 0, 0},
        {"quadrant",
         gridMatrix([&](double c, double g) { return 100 + 50 * std::cos(2 * radians(c)) * gammaFactor(g); }),
         7, 0, 90},
        {"C0-C180",
         gridMatrix([&](double c, double g) { return 100 + 50 * std::cos(radians(c)) * gammaFactor(g); }), 13,
         0, 180},
        {"C90-C270",
         gridMatrix([&](double c, double g) { return 100 + 50 * std::sin(radians(c)) * gammaFactor(g); }), 13,
         90, 270},
        {"none", gridMatrix([&](double c, double g) {
           return 100 + (30 * std::cos(radians(c)) + 20 * std::sin(radians(c))) * gammaFactor(g);
         }),
         25, 0, 360},
    };
    for (const Case& entry : cases) {
      INFO(entry.name);
      PhotometricFile file;
      file.source = entry.name;
      file.matrix = entry.matrix;
      file.absolutePhotometry = true;
      std::string text = formatIes(file);
      CHECK(text.rfind("IESNA:LM-63-2002\r\n", 0) == 0);
      CHECK(text.find('\n') == text.find("\r\n") + 1);
      std::size_t bareLf = 0;
      for (std::size_t k = 0; k < text.size(); ++k)
        bareLf += text[k] == '\n' && (k == 0 || text[k - 1] != '\r');
      CHECK(bareLf == 0);
      for (const char* keyword : {"\r\n[TEST] unknown\r\n", "\r\n[TESTLAB] ", "\r\n[ISSUEDATE] 20",
                                  "\r\n[MANUFAC] unknown\r\n", "\r\nTILT=NONE\r\n"})
        CHECK(text.find(keyword) != std::string::npos);
      for (const std::string& line : linesOf(text)) CHECK(line.size() <= 80);

      IesFile written = parseText(text);
      CHECK(written.lumensPerLamp == -1);
      CHECK(written.candelaMultiplier == 1);
      REQUIRE(written.horizontalAngles.size() == entry.nH);
      CHECK(written.horizontalAngles.front() == entry.hFirst);
      CHECK(written.horizontalAngles.back() == entry.hLast);
      PhotometricFile reread = toPhotometricFile(written, "written.ies");
      if (entry.nH == 1) {
        REQUIRE(reread.matrix.cCount() == 1);
      } else {
        REQUIRE(reread.matrix.sameGrid(entry.matrix));
      }
      for (std::size_t i = 0; i < entry.matrix.cCount(); ++i)
        for (std::size_t j = 0; j < entry.matrix.gammaCount(); ++j)
          CHECK(valueAtPlane(reread.matrix, entry.matrix.cAngles[i], j) ==
                doctest::Approx(entry.matrix.at(i, j)).epsilon(1e-8));
      if (entry.nH == 25) {
        // The 360° plane repeats the 0° plane.
        for (std::size_t v = 0; v < written.verticalAngles.size(); ++v)
          CHECK(written.rawCandela(24, v) == written.rawCandela(0, v));
      }
    }
  }

  TEST_CASE("formatIes: lamps, cd/klm, a missing C = 0 plane, long and non-keyword metadata") {
    // Relative photometry keeps lumens per lamp.
    PhotometricFile relative;
    relative.matrix = gridMatrix([](double, double g) { return 10 + g; });
    relative.lampCount = 2;
    relative.lampLumens = 5800;
    relative.manufacturer = "Acme";
    relative.luminaireName = "Downlight";
    relative.metadata = {{"TEST", std::string(50, 'a') + " " + std::string(60, 'b') + " tail words here"},
                         {"luminaire number", "LN-1"},
                         {"width (m)", "0.25"},
                         {"input watts (W)", "12.5"},
                         {"units", "feet"}};
    std::string text = formatIes(relative);
    for (const std::string& line : linesOf(text)) CHECK(line.size() <= 80);
    IesFile written = parseText(text);
    // A word no 80-character line holds (a URL) is written whole, on a line of up to
    // LM-63-2002's 256 characters, and reads back unchanged; only a longer one is cut.
    const std::string url = "https://example.com/" + std::string(110, 'u');
    const std::string huge(300, 'h');
    PhotometricFile longWords = relative;
    longWords.metadata = {{"URL", "see " + url + " for the data"}, {"HUGE", huge}};
    const std::string longText = formatIes(longWords);
    std::size_t longLines = 0;
    for (const std::string& line : linesOf(longText)) {
      CHECK(line.size() <= 256);
      if (line.size() > 80) ++longLines;
    }
    CHECK(longLines == 2);  // the URL's line and the huge word's first
    const IesFile longRead = parseText(longText);
    // (LM-63-2002 defines neither keyword: they are written as user keywords.)
    CHECK(longRead.keyword("_URL") == "see " + url + " for the data");
    std::string hugeRead = longRead.keyword("_HUGE").value_or("");
    CHECK(hugeRead.size() == huge.size() + 1);  // cut once, read back with one space
    hugeRead.erase(std::remove(hugeRead.begin(), hugeRead.end(), ' '), hugeRead.end());
    CHECK(hugeRead == huge);
    // At the limit: a [MORE] line holds 249 bytes of a word (256 with "[MORE] "); one more is cut
    // there. (A UTF-8 character is written in ASCII first: é as e, one byte.)
    const std::string e = "\xC3\xA9";  // é
    for (const auto& [word, readBack] :
         {std::pair{std::string(249, 'a'), std::string(249, 'a')},
          std::pair{std::string(250, 'a'), std::string(249, 'a') + " a"},
          std::pair{std::string(248, 'a') + e + "bbbbb", std::string(248, 'a') + "e bbbbb"}}) {
      PhotometricFile limit = relative;
      limit.metadata = {{"URL", "see " + word}};
      const std::string limitText = formatIes(limit);
      std::size_t longest = 0;
      for (const std::string& line : linesOf(limitText)) longest = std::max(longest, line.size());
      CHECK(longest <= 256);
      CHECK(parseText(limitText).keyword("_URL") == "see " + readBack);
    }
    CHECK(written.lampCount == 2);
    CHECK(written.lumensPerLamp == 2900);
    CHECK(written.keyword("TEST") == relative.metadata[0].second);
    CHECK(written.keyword("MANUFAC") == "Acme");
    CHECK(written.keyword("LUMINAIRE") == "Downlight");
    CHECK(written.keyword("_LUMINAIRE_NUMBER") == "LN-1");
    CHECK_FALSE(written.keyword("_UNITS").has_value());  // a derived fact, written as the units field
    CHECK(written.width == 0.25);
    CHECK(written.inputWatts == 12.5);
    CHECK(written.unitsType == 2);

    // cd/klm: one lamp of 1000 lm, values unchanged.
    PhotometricFile perKilolumen;
    perKilolumen.matrix = gridMatrix([](double, double g) { return 300 - g; });
    perKilolumen.matrix.unit = IntensityUnit::CandelaPerKilolumen;
    IesFile relativeWritten = parseText(formatIes(perKilolumen));
    CHECK(relativeWritten.lampCount == 1);
    CHECK(relativeWritten.lumensPerLamp == 1000);
    CHECK(relativeWritten.rawCandela(0, 0) == 300);

    // No C = 0 plane: written 0..360 with a 0° plane interpolated between 352.5° and 7.5°.
    PhotometricFile shifted;
    shifted.absolutePhotometry = true;
    shifted.matrix = gridMatrix([](double c, double g) { return 100 + c + g; }, 7.5);
    IesFile shiftedWritten = parseText(formatIes(shifted));
    CHECK(shiftedWritten.horizontalAngles.front() == 0);
    CHECK(shiftedWritten.horizontalAngles[1] == 7.5);
    CHECK(shiftedWritten.horizontalAngles.back() == 360);
    CHECK(shiftedWritten.rawCandela(0, 3) == doctest::Approx(0.5 * (100 + 352.5 + 15 + 100 + 7.5 + 15)));
    PhotometricFile shiftedReread = toPhotometricFile(shiftedWritten, "shifted.ies");
    for (std::size_t i = 0; i < shifted.matrix.cCount(); ++i)
      CHECK(valueAtPlane(shiftedReread.matrix, shifted.matrix.cAngles[i], 4) ==
            doctest::Approx(shifted.matrix.at(i, 4)));
  }

  TEST_CASE("the expanded matrices hold the flux SOURCES.md integrated from the files") {
    // The collector's trapezoid integrals (SOURCES.md, "our integral"): not independent of the
    // data, but a wrong symmetry expansion or scale would miss them by far more than 2 %.
    const std::pair<const char*, double> integrals[] = {
        {"photon-v2_1.ies", 1099},        {"photon-v2_7.ies", 3200},
        {"photon-v2_9.IES", 1848},        {"photon-v2_L1768-65BR30FL_FL55.ies", 562},
        {"radiance_examp1.ies", 5297},    {"luxcore_ASA_15M_R2.ies", 9561},
        {"photompy_sample_A.ies", 121.7},
    };
    for (const auto& integral : integrals) {
      INFO(integral.first);  // clang 14 cannot capture structured bindings in INFO's lambda
      CHECK(luminousFlux(readSharedCommon(integral.first).matrix) == doctest::Approx(integral.second).epsilon(0.02));
    }
    // Without its 1.32 multiplier sample_A integrates to 92.2 (SOURCES.md).
    IesFile sample = readShared("photompy_sample_A.ies");
    sample.candelaMultiplier = 1.0;
    CHECK(luminousFlux(toPhotometricFile(sample, "sample_A.ies").matrix) ==
          doctest::Approx(92.2).epsilon(0.02));
  }

  TEST_CASE("a file whose vertical angles end at 90 degrees holds one hemisphere: no light beyond the horizon") {
    // 100 cd at 0, 45 and 90° (rotational): Φ = 2π × 100 over the lower hemisphere. With the end
    // cell reaching half a step beyond 90° (to 112.5°) it read 2π × 100 × (1 − cos 112.5°), 38 % more.
    const std::string header = "IESNA:LM-63-2002\n[TEST] t\nTILT=NONE\n1 -1 1 3 1 1 2 0 0 0\n1 1 0\n";
    const PhotometricFile lower = commonFromText(header + "0 45 90\n0\n100 100 100\n");
    CHECK(lower.matrix.horizonBounded);
    const FluxSplit split = fluxSplit(lower.matrix);
    CHECK(split.total == doctest::Approx(2.0 * kPi * 100.0).epsilon(1e-12));
    CHECK(split.upward == 0.0);
    CHECK(interpolate(lower.matrix, 0.0, 90.0) == doctest::Approx(100.0));
    CHECK(interpolate(lower.matrix, 0.0, 90.5) == 0.0);
    CellIndex cell{};
    CHECK_FALSE(locateCell(lower.matrix, 0.0, 91.0, cell));
    // An uplight's 90–180° table: nothing below the horizon.
    const PhotometricFile upper = commonFromText(header + "90 135 180\n0\n100 100 100\n");
    CHECK(fluxSplit(upper.matrix).downward == 0.0);
    CHECK(fluxSplit(upper.matrix).total == doctest::Approx(2.0 * kPi * 100.0).epsilon(1e-12));
    // Resampled onto a coarser grid that also ends at 90° and kept a hemisphere, as convert does
    // (a 10° step read its end cell to 95°: +5 % on photon-v2_9); resample itself takes the caller's cells.
    CGammaMatrix coarse = resample(lower.matrix, {0.0, 90.0, 180.0, 270.0}, {0.0, 30.0, 60.0, 90.0});
    CHECK_FALSE(coarse.horizonBounded);
    CHECK(interpolate(coarse, 0.0, 90.0) == doctest::Approx(100.0));
    coarse.horizonBounded = true;
    CHECK(fluxSplit(coarse).upward == 0.0);
    CHECK(fluxSplit(coarse).total == doctest::Approx(2.0 * kPi * 100.0).epsilon(1e-12));
    // Another end angle keeps the half step (a 0–80° table's last cell reaches 100°).
    const PhotometricFile partial = commonFromText(header + "0 40 80\n0\n100 100 100\n");
    CHECK(cellBounds(partial.matrix, 0, 2).gammaHiDeg == doctest::Approx(100.0));
  }
}
