// EULUMDAT reader and writer: every shared third-party .ldt file against the facts and the
// expectations in ../shared/data/photometry/SOURCES.md (photometric-viewer's value pattern, the
// header DFF/LORL, Relux's luminance tables), closed forms for the writer, and every kind of
// malformed input refused with its line.
#include "photometry/eulumdat.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/file_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

const std::vector<std::string> kSharedFiles = {
    "eulumdat-luminance_sample_01.ldt",
    "eulumdat-luminance_sample_02.ldt",
    "eulumdat-luminance_sample_03.ldt",
    "eulumdat-luminance_sample_04.ldt",
    "eulumdat-luminance_sample_05.ldt",
    "eulumdat-ugr_sample_11.ldt",
    "photometric-viewer_no_symmetry.ldt",
    "photometric-viewer_symmetry_about_vertical_axis.ldt",
    "photometric-viewer_symmetry_to_c0c180.ldt",
    "photometric-viewer_symmetry_to_c90c270.ldt",
    "photometric-viewer_symmetry_to_c0c90c180c270.ldt",
};

std::string sharedText(const std::string& name) {
  return readFile(test::sharedData("photometry/ldt/" + name));
}
EulumdatFile sharedLdt(const std::string& name) {
  return parseEulumdat(sharedText(name), name);
}
PhotometricFile sharedFile(const std::string& name) {
  return toPhotometricFile(sharedLdt(name), name);
}

// photometric-viewer's γ profile (tests/formats/ldt.py, quoted in SOURCES.md), 37 values.
const double kViewerRaw[37] = {2200.0, 2000.2, 1950.0, 1700.1, 1328.4, 1115.1, 900.5, 700.4, 600.3, 501.2,
                               400.1,  398.3,  380.9,  400.2,  390.5,  320.0,  185.0, 100.6, 40.1,  20.0,
                               15.2,   15.0,   14.0,   11.0,   10.8,   10.8,   10.0,  7.0,   4.0,   1.2,
                               0,      0,      0,      0,      0,      1.0,    0};

std::size_t indexOfC(const CGammaMatrix& m, double c) {
  for (std::size_t i = 0; i < m.cCount(); ++i)
    if (std::abs(m.cAngles[i] - c) < 1e-9) return i;
  FAIL("C " << c << " is not in " << m.toString());
  return 0;
}
double valueAt(const CGammaMatrix& m, double c, std::size_t gammaIndex) {
  return m.at(indexOfC(m, c), gammaIndex);
}

std::string metadata(const PhotometricFile& file, const std::string& key) {
  for (const auto& [name, value] : file.metadata)
    if (name == key) return value;
  FAIL("no metadata key '" << key << "'");
  return "";
}

// The lines of a small valid file (one field a line): Isym 0, Mc 4 (C 0, 90, 180, 270), Ng 3
// (γ 0, 90, 180), one lamp set of 2000 lm, conversion factor 1; intensity of stored plane p at
// γ index j is 100 + 10 p + j cd/klm. Line numbers: 26 n, 27–32 the lamp set, 33–42 direct
// ratios, 43–46 C angles, 47–49 γ angles, 50–61 intensities.
struct LdtLines {
  // clang-format off
  std::vector<std::string> lines = {
      "Test company", "1", "0", "4", "90", "3", "90",                            // 1–7
      "report", "luminaire", "number", "t.ldt", "2024-01-01",                    // 8–12
      "100", "50", "20", "90", "40", "5", "5", "5", "5",                         // 13–21 (mm)
      "80", "70", "1", "0",                                                      // 22–25 DFF, LORL, factor, tilt
      "1", "1", "LED", "2000", "3000K", "80", "20",                              // 26, 27–32 lamp set
      "0.5", "0.55", "0.6", "0.65", "0.7", "0.75", "0.8", "0.85", "0.9", "0.95", // 33–42 direct ratios
      "0", "90", "180", "270", "0", "90", "180"};                                // 43–46 C, 47–49 gamma
  // clang-format on
  LdtLines() {
    for (int p = 0; p < 4; ++p)
      for (int j = 0; j < 3; ++j) lines.push_back(std::to_string(100 + 10 * p + j));
  }
  LdtLines& set(std::size_t lineNumber, std::string text) {
    lines.at(lineNumber - 1) = std::move(text);
    return *this;
  }
  LdtLines& keepFirst(std::size_t count) {
    lines.resize(count);
    return *this;
  }
  std::string text(const std::string& ending = "\n") const {
    std::string out;
    for (const std::string& line : lines) out += line + ending;
    return out;
  }
};

// Luminous area seen from (C, γ), m²: the bottom face plus the side faces turned towards the
// viewer (heights at C0/C180 on the faces across C0–C180, C90/C270 on the others). Width 0
// means round: a disc of diameter L and a cylinder wall of height h, seen as L·h·sin γ.
double projectedLuminousArea(const EulumdatFile& ldt, double cDeg, double gammaDeg) {
  const double length = ldt.luminousLength / 1000, width = ldt.luminousWidth / 1000;
  const double cosGamma = std::cos(radians(gammaDeg)), sinGamma = std::sin(radians(gammaDeg));
  const double cosC = std::cos(radians(cDeg)), sinC = std::sin(radians(cDeg));
  if (width == 0) {
    double height =
        (ldt.luminousHeightC0 + ldt.luminousHeightC90 + ldt.luminousHeightC180 + ldt.luminousHeightC270) /
        4000;
    return kPi * length * length / 4 * cosGamma + length * height * sinGamma;
  }
  double heightAcrossC0 = (cosC > 0 ? ldt.luminousHeightC0 : ldt.luminousHeightC180) / 1000;
  double heightAcrossC90 = (sinC > 0 ? ldt.luminousHeightC90 : ldt.luminousHeightC270) / 1000;
  return length * width * cosGamma + width * heightAcrossC0 * sinGamma * std::abs(cosC) +
         length * heightAcrossC90 * sinGamma * std::abs(sinC);
}

}  // namespace

TEST_SUITE("eulumdat") {
  TEST_CASE("every shared file has the header facts SOURCES.md lists") {
    struct Facts {
      const char* file;
      int ityp, isym, mc;
      double dc;
      int ng;
      double dg, lampFlux, lastGamma;
      bool absolute;
      std::size_t storedPlanes;
      double storedFirst, storedLast;
      const char* symmetry;
    };
    const Facts facts[] = {
        {"eulumdat-luminance_sample_01.ldt", 2, 1, 24, 15, 37, 5, 4828, 180, false, 1, 0, 0, "rotational"},
        {"eulumdat-luminance_sample_02.ldt", 2, 2, 24, 15, 37, 5, 2112, 180, false, 13, 0, 180, "C0-C180"},
        {"eulumdat-luminance_sample_03.ldt", 2, 3, 24, 15, 37, 5, 609, 180, false, 13, 270, 90, "C90-C270"},
        {"eulumdat-luminance_sample_04.ldt", 2, 4, 24, 15, 37, 5, 12334, 180, false, 7, 0, 90, "quadrant"},
        {"eulumdat-luminance_sample_05.ldt", 2, 0, 24, 15, 37, 5, 9639, 180, false, 24, 0, 345, "none"},
        {"eulumdat-ugr_sample_11.ldt", 2, 4, 24, 15, 37, 5, 1000, 180, false, 7, 0, 90, "quadrant"},
        {"photometric-viewer_no_symmetry.ldt", 1, 0, 24, 90, 37, 2.5, 1000, 90, true, 24, 0, 345, "none"},
        {"photometric-viewer_symmetry_about_vertical_axis.ldt", 1, 1, 36, 10, 37, 2.5, 1000, 90, true, 1, 0,
         0, "rotational"},
        {"photometric-viewer_symmetry_to_c0c180.ldt", 1, 2, 36, 10, 37, 2.5, 1000, 90, true, 19, 0, 180,
         "C0-C180"},
        {"photometric-viewer_symmetry_to_c90c270.ldt", 1, 3, 36, 10, 37, 2.5, 1000, 90, true, 19, 270, 90,
         "C90-C270"},
        {"photometric-viewer_symmetry_to_c0c90c180c270.ldt", 1, 4, 36, 10, 37, 2.5, 1000, 90, true, 10, 0, 90,
         "quadrant"},
    };
    REQUIRE(std::size(facts) == kSharedFiles.size());
    for (const Facts& expected : facts) {
      INFO(expected.file);
      EulumdatFile ldt = sharedLdt(expected.file);
      CHECK(ldt.typeIndicator == expected.ityp);
      CHECK(ldt.symmetryIndicator == expected.isym);
      CHECK(ldt.cPlaneCount == expected.mc);
      CHECK(ldt.cPlaneStep == expected.dc);
      CHECK(ldt.gammaCount == expected.ng);
      CHECK(ldt.gammaStep == expected.dg);
      REQUIRE(ldt.lampSets.size() == 1);
      CHECK(ldt.lampSets[0].totalFluxLm == expected.lampFlux);
      CHECK(ldt.lampSets[0].lampCount == (expected.absolute ? -2 : 1));
      CHECK(ldt.absolutePhotometry() == expected.absolute);
      CHECK(ldt.cAngles.size() == static_cast<std::size_t>(expected.mc));
      CHECK(ldt.directRatios.size() == 10);
      CHECK(ldt.storedPlaneCount() == static_cast<int>(expected.storedPlanes));
      CHECK(ldt.intensities.size() == expected.storedPlanes * 37);

      PhotometricFile file = toPhotometricFile(ldt, expected.file);
      INFO(file.matrix.toString());
      CHECK(file.format == PhotometricFormat::Eulumdat);
      CHECK(file.version == "EULUMDAT");
      CHECK(symmetryName(file.symmetry) == expected.symmetry);
      CHECK(file.matrix.unit == IntensityUnit::Candela);
      CHECK(file.matrix.cCount() ==
            static_cast<std::size_t>(expected.mc));  // the full Mc list, even for Isym 1
      CHECK(file.matrix.gammaAngles.back() == expected.lastGamma);
      CHECK(file.storedCCount == expected.storedPlanes);
      CHECK(file.storedCFirst == expected.storedFirst);
      CHECK(file.storedCLast == expected.storedLast);
      CHECK(file.storedGammaCount == 37);
      CHECK(file.absolutePhotometry == expected.absolute);
      CHECK(file.lampCount == (expected.absolute ? 2 : 1));
      CHECK(file.multiplier == 1.0);
      if (expected.absolute)
        CHECK_FALSE(file.lampLumens.has_value());
      else
        CHECK(file.lampLumens == expected.lampFlux);
      CHECK(std::stod(metadata(file, "lamp set 1 total flux (lm)")) == expected.lampFlux);
    }
  }

  TEST_CASE("header text and dimensions of the shared files") {
    PhotometricFile viewer = sharedFile("photometric-viewer_no_symmetry.ldt");
    CHECK(viewer.manufacturer == "ACME Inc.");
    CHECK(viewer.luminaireName == "Dummy LDT file");
    CHECK(metadata(viewer, "measurement report") == "TESTREP1");
    CHECK(metadata(viewer, "luminaire number") == "BD0150");
    CHECK(metadata(viewer, "file name") == "BD0150.ldt");
    CHECK(metadata(viewer, "date/user") == "2023-05-01 Photometry");
    CHECK(metadata(viewer, "lamp set 1 lamp type") == "LED Module");
    CHECK(metadata(viewer, "lamp set 1 colour temperature") == "3000");
    CHECK(metadata(viewer, "lamp set 1 colour rendering") == "90");
    CHECK(metadata(viewer, "lamp set 1 wattage (W)") == "15");
    CHECK(metadata(viewer, "direct ratios k=0.6..5") ==
          "0.68625 0.75084 0.79474 0.85812 0.88165 0.91427 0.93412 0.95445 0.95865 0.96974");

    // SOURCES.md: sample_01 round D = 530 mm, 30.7 W; sample_02 1251 x 65 x 60 mm; sample_11
    // luminous area 1000 x 316 mm.
    EulumdatFile sample01 = sharedLdt("eulumdat-luminance_sample_01.ldt");
    CHECK(sample01.luminaireLength == 530);
    CHECK(sample01.luminaireWidth == 0);
    CHECK(sample01.luminousLength == 530);
    CHECK(sample01.lampSets[0].wattage == 30.7);
    CHECK(sample01.lampSets[0].lampType == "LED-Modul");
    EulumdatFile sample02 = sharedLdt("eulumdat-luminance_sample_02.ldt");
    CHECK(sample02.luminaireLength == 1251);
    CHECK(sample02.luminaireWidth == 65);
    CHECK(sample02.luminaireHeight == 60);
    EulumdatFile sample11 = sharedLdt("eulumdat-ugr_sample_11.ldt");
    CHECK(sample11.luminousLength == 1000);
    CHECK(sample11.luminousWidth == 316);
    CHECK(sample11.dateUser == "10.03.2010/CIE");
  }

  TEST_CASE("photometric-viewer files: the k-th stored value is raw[k mod 37] + k") {
    for (const char* name :
         {"photometric-viewer_no_symmetry.ldt", "photometric-viewer_symmetry_to_c0c180.ldt",
          "photometric-viewer_symmetry_to_c90c270.ldt", "photometric-viewer_symmetry_to_c0c90c180c270.ldt"}) {
      INFO(name);
      EulumdatFile ldt = sharedLdt(name);
      for (std::size_t k = 0; k < ldt.intensities.size(); ++k)
        CHECK(ldt.intensities[k] == doctest::Approx(kViewerRaw[k % 37] + static_cast<double>(k)));
    }
    EulumdatFile rotational = sharedLdt("photometric-viewer_symmetry_about_vertical_axis.ldt");
    REQUIRE(rotational.intensities.size() == 37);
    for (std::size_t j = 0; j < 37; ++j) CHECK(rotational.intensities[j] == kViewerRaw[j]);
  }

  TEST_CASE("photometric-viewer files: the symmetry rules hold in candela") {
    // 1000 lm and conversion factor 1: candela = cd/klm × 1000 / 1000, the file's numbers.
    auto stored = [](std::size_t plane, std::size_t j) {
      return kViewerRaw[j] + static_cast<double>(plane * 37 + j);
    };

    SUBCASE("Isym 1: every C in 0..350 equals raw") {
      CGammaMatrix m = sharedFile("photometric-viewer_symmetry_about_vertical_axis.ldt").matrix;
      REQUIRE(m.cCount() == 36);
      for (std::size_t i = 0; i < 36; ++i) {
        CHECK(m.cAngles[i] == doctest::Approx(10.0 * static_cast<double>(i)));
        for (std::size_t j = 0; j < 37; ++j) CHECK(m.at(i, j) == doctest::Approx(kViewerRaw[j]));
      }
    }
    SUBCASE("Isym 2: C0..C180 read directly, I(360 - C) = I(C)") {
      CGammaMatrix m = sharedFile("photometric-viewer_symmetry_to_c0c180.ldt").matrix;
      for (std::size_t p = 0; p <= 18; ++p)
        for (std::size_t j = 0; j < 37; ++j) {
          double c = 10.0 * static_cast<double>(p);
          CHECK(valueAt(m, c, j) == doctest::Approx(stored(p, j)));
          if (p > 0 && p < 18) CHECK(valueAt(m, 360 - c, j) == valueAt(m, c, j));
        }
    }
    SUBCASE("Isym 4: C0..C90 read directly, I(C) = I(180 - C) = I(180 + C) = I(360 - C)") {
      CGammaMatrix m = sharedFile("photometric-viewer_symmetry_to_c0c90c180c270.ldt").matrix;
      for (std::size_t p = 0; p <= 9; ++p)
        for (std::size_t j = 0; j < 37; ++j) {
          double c = 10.0 * static_cast<double>(p);
          CHECK(valueAt(m, c, j) == doctest::Approx(stored(p, j)));
          CHECK(valueAt(m, 180 - c, j) == valueAt(m, c, j));
          CHECK(valueAt(m, 180 + c, j) == valueAt(m, c, j));
          if (p > 0) CHECK(valueAt(m, 360 - c, j) == valueAt(m, c, j));
        }
    }
    SUBCASE("Isym 3: I(C) = I(180 - C), the block runs C270 -> C0 -> C90") {
      // The EULUMDAT definition Mc1 = 3 Mc/4 + 1 puts stored plane p at C 270 + 10 p (mod 360), so
      // C 90 + 10 m (m = 0..18) holds plane 18 - m. photometric-viewer's test reads plane p at
      // C 90 + 10 p instead: the mirror image about C0-C180, which Relux's table for sample_03
      // refutes (see "Relux luminance tables").
      CGammaMatrix m = sharedFile("photometric-viewer_symmetry_to_c90c270.ldt").matrix;
      for (std::size_t p = 0; p <= 18; ++p)
        for (std::size_t j = 0; j < 37; ++j) {
          double c = std::fmod(270.0 + 10.0 * static_cast<double>(p), 360.0);
          CHECK(valueAt(m, c, j) == doctest::Approx(stored(p, j)));
          CHECK(valueAt(m, 270.0 - 10.0 * static_cast<double>(p), j) == doctest::Approx(stored(p, j)));
        }
      for (double c = 0; c < 90; c += 10)
        for (std::size_t j = 0; j < 37; ++j) CHECK(valueAt(m, c, j) == valueAt(m, 180 - c, j));
    }
    SUBCASE("no symmetry: C 0..345 in 15 degree steps, whatever Dc says") {
      PhotometricFile file = sharedFile("photometric-viewer_no_symmetry.ldt");
      REQUIRE(file.matrix.cCount() == 24);
      for (std::size_t i = 0; i < 24; ++i) {
        CHECK(file.matrix.cAngles[i] == doctest::Approx(15.0 * static_cast<double>(i)));
        for (std::size_t j = 0; j < 37; ++j) CHECK(file.matrix.at(i, j) == doctest::Approx(stored(i, j)));
      }
      REQUIRE(file.warnings.size() == 1);
      CHECK(file.warnings[0].find("photometric-viewer_no_symmetry.ldt:5: Dc = 90") != std::string::npos);
      CHECK(file.warnings[0].find("step 15") != std::string::npos);
    }
  }

  TEST_CASE("the integrated flux agrees with the header DFF and LORL") {
    // Header DFF/LORL from SOURCES.md; "ours" are its trapezoid integrals (LOR, DFF in %), 0 where
    // it only says "within 1.2 % of the header LORL". luminousFlux sums cells that reach halfway
    // to the neighbours, a midpoint rule; on 5° γ steps it differs from a trapezoid by the
    // curvature term, a few tenths of a percent (0.18 and 0.10 points on sample_01 and sample_11).
    struct Ratios {
      const char* file;
      double headerDff, headerLorl, ourLor, ourDff;
    };
    const Ratios all[] = {
        {"eulumdat-luminance_sample_01.ldt", 89.3, 100, 100.3, 89.35},
        {"eulumdat-luminance_sample_02.ldt", 99.99, 100, 0, 0},
        {"eulumdat-luminance_sample_03.ldt", 100, 100, 0, 0},
        {"eulumdat-luminance_sample_04.ldt", 100, 100, 0, 0},
        {"eulumdat-luminance_sample_05.ldt", 100, 100, 0, 0},
        {"eulumdat-ugr_sample_11.ldt", 99.89, 64.97, 65.04, 99.89},
    };
    for (const Ratios& expected : all) {
      INFO(expected.file);
      EulumdatFile ldt = sharedLdt(expected.file);
      CHECK(ldt.downwardFluxFraction == expected.headerDff);
      CHECK(ldt.lightOutputRatio == expected.headerLorl);
      PhotometricFile file = toPhotometricFile(ldt, expected.file);
      FluxSplit split = fluxSplit(file.matrix);
      double lor = 100 * luminousFlux(file.matrix) / ldt.lampSets[0].totalFluxLm;
      double dff = 100 * split.downward / split.total;
      INFO("LOR " << lor << " %, DFF " << dff << " %");
      CHECK(std::abs(lor - expected.headerLorl) <= 1.2);
      CHECK(std::abs(dff - expected.headerDff) <= 0.5);
      if (expected.ourLor > 0) {
        CHECK(std::abs(lor - expected.ourLor) <= 0.5);
        CHECK(std::abs(dff - expected.ourDff) <= 0.5);
      }
    }
  }

  TEST_CASE("Relux luminance tables: luminance = I / projected luminous area") {
    // reference/eulumdat-luminance_relux_reference.json: Relux Desktop luminance (cd/m²) at C 0..345
    // × γ 65..85, with its stated tolerance (±3 %, or ±10 cd/m² near zero).
    nlohmann::json reference = nlohmann::json::parse(
        readFile(test::sharedData("photometry/reference/eulumdat-luminance_relux_reference.json")));
    const double relative = reference["tolerance"]["relative_percent"].get<double>() / 100;
    const double absolute = reference["tolerance"]["absolute_cd_m2"].get<double>();
    REQUIRE(relative == doctest::Approx(0.03));
    const std::vector<double> cPlanes = reference["grid"]["c_planes_deg"].get<std::vector<double>>();
    REQUIRE(cPlanes.size() == 24);
    for (int sample = 1; sample <= 5; ++sample) {
      std::string name = "sample_0" + std::to_string(sample);
      INFO(name);
      EulumdatFile ldt = sharedLdt("eulumdat-luminance_" + name + ".ldt");
      CGammaMatrix m = toPhotometricFile(ldt, name).matrix;
      const nlohmann::json& table = reference["samples"][name]["table"];
      REQUIRE(table.size() == 5);
      int compared = 0;
      for (const auto& [gammaKey, row] : table.items()) {
        double gamma = std::stod(gammaKey);
        std::size_t j = static_cast<std::size_t>(
            std::find(m.gammaAngles.begin(), m.gammaAngles.end(), gamma) - m.gammaAngles.begin());
        REQUIRE(j < m.gammaCount());
        for (std::size_t k = 0; k < cPlanes.size(); ++k) {
          double relux = row[k].get<double>();
          double ours = valueAt(m, cPlanes[k], j) / projectedLuminousArea(ldt, cPlanes[k], gamma);
          INFO("C " << cPlanes[k] << ", gamma " << gamma << ": ours " << ours << ", Relux " << relux);
          CHECK(std::abs(ours - relux) <= std::max(absolute, relative * relux));
          ++compared;
        }
      }
      CHECK(compared == 120);
    }
    // sample_01 (SOURCES.md's example): 2257 cd/m² at γ 65 on every plane.
    EulumdatFile sample01 = sharedLdt("eulumdat-luminance_sample_01.ldt");
    CGammaMatrix round = toPhotometricFile(sample01, "sample_01").matrix;
    for (double c : cPlanes)
      CHECK(valueAt(round, c, 13) / projectedLuminousArea(sample01, c, 65) ==
            doctest::Approx(2257).epsilon(0.03));
    // sample_03 (Isym 3) decides the order of the stored block: the mirror image photometric-viewer
    // would read (I at 360 - C) misses Relux by a factor of three at C 15, γ 65.
    EulumdatFile sample03 = sharedLdt("eulumdat-luminance_sample_03.ldt");
    CGammaMatrix isym3 = toPhotometricFile(sample03, "sample_03").matrix;
    double reluxC15 = reference["samples"]["sample_03"]["table"]["65"][1].get<double>();
    CHECK(reluxC15 == 6195);
    CHECK(valueAt(isym3, 15, 13) / projectedLuminousArea(sample03, 15, 65) ==
          doctest::Approx(reluxC15).epsilon(0.03));
    CHECK(valueAt(isym3, 345, 13) / projectedLuminousArea(sample03, 15, 65) < 0.5 * reluxC15);
  }

  TEST_CASE("round trip parse -> formatEulumdat -> parse keeps every candela value") {
    for (const std::string& name : kSharedFiles) {
      INFO(name);
      PhotometricFile original = sharedFile(name);
      std::string written = formatEulumdat(original);
      EulumdatFile rewritten = parseEulumdat(written, "rewritten.ldt");
      PhotometricFile again = toPhotometricFile(rewritten, "rewritten.ldt");
      INFO(original.matrix.toString() << " vs " << again.matrix.toString());
      REQUIRE(again.matrix.sameGrid(original.matrix));
      for (std::size_t k = 0; k < original.matrix.values.size(); ++k)
        CHECK(again.matrix.values[k] == doctest::Approx(original.matrix.values[k]).epsilon(1e-4));
      // The symmetry, the counts and the header survive.
      CHECK(again.symmetry == original.symmetry);
      CHECK(again.storedCCount == original.storedCCount);
      CHECK(rewritten.cPlaneCount == static_cast<int>(original.matrix.cCount()));
      CHECK(again.absolutePhotometry == original.absolutePhotometry);
      CHECK(again.lampCount == original.lampCount);
      CHECK(again.lampLumens == original.lampLumens);
      CHECK(again.manufacturer == original.manufacturer);
      CHECK(again.luminaireName == original.luminaireName);
      for (const char* key :
           {"measurement report", "luminaire number", "date/user", "luminaire length/diameter (mm)",
            "luminous area width (mm)", "luminous area height C90 (mm)", "downward flux fraction DFF (%)",
            "light output ratio LORL (%)", "lamp set 1 lamp type", "lamp set 1 wattage (W)",
            "lamp set 1 colour temperature", "direct ratios k=0.6..5"})
        CHECK(metadata(again, key) == metadata(original, key));
      // Ityp survives unless it contradicts the symmetry (photometric-viewer's Ityp 1 with Isym != 1).
      if (original.symmetry == CSymmetry::Rotational || name.rfind("eulumdat", 0) == 0)
        CHECK(rewritten.typeIndicator == std::stoi(metadata(original, "type indicator Ityp")));
      else
        CHECK(rewritten.typeIndicator == 3);
      // A standard file: CRLF endings, short lines.
      std::size_t lineCount = 0, start = 0;
      for (std::size_t end; (end = written.find("\r\n", start)) != std::string::npos; start = end + 2) {
        CHECK(end - start <= 78);
        ++lineCount;
      }
      CHECK(start == written.size());
      CHECK(static_cast<std::size_t>(std::count(written.begin(), written.end(), '\n')) == lineCount);
      CHECK(lineCount == 42 + original.matrix.cCount() + original.matrix.gammaCount() +
                             original.storedCCount * original.matrix.gammaCount());
    }
  }

  TEST_CASE("formatEulumdat keeps every lamp set, block-wise") {
    // Two sets (field 26 block-wise: counts, types, fluxes, colour temperatures, renderings,
    // wattages); before, a write kept the first only.
    LdtLines two;
    two.set(26, "2");
    std::vector<std::string> sets = {"1", "3", "LED", "Halogen", "2000", "500", "3000K", "2800K", "80", "100", "20", "35"};
    two.lines.erase(two.lines.begin() + 26, two.lines.begin() + 32);
    two.lines.insert(two.lines.begin() + 26, sets.begin(), sets.end());
    PhotometricFile file = toPhotometricFile(parseEulumdat(two.text(), "two.ldt"), "two.ldt");
    CHECK(metadata(file, "lamp sets") == "2");
    EulumdatFile again = parseEulumdat(formatEulumdat(file), "again.ldt");
    REQUIRE(again.lampSets.size() == 2);
    CHECK(again.lampSets[0].lampCount == 1);
    CHECK(again.lampSets[1].lampCount == 3);
    CHECK(again.lampSets[0].lampType == "LED");
    CHECK(again.lampSets[1].lampType == "Halogen");
    CHECK(again.lampSets[0].totalFluxLm == 2000);
    CHECK(again.lampSets[1].totalFluxLm == 500);
    CHECK(again.lampSets[1].colourTemperature == "2800K");
    CHECK(again.lampSets[1].colourRendering == "100");
    CHECK(again.lampSets[0].wattage == 20);
    CHECK(again.lampSets[1].wattage == 35);
    // The intensities relate to the first set's flux, as before.
    PhotometricFile back = toPhotometricFile(again, "again.ldt");
    for (std::size_t k = 0; k < file.matrix.values.size(); ++k)
      CHECK(back.matrix.values[k] == doctest::Approx(file.matrix.values[k]).epsilon(1e-9));
  }

  TEST_CASE("formatEulumdat chooses Isym from the matrix and stores the right planes") {
    struct Case {
      CSymmetry symmetry;
      int isym;
      double (*value)(double c, double gamma);
    };
    const Case cases[] = {
        {CSymmetry::None, 0,
         [](double c, double g) { return 100 + 40 * std::cos(radians(c - 30)) * std::sin(radians(g)); }},
        {CSymmetry::Rotational, 1, [](double, double g) { return 100 + 50 * std::cos(radians(g)); }},
        {CSymmetry::BilateralC0C180, 2,
         [](double c, double g) { return 100 + 40 * std::cos(radians(c)) * std::sin(radians(g)); }},
        {CSymmetry::BilateralC90C270, 3,
         [](double c, double g) { return 100 + 40 * std::sin(radians(c)) * std::sin(radians(g)); }},
        {CSymmetry::Quadrant, 4,
         [](double c, double g) { return 100 + 40 * std::cos(radians(2 * c)) * std::sin(radians(g)); }},
    };
    for (const Case& test : cases) {
      INFO("Isym " << test.isym);
      PhotometricFile file;
      file.matrix = makeGridMatrix(24, 19);
      for (std::size_t i = 0; i < 24; ++i)
        for (std::size_t j = 0; j < 19; ++j)
          file.matrix.at(i, j) = test.value(file.matrix.cAngles[i], file.matrix.gammaAngles[j]);
      file.lampLumens = 5000;
      std::string written = formatEulumdat(file);
      EulumdatFile ldt = parseEulumdat(written, "written.ldt");
      CHECK(ldt.symmetryIndicator == test.isym);
      CHECK(ldt.typeIndicator == (test.isym == 1 ? 1 : 3));
      CHECK(ldt.cPlaneCount == 24);
      CHECK(ldt.cPlaneStep == 15);
      CHECK(ldt.gammaCount == 19);
      CHECK(ldt.gammaStep == 10);
      CHECK(ldt.lampSets.at(0).totalFluxLm == 5000);
      CHECK(ldt.conversionFactor == 1);
      // The first stored plane in cd/klm: C0, or C270 for Isym 3.
      double firstC = test.isym == 3 ? 270 : 0;
      for (std::size_t j = 0; j < 19; ++j)
        CHECK(ldt.intensities[j] ==
              doctest::Approx(test.value(firstC, 10.0 * static_cast<double>(j)) * 1000 / 5000));
      PhotometricFile again = toPhotometricFile(ldt, "written.ldt");
      CHECK(again.symmetry == test.symmetry);
      for (std::size_t k = 0; k < file.matrix.values.size(); ++k)
        CHECK(again.matrix.values[k] == doctest::Approx(file.matrix.values[k]).epsilon(1e-8));
    }
  }

  TEST_CASE("formatEulumdat writes C and gamma lists that begin at 0 deg, as fields 28 and 29 require") {
    SUBCASE("a 90-180 deg uplight: dark rows at 0 and just below the horizon, the flux kept to 0.1 %") {
      PhotometricFile file;
      file.matrix = makeGridMatrix(8, 3, 90.0, 180.0, 0.0);
      file.matrix.horizonBounded = true;  // as an IES or EULUMDAT 90-180 table reads
      for (std::size_t i = 0; i < 8; ++i)
        for (std::size_t j = 0; j < 3; ++j) file.matrix.at(i, j) = 100.0 + 10.0 * static_cast<double>(j);
      const double flux = luminousFlux(file.matrix);
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "up.ldt");
      REQUIRE(ldt.gammaAngles.size() == 5);
      CHECK(ldt.gammaAngles[0] == 0.0);
      CHECK(ldt.gammaAngles[1] == doctest::Approx(90.0 - 0.045));
      CHECK(ldt.gammaAngles[2] == 90.0);
      CHECK(ldt.gammaAngles[4] == 180.0);
      PhotometricFile again = toPhotometricFile(ldt, "up.ldt");
      for (std::size_t j = 0; j < 3; ++j) CHECK(again.matrix.at(3, j + 2) == doctest::Approx(file.matrix.at(3, j)).epsilon(1e-8));
      CHECK(again.matrix.at(3, 0) == 0.0);
      CHECK(again.matrix.at(3, 1) == 0.0);
      CHECK(luminousFlux(again.matrix) == doctest::Approx(flux).epsilon(1e-3));
      CHECK(luminousFlux(again.matrix) != doctest::Approx(flux).epsilon(1e-9));  // (the sliver below 90 deg)
    }
    SUBCASE("one C plane (an IES file's rotational profile): Isym 1 with Mc 24 and Dc 15, as real files write it") {
      PhotometricFile file;
      file.matrix = makeGridMatrix(1, 19, 0.0, 180.0, 0.0);
      for (std::size_t j = 0; j < 19; ++j) file.matrix.at(0, j) = 100.0 + 5.0 * static_cast<double>(j);
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "one.ldt");
      CHECK(ldt.symmetryIndicator == 1);
      CHECK(ldt.cPlaneCount == 24);
      CHECK(ldt.cPlaneStep == 15);
      CHECK(ldt.gammaStep == 10);
      PhotometricFile again = toPhotometricFile(ldt, "one.ldt");
      REQUIRE(again.matrix.cCount() == 24);
      for (std::size_t i = 0; i < 24; ++i)
        for (std::size_t j = 0; j < 19; ++j) CHECK(again.matrix.at(i, j) == doctest::Approx(file.matrix.at(0, j)).epsilon(1e-8));
      CHECK(luminousFlux(again.matrix) == doctest::Approx(luminousFlux(file.matrix)).epsilon(1e-8));
      // The one plane at another C is the same rotational profile.
      file.matrix.cAngles = {30.0};
      EulumdatFile at30 = parseEulumdat(formatEulumdat(file), "one.ldt");
      CHECK(at30.symmetryIndicator == 1);
      CHECK(at30.cPlaneCount == 24);
      CHECK(at30.cAngles.front() == 0.0);
    }
    SUBCASE("C planes from 45 deg: a C0 plane interpolated between C315 and C45, the flux kept") {
      PhotometricFile file;
      file.matrix = makeGridMatrix(4, 3, 0.0, 90.0, 0.0);
      file.matrix.cAngles = {45.0, 135.0, 225.0, 315.0};
      for (std::size_t i = 0; i < 4; ++i)
        for (std::size_t j = 0; j < 3; ++j) file.matrix.at(i, j) = 100.0 * static_cast<double>(i + 1) - 10.0 * static_cast<double>(j);
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "c45.ldt");
      REQUIRE(ldt.cAngles.size() == 5);
      CHECK(ldt.cAngles[0] == 0.0);
      CHECK(ldt.cAngles[1] == 45.0);
      CHECK(ldt.symmetryIndicator == 0);
      PhotometricFile again = toPhotometricFile(ldt, "c45.ldt");
      for (std::size_t j = 0; j < 3; ++j) {
        CHECK(again.matrix.at(0, j) == doctest::Approx(0.5 * (file.matrix.at(0, j) + file.matrix.at(3, j))).epsilon(1e-8));
        for (std::size_t i = 0; i < 4; ++i) CHECK(again.matrix.at(i + 1, j) == doctest::Approx(file.matrix.at(i, j)).epsilon(1e-8));
      }
      CGammaMatrix asRead = file.matrix;
      asRead.horizonBounded = true;
      CHECK(luminousFlux(again.matrix) == doctest::Approx(luminousFlux(asRead)).epsilon(1e-8));  // (9 digits written)
    }
  }

  TEST_CASE("formatEulumdat: flux, DFF and LORL from the matrix when the file does not know them") {
    // Isotropic 1000/(4π) cd over the whole sphere holds 1000 lm (the cell rule is exact for a
    // constant), half of it downward.
    PhotometricFile file;
    file.matrix = makeGridMatrix(24, 37, 0, 180, 1000 / (4 * kPi));
    SUBCASE("rated lamp lumens: LORL = luminaire flux / lamp flux") {
      file.lampLumens = 2000;
      file.lampCount = 3;
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.downwardFluxFraction == doctest::Approx(50).epsilon(1e-6));
      CHECK(ldt.lightOutputRatio == doctest::Approx(50).epsilon(1e-6));
      CHECK(ldt.lampSets.at(0).totalFluxLm == 2000);
      CHECK(ldt.lampSets.at(0).lampCount == 3);
      CHECK(ldt.intensities.at(0) == doctest::Approx(1000 / (4 * kPi) * 1000 / 2000).epsilon(1e-8));
      // Fields the file does not know: "unknown", not the tool's name (a converted measurement
      // is not the tool's; what design and simulate write names itself).
      CHECK(ldt.company == "unknown");
      CHECK(ldt.luminaireName == "unknown");
      CHECK(ldt.measurementReport == "unknown");
      CHECK(ldt.lampSets.at(0).lampType == "unknown");
    }
    SUBCASE("absolute photometry: the matrix's own flux, a negative lamp count") {
      file.absolutePhotometry = true;
      file.lampCount = 2;
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.lampSets.at(0).lampCount == -2);
      CHECK(ldt.absolutePhotometry());
      CHECK(ldt.lampSets.at(0).totalFluxLm == doctest::Approx(1000).epsilon(1e-9));
      CHECK(ldt.lightOutputRatio == doctest::Approx(100).epsilon(1e-9));
      PhotometricFile again = toPhotometricFile(ldt, "written.ldt");
      CHECK(again.absolutePhotometry);
      CHECK(again.matrix.values.at(5) == doctest::Approx(1000 / (4 * kPi)).epsilon(1e-8));
    }
    SUBCASE("a cd/klm matrix is written as it is, against 1000 lm") {
      file.matrix.unit = IntensityUnit::CandelaPerKilolumen;
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.lampSets.at(0).totalFluxLm == 1000);
      CHECK(ldt.intensities.at(0) == doctest::Approx(1000 / (4 * kPi)).epsilon(1e-8));
    }
    SUBCASE("a 0-90 grid: DFF and LORL as the table reads back, one hemisphere") {
      // The tool's own 0–90° grid (its last cell half a step past the horizon, 8 % upward at a
      // 10° step); the file read back holds 2π · 100 lm, all downward.
      file.matrix = makeGridMatrix(24, 10, 0, 90, 100.0);
      file.lampLumens = 1000;
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.downwardFluxFraction == doctest::Approx(100).epsilon(1e-9));
      CHECK(ldt.lightOutputRatio == doctest::Approx(100 * 2 * kPi * 100 / 1000).epsilon(1e-9));
      CHECK(luminousFlux(toPhotometricFile(ldt, "written.ldt").matrix) == doctest::Approx(2 * kPi * 100).epsilon(1e-9));
    }
    SUBCASE("even planes that do not start at C 0 or gamma 0 get a C0 plane and a gamma 0 row, Dc = 0 and Dg = 0") {
      // Dc 10 with planes at 5, 15, … turned the luminaire by 5° in readers placing plane i at i · Dc;
      // the lists begin at 0° (fields 28 and 29), so the steps are uneven.
      file.matrix = makeGridMatrix(36, 10, 90.0, 180.0, 5.0);
      for (double& c : file.matrix.cAngles) c += 5.0;
      file.matrix.at(3, 4) = 8.0;  // no symmetry
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.cPlaneStep == 0);
      CHECK(ldt.gammaStep == 0);
      CHECK(ldt.cAngles.front() == 0.0);
      CHECK(ldt.cAngles.at(1) == 5.0);
      CHECK(ldt.gammaAngles.front() == 0.0);
      CHECK(ldt.gammaAngles.at(2) == 90.0);
      file.matrix = makeGridMatrix(36, 19, 0.0, 180.0, 5.0);
      file.matrix.at(3, 4) = 8.0;
      EulumdatFile fromZero = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(fromZero.cPlaneStep == 10);
      CHECK(fromZero.gammaStep == 10);
    }
    SUBCASE("an uneven grid gets Dc = 0 and Dg = 0") {
      file.matrix.cAngles = {0, 10, 45, 90, 200, 300};
      file.matrix.gammaAngles = {0, 30, 45, 90, 180};
      file.matrix.values.assign(30, 7.0);
      file.matrix.at(1, 2) = 9.0;  // no symmetry
      EulumdatFile ldt = parseEulumdat(formatEulumdat(file), "written.ldt");
      CHECK(ldt.symmetryIndicator == 0);
      CHECK(ldt.cPlaneStep == 0);
      CHECK(ldt.gammaStep == 0);
      CHECK(ldt.cAngles == file.matrix.cAngles);
      CHECK(toPhotometricFile(ldt, "written.ldt").matrix.at(1, 2) == doctest::Approx(9.0).epsilon(1e-8));
    }
  }

  TEST_CASE("Latin-1 text is read as UTF-8 and written back as Latin-1") {
    LdtLines lines;
    lines.set(1, "Lichttechnik M\xFCller GmbH")
        .set(9,
             "Stra\xDF"
             "enleuchte \xB5"
             "D 5\xB0");
    EulumdatFile ldt = parseEulumdat(lines.text(), "t.ldt");
    CHECK(ldt.company == "Lichttechnik M\u00FCller GmbH");
    CHECK(ldt.luminaireName == "Stra\u00DFenleuchte \u00B5D 5\u00B0");

    PhotometricFile file = toPhotometricFile(ldt, "t.ldt");
    std::string written = formatEulumdat(file);
    CHECK(written.rfind("Lichttechnik M\xFCller GmbH\r\n", 0) == 0);
    CHECK(written.find("\r\nStra\xDF"
                       "enleuchte \xB5"
                       "D 5\xB0\r\n") != std::string::npos);
    CHECK(parseEulumdat(written, "again.ldt").luminaireName == ldt.luminaireName);

    // Characters Latin-1 lacks become '?'; control characters become spaces; fields stop at 78.
    file.manufacturer = "M\u00FCller \u2013 \u65E5\u672C";
    file.luminaireName = "line\none\t" + std::string(100, 'x');
    EulumdatFile again = parseEulumdat(formatEulumdat(file), "again.ldt");
    CHECK(again.company == "M\u00FCller ? ??");
    CHECK(again.luminaireName == "line one " + std::string(69, 'x'));
    // … and each such field is named for a warning (the IES writer's ASCII warnings' match), the
    // Latin-1 ones not: 3 characters in the company, none in the name.
    CHECK(eulumdatReplacedCharacters(file) ==
          std::vector<std::string>{"the company written with '?' for 3 characters Latin-1 lacks"});
    file.manufacturer = "M\u00FCller";
    CHECK(eulumdatReplacedCharacters(file).empty());

    // A UTF-8 byte-order mark says the text is UTF-8 already.
    LdtLines utf8;
    utf8.set(1, "M\u00FCller");
    CHECK(parseEulumdat("\xEF\xBB\xBF" + utf8.text(), "bom.ldt").company == "M\u00FCller");
  }

  TEST_CASE("layout tolerance: line endings, spacing, decimal commas, numbers spread over lines") {
    const LdtLines base;
    const CGammaMatrix expected = toPhotometricFile(parseEulumdat(base.text(), "t.ldt"), "t.ldt").matrix;
    REQUIRE(expected.cCount() == 4);
    CHECK(expected.at(2, 1) == 2 * 121.0);  // 2000 lm: candela = 2 x cd/klm

    auto sameMatrix = [&](const std::string& text) {
      CGammaMatrix m = toPhotometricFile(parseEulumdat(text, "t.ldt"), "t.ldt").matrix;
      CHECK(m.sameGrid(expected));
      CHECK(m.values == expected.values);
    };
    std::string lf = base.text();
    sameMatrix(base.text("\r\n"));
    sameMatrix(base.text("\r"));
    sameMatrix(lf.substr(0, lf.size() - 1));  // no final newline
    sameMatrix(lf + "\n\n  \n");              // trailing blank lines
    sameMatrix(base.text("   \t\r\n"));       // trailing spaces
    LdtLines comma = base;
    comma.set(5, "90,0").set(29, "2000,0").set(44, "90,0").set(50, "100,0");
    sameMatrix(comma.text());
    // The blocks (fields 27–30) may hold several numbers a line, and blank lines.
    std::string spread;
    for (std::size_t k = 0; k < 32; ++k) spread += base.lines[k] + "\n";
    for (std::size_t k = 32; k < base.lines.size(); ++k)
      spread += base.lines[k] + ((k % 5 == 4) ? "\n\n" : "  ");
    sameMatrix(spread);
  }

  TEST_CASE("stored planes by symmetry indicator, with Isym 3 wrapping from C270 to C90") {
    EulumdatFile ldt;
    ldt.cPlaneCount = 24;
    for (int isym = 0; isym <= 4; ++isym) {
      ldt.symmetryIndicator = isym;
      const int expected[] = {24, 1, 13, 13, 7};
      CHECK(ldt.storedPlaneCount() == expected[isym]);
    }
    ldt.symmetryIndicator = 3;
    for (int i = 0; i < 24; ++i) ldt.cAngles.push_back(15.0 * i);
    CHECK(ldt.firstStoredPlane() == 18);
    CHECK(ldt.storedPlaneIndex(5) == 23);
    CHECK(ldt.storedPlaneIndex(6) == 0);
    CHECK(ldt.storedPlaneIndex(12) == 6);

    // Mc 4, Isym 3: the three stored planes are C270, C0, C90; C180 mirrors C0.
    LdtLines lines;
    lines.set(3, "3").keepFirst(58);
    CGammaMatrix m = toPhotometricFile(parseEulumdat(lines.text(), "t.ldt"), "t.ldt").matrix;
    for (std::size_t j = 0; j < 3; ++j) {
      const double offset = static_cast<double>(j);
      CHECK(valueAt(m, 270, j) == 2 * (100 + offset));
      CHECK(valueAt(m, 0, j) == 2 * (110 + offset));
      CHECK(valueAt(m, 90, j) == 2 * (120 + offset));
      CHECK(valueAt(m, 180, j) == 2 * (110 + offset));
    }
  }

  TEST_CASE("malformed EULUMDAT files are refused with the line") {
    struct Bad {
      std::string text;
      const char* message;
    };
    const LdtLines base;
    auto with = [&](std::size_t line, std::string text) {
      return LdtLines(base).set(line, std::move(text)).text();
    };
    auto upTo = [&](std::size_t lastLine) { return LdtLines(base).keepFirst(lastLine).text(); };
    const Bad cases[] = {
        {"", "t.ldt:1: empty file"},
        {" \n\n\t\n", "t.ldt:1: empty file"},
        {std::string("\x7f"
                     "ELF\x02\x01\x01\0\0\0",
                     10),
         "t.ldt:1: binary data"},
        {std::string("company\n1\n\0\0\0", 13), "t.ldt:3: binary data"},
        {upTo(10), "t.ldt:10: expected the file name (field 11), found end of file"},
        {upTo(25), "t.ldt:25: expected the number of lamp sets n (field 26), found end of file"},
        {upTo(26),
         "t.ldt:26: expected the number of lamps of lamp set 1 (field 26a), found end of file (n = 1 lamp"},
        {upTo(29), "t.ldt:29: expected the colour temperature of lamp set 1 (field 26d), found end of file"},
        {upTo(36),
         "t.ldt:36: expected direct ratio 5 of 10 (field 27), found end of file (Mc = 4 and Ng = 3 need 17"},
        {upTo(45), "t.ldt:45: expected C angle 4 of 4 (field 28), found end of file"},
        {upTo(55),
         "t.ldt:55: expected the intensity at C 180, gamma 0 (field 30, value 7 of 12), found end of file"},
        {with(2, "5"), "t.ldt:2: the type indicator Ityp (field 2) 5 is outside [0, 3]"},
        {with(2, "1.5"), "t.ldt:2: expected the type indicator Ityp (field 2) (an integer), found 1.5"},
        {with(3, "7"), "t.ldt:3: the symmetry indicator Isym (field 3) 7 is outside [0, 4]"},
        {with(3, "-1"), "t.ldt:3: the symmetry indicator Isym (field 3) -1 is outside [0, 4]"},
        {with(4, "-4"), "t.ldt:4: the number of C planes Mc (field 4) -4 is outside [1, "},
        {with(4, "0"), "t.ldt:4: the number of C planes Mc (field 4) 0 is outside [1, "},
        {with(4, "1000000000"),
         "t.ldt:61: expected C angle 20 of 1000000000 (field 28), found end of file (Mc = "
         "1000000000 and Ng = 3 need 1000000013 numbers in fields 27-29, 29 remain)"},
        {with(6, "1000000000"),
         "t.ldt:61: expected gamma angle 16 of 1000000000 (field 29), found end of file"},
        {with(6, "0"), "t.ldt:6: the number of gamma angles Ng (field 6) 0 is outside [1, "},
        {LdtLines(base).set(3, "2").set(4, "3").text(),
         "t.ldt:4: Isym 2 stores Mc/2 + 1 planes, so Mc must be even"},
        {LdtLines(base).set(3, "4").set(4, "6").text(),
         "t.ldt:4: Isym 4 stores Mc/4 + 1 planes (C0 to C90), so Mc"},
        {with(5, "abc"), "t.ldt:5: expected the C plane step Dc (field 5) (a finite number), found 'abc'"},
        {with(5, ""), "t.ldt:5: expected the C plane step Dc (field 5), found an empty line"},
        {with(5, "90 3"),
         "t.ldt:5: expected the C plane step Dc (field 5) (one number a line), found '90 3'"},
        {with(5, "-15"), "t.ldt:5: the C plane step Dc -15 is outside [0, 360]"},
        {with(7, "inf"), "t.ldt:7: expected the gamma step Dg (field 7) (a finite number), found 'inf'"},
        {with(7, "nan"), "t.ldt:7: expected the gamma step Dg (field 7) (a finite number), found 'nan'"},
        {with(13, "1e999"), "t.ldt:13: expected the luminaire length/diameter (field 13) (a finite number)"},
        {with(24, "0"), "t.ldt:24: the conversion factor for intensities must be positive, found 0"},
        {with(26, "0"), "t.ldt:26: the number of lamp sets n (field 26) 0 is outside [1, "},
        {with(26, "1000000000"),
         "t.ldt:61: expected the number of lamps of lamp set 36 (field 26a), found end of file "
         "(n = 1000000000 lamp sets need 6000000000 lines, 35 remain)"},
        {with(27, "x"), "t.ldt:27: expected the number of lamps of lamp set 1 (field 26a) (a finite number)"},
        {with(29, "0"),
         "t.ldt:29: the total flux of lamp set 1 must be positive (it turns cd/klm into cd), found 0"},
        {with(35, "0.5.5"),
         "t.ldt:35: expected direct ratio 3 of 10 (field 27) (a finite number), found '0.5.5'"},
        {with(44, "0"), "t.ldt:44: C angles must ascend strictly: 0 after 0"},
        {with(46, "360"), "t.ldt:46: C angle 360 is outside [0, 360)"},
        {with(49, "190"), "t.ldt:49: gamma angle 190 is outside [0, 180]"},
        {with(48, "-1"), "t.ldt:48: gamma angle -1 is outside [0, 180]"},
        {with(48, "0"), "t.ldt:48: gamma angles must ascend strictly: 0 after 0"},
        {with(52, "nan"),
         "t.ldt:52: expected the intensity at C 0, gamma 180 (field 30, value 3 of 12) (a finite number), "
         "found 'nan'"},
        {with(52, "-3"), "t.ldt:52: negative intensity -3"},
        {with(52, "1,2,3"),
         "t.ldt:52: expected the intensity at C 0, gamma 180 (field 30, value 3 of 12) (a finite number), "
         "found '1,2,3'"},
        {base.text() + "42\n", "t.ldt:62: unexpected '42' after the 12 intensities of field 30"},
        {with(61, "131 junk"), "t.ldt:61: unexpected 'junk' after the 12 intensities"},
        {LdtLines(base).set(3, "3").set(46, "260").keepFirst(58).text(),
         "t.ldt:43: Isym 3 stores the 3 planes C270 through C0 to C90, but C 270 is not among the listed C "
         "angles"},
        {LdtLines(base).set(3, "2").set(45, "170").keepFirst(58).text(),
         "t.ldt:45: Isym 2 stores the 3 planes C0 to C180, but stored plane 3 is C170"},
        {LdtLines(base).set(3, "4").set(43, "10").keepFirst(55).text(),
         "t.ldt:43: Isym 4 stores the 2 planes C0 to C90, but the listed C angles start at 10"},
    };
    for (const Bad& bad : cases) {
      INFO(quoteForMessage(bad.text, 200));
      CHECK_THROWS_WITH_AS(parseEulumdat(bad.text, "t.ldt"), doctest::Contains(bad.message), InputError);
    }
  }

  TEST_CASE("a lamp set of 0 lamps with a flux is read and said (it was read without a word)") {
    const LdtLines base;
    const EulumdatFile none = parseEulumdat(LdtLines(base).set(27, "0").text(), "t.ldt");
    REQUIRE(none.warnings.size() == 1);
    CHECK(none.warnings[0].find("t.ldt: lamp set 1 has 0 lamps (field 26a) but a total flux of ") == 0);
    CHECK(parseEulumdat(base.text(), "t.ldt").warnings.empty());
  }

  TEST_CASE("a broken angle list names the count (Mc, Ng) that may not match, with its line") {
    const LdtLines base;
    // Ng 3 -> 4: the first intensity (100) is read as the fourth gamma angle.
    CHECK_THROWS_WITH_AS(parseEulumdat(LdtLines(base).set(6, "4").text(), "t.ldt"),
                         "t.ldt:50: gamma angles must ascend strictly: 100 after 180 (Ng = 4 gamma angles declared on "
                         "line 6: is the count too large, or Mc = 4 on line 4 too small?)",
                         InputError);
    // Mc 4 -> 5: the first gamma angle (0) is read as the fifth C angle.
    CHECK_THROWS_WITH_AS(parseEulumdat(LdtLines(base).set(4, "5").text(), "t.ldt"),
                         "t.ldt:47: C angles must ascend strictly: 0 after 270 (Mc = 5 C angles declared on line 4: "
                         "is the count too large?)",
                         InputError);
  }

  TEST_CASE("an empty line among the numbers is named as the empty field, not the end of the file") {
    const LdtLines base;
    // Intensity 5 (line 54) left empty: the values after it come a line early, one is missing at the end.
    CHECK_THROWS_WITH_AS(parseEulumdat(LdtLines(base).set(54, "").text(), "t.ldt"),
                         "t.ldt:54: empty field where the intensity at C 90, gamma 90 (field 30, value 5 of 12) was "
                         "expected (EULUMDAT holds one value a line; the values after it came a line early, and the file "
                         "ended at line 61 without the intensity at C 270, gamma 180 (field 30, value 12 of 12))",
                         InputError);
    // An empty gamma angle: the first intensity becomes the last gamma angle; both are said.
    CHECK_THROWS_WITH_AS(parseEulumdat(LdtLines(base).set(48, " ").text(), "t.ldt"),
                         doctest::Contains("t.ldt:50: gamma angles must ascend strictly: 100 after 180 (Ng = 3 gamma angles declared on "
                                           "line 6: is the count too large, or Mc = 4 on line 4 too small?) (line 48 is "
                                           "empty where gamma angle 2 of 3 (field 29) was expected"),
                         InputError);
    // A file cut short that ends with a blank line is short, not one with an empty field (no value came after it).
    LdtLines cut(base);
    cut.keepFirst(59);
    cut.lines.push_back("");
    CHECK_THROWS_WITH_AS(parseEulumdat(cut.text(), "t.ldt"),
                         doctest::Contains("expected the intensity at C 270, gamma 90 (field 30, value 11 of 12), found end of file"),
                         InputError);
    // Blank lines in a file whose numbers are all there still read (the layout test's spread file).
    CHECK(parseEulumdat(LdtLines(base).set(49, "180\n").text(), "t.ldt").intensities.size() == 12);
  }

  TEST_CASE("an intensity above 1e12 cd once scaled is refused naming its line") {
    // Line 52: field 30's third value; the lamp set's 2 000 lm doubles the cd/klm.
    const EulumdatFile big = parseEulumdat(LdtLines().set(52, "6e11").text(), "t.ldt");
    CHECK_THROWS_WITH_AS(toPhotometricFile(big, "t.ldt"),
                         "t.ldt:52: the intensity 6e+11 cd/klm (1.2e+12 cd) is above 1e12 cd (no luminaire comes near)",
                         InputError);
    CHECK_NOTHROW(toPhotometricFile(parseEulumdat(LdtLines().set(52, "4e11").text(), "t.ldt"), "t.ldt"));
  }

  TEST_CASE("toPhotometricFile refuses an inconsistent EulumdatFile") {
    const EulumdatFile good = parseEulumdat(LdtLines().text(), "t.ldt");
    EulumdatFile fewer = good;
    fewer.intensities.pop_back();
    CHECK_THROWS_WITH_AS(toPhotometricFile(fewer, "x.ldt"),
                         doctest::Contains("x.ldt: expected 12 intensities"), InputError);
    EulumdatFile noLamps = good;
    noLamps.lampSets.clear();
    CHECK_THROWS_WITH_AS(toPhotometricFile(noLamps, "x.ldt"), doctest::Contains("no lamp set"), InputError);
    EulumdatFile unsorted = good;
    std::swap(unsorted.cAngles[1], unsorted.cAngles[2]);
    CHECK_THROWS_WITH_AS(toPhotometricFile(unsorted, "x.ldt"), doctest::Contains("not strictly ascending"),
                         InputError);
    EulumdatFile badIsym = good;
    badIsym.symmetryIndicator = 9;
    CHECK_THROWS_WITH_AS(toPhotometricFile(badIsym, "x.ldt"), doctest::Contains("Isym 9"), InputError);
    EulumdatFile noFlux = good;
    noFlux.lampSets[0].totalFluxLm = 0;
    CHECK_THROWS_AS(toPhotometricFile(noFlux, "x.ldt"), InputError);
  }

  TEST_CASE("mutated files give a result or an InputError, nothing else") {
    // A seeded stand-in for the libFuzzer target: flip bytes, cut, duplicate and splice lines.
    std::mt19937 rng(20240611);
    int accepted = 0, refused = 0, otherFailures = 0;
    for (const char* name : {"photometric-viewer_symmetry_to_c90c270.ldt", "eulumdat-ugr_sample_11.ldt"}) {
      const std::string original = sharedText(name);
      for (int trial = 0; trial < 1500; ++trial) {
        std::string text = original;
        const int edits = 1 + static_cast<int>(rng() % 3);
        for (int e = 0; e < edits && !text.empty(); ++e) {
          std::size_t at = rng() % text.size();
          switch (rng() % 5) {
            case 0:
              text[at] = static_cast<char>(rng() % 256);
              break;
            case 1:
              text.erase(at, rng() % 40);
              break;
            case 2:
              text.insert(at, text.substr(rng() % text.size(), rng() % 30));
              break;
            case 3:
              text.insert(at, std::to_string(static_cast<long>(rng() % 2000000000) - 1000000000) + "\n");
              break;
            default:
              text.resize(at);
              break;
          }
        }
        try {
          PhotometricFile file = toPhotometricFile(parseEulumdat(text, "mutant.ldt"), "mutant.ldt");
          (void)toPhotometricFile(parseEulumdat(formatEulumdat(file), "again.ldt"), "again.ldt");
          ++accepted;
        } catch (const InputError& error) {
          CHECK(std::string(error.what()).rfind("mutant.ldt", 0) == 0);
          ++refused;
        } catch (const std::exception& error) {
          INFO(error.what());
          ++otherFailures;
        }
      }
    }
    CHECK(otherFailures == 0);
    CHECK(accepted > 50);
    CHECK(refused > 50);
  }

  TEST_CASE("the conversion factor scales every candela value") {
    const std::string name = "eulumdat-luminance_sample_01.ldt";
    EulumdatFile ldt = parseEulumdat(readFile(test::sharedData("photometry/ldt/" + name)), name);
    REQUIRE(ldt.conversionFactor == 1.0);
    const PhotometricFile one = toPhotometricFile(ldt, name);
    ldt.conversionFactor = 2.5;
    const PhotometricFile scaled = toPhotometricFile(ldt, name);
    for (std::size_t k = 0; k < one.matrix.values.size(); ++k)
      CHECK(scaled.matrix.values[k] == doctest::Approx(2.5 * one.matrix.values[k]).epsilon(1e-12));
  }

}  // TEST_SUITE("eulumdat")
