#include "app/photometric_summary.h"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/math.h"
#include "photometry/cgamma_matrix.h"
#include "photometry/photometric_io.h"
#include "test_support.h"

using namespace reflector;

namespace {

// An IES file (type C by default, of one C plane: a rotational lamp), each plane's candela at
// the three vertical angles.
std::string iesText(const std::string& lumensPerLamp, const std::string& candela, int photometricType = 1,
                    const std::string& horizontal = "0", const std::string& vertical = "0 90 180") {
  const std::size_t planes = static_cast<std::size_t>(std::count(horizontal.begin(), horizontal.end(), ' ') + 1);
  std::string values;
  for (std::size_t k = 0; k < planes; ++k) values += candela + "\n";
  return "IESNA:LM-63-2002\n[TEST] summary\n[MANUFAC] Acme Lighting\n[LUMINAIRE] Dome 1\n[LAMP] LED\nTILT=NONE\n1 " +
         lumensPerLamp + " 2 3 " + std::to_string(planes) + " " + std::to_string(photometricType) +
         " 2 0 0 0\n0.5 1 20\n" + vertical + "\n" + horizontal + "\n" + values;
}

PhotometricFile iesFile(const std::string& text) {
  return toPhotometricFile(parseIes(text, "lamp.ies", "."), "lamp.ies");
}

}  // namespace

TEST_CASE("the summary gives beam and field angles per plane, none where the light does not fall that far") {
  // 100 cd at the nadir falling linearly to 0 at the horizon (one plane: rotational): 50 % at
  // 45°, 10 % at 81°, so 90° and 162° in every plane.
  const PhotometricFile cone = iesFile(iesText("1000", "100 0 0"));
  const auto json = photometricSummaryJson(cone);
  CHECK(json["beam_angle_deg"]["c0_c180"].get<double>() == doctest::Approx(90.0).epsilon(1e-4));
  CHECK(json["beam_angle_deg"]["c90_c270"].get<double>() == doctest::Approx(90.0).epsilon(1e-4));
  CHECK(json["field_angle_deg"]["c0_c180"].get<double>() == doctest::Approx(162.0).epsilon(1e-4));
  const std::string text = photometricSummaryText(cone);
  CHECK(text.find("beam angle    C0-C180 90.0 deg, C90-C270 90.0 deg (where each plane falls to 50 % of its peak)\n") !=
        std::string::npos);
  CHECK(text.find("field angle   C0-C180 162.0 deg, C90-C270 162.0 deg (10 %)\n") != std::string::npos);
  // An isotropic lamp's light does not fall: none, null in JSON.
  const PhotometricFile flat = iesFile(iesText("1000", "100 100 100"));
  CHECK(photometricSummaryJson(flat)["beam_angle_deg"]["c0_c180"].is_null());
  CHECK(photometricSummaryText(flat).find("beam angle    C0-C180 none, C90-C270 none") != std::string::npos);
}

TEST_CASE("the summary of an isotropic lamp gives its flux, peak, lamp block and header facts") {
  // 100 cd stored, × multiplier 2 × ballast factor 0.5: 100 cd everywhere, 4π · 100 lm, half of it
  // below the horizontal. The bilinear integral of a constant is exact.
  const PhotometricFile file = iesFile(iesText("1000", "100 100 100"));
  const auto json = photometricSummaryJson(file);
  const double flux = 4.0 * kPi * 100.0;
  CHECK(json["file"] == "lamp.ies");
  CHECK(json["format"] == "ies");
  CHECK(json["version"] == "LM-63-2002");
  CHECK(json["unit"] == "cd");
  CHECK(json["photometric_type"] == "C");
  CHECK(json["symmetry"] == std::string(symmetryName(CSymmetry::Rotational)));
  CHECK(json["c_angles"]["stored_count"] == 1);
  CHECK(json["c_angles"]["count"].get<std::size_t>() == file.matrix.cCount());
  CHECK(json["gamma_angles"]["count"] == 3);
  CHECK(json["gamma_angles"]["last_deg"].get<double>() == 180.0);
  CHECK(json["lamp"]["count"] == 1);
  CHECK(json["lamp"]["lumens"].get<double>() == 1000.0);
  CHECK(json["lamp"]["multiplier"].get<double>() == 2.0);
  CHECK(json["lamp"]["absolute"] == false);
  CHECK(json["max_intensity_cd"]["value"].get<double>() == doctest::Approx(100.0).epsilon(1e-12));
  CHECK(json["flux_lm"]["total"].get<double>() == doctest::Approx(flux).epsilon(1e-9));
  CHECK(json["flux_lm"]["downward"].get<double>() == doctest::Approx(flux / 2).epsilon(1e-9));
  CHECK(json["flux_lm"]["upward"].get<double>() == doctest::Approx(flux / 2).epsilon(1e-9));
  CHECK(json["manufacturer"] == "Acme Lighting");
  CHECK(json["luminaire"] == "Dome 1");
  bool lampKeyword = false;
  for (const auto& pair : json["metadata"]) lampKeyword = lampKeyword || (pair[0] == "LAMP" && pair[1] == "LED");
  CHECK(lampKeyword);

  const std::string text = photometricSummaryText(file);
  CHECK(text.find("format        ies (LM-63-2002)\n") != std::string::npos);
  CHECK(text.find("manufacturer  Acme Lighting\n") != std::string::npos);
  CHECK(text.find("luminaire     Dome 1\n") != std::string::npos);
  CHECK(text.find("lamps         1 lamp, 1000 lm rated in total, multiplier 2\n") != std::string::npos);
  CHECK(text.find("max intensity 100 cd at C ") != std::string::npos);
  CHECK(text.find("flux          1256.64 lm: downward 628.319 (50.0 %), upward 628.319 (50.0 %)\n") !=
        std::string::npos);
}

TEST_CASE("the summary says absolute photometry, and shares of no flux are 0, not a division by zero") {
  const PhotometricFile file = iesFile(iesText("-1", "0 0 0"));
  const auto json = photometricSummaryJson(file);
  CHECK(json["lamp"]["absolute"] == true);
  CHECK_FALSE(json["lamp"].contains("lumens"));
  CHECK(json["flux_lm"]["total"].get<double>() == 0.0);
  const std::string text = photometricSummaryText(file);
  CHECK(text.find("lamps         1 lamp, absolute photometry, multiplier 2\n") != std::string::npos);
  CHECK(text.find("flux          0 lm: downward 0 (0 %), upward 0 (0 %)\n") != std::string::npos);
}

TEST_CASE("the summary of a relative distribution is in cd/klm and lm/klm, with its warnings") {
  PhotometricFile file;
  file.source = "relative.cgamma";
  file.version = "cgamma";
  file.matrix = makeGridMatrix(4, 3, 0.0, 180.0, 50.0);
  file.matrix.unit = IntensityUnit::CandelaPerKilolumen;
  file.storedCCount = 4;
  file.storedGammaCount = 3;
  file.storedCLast = 270;
  file.storedGammaLast = 180;
  file.warnings = {"a warning of the reader"};
  const auto json = photometricSummaryJson(file);
  CHECK(json["unit"] == "cd/klm");
  CHECK(json["format"] == "cgamma");
  CHECK_FALSE(json.contains("photometric_type"));
  CHECK_FALSE(json.contains("manufacturer"));
  CHECK(json["warnings"].size() == 1);
  const std::string text = photometricSummaryText(file);
  CHECK(text.find("max intensity 50 cd/klm") != std::string::npos);
  CHECK(text.find(" lm/klm: downward ") != std::string::npos);
  CHECK(text.find("lamps         no rated lumens\n") != std::string::npos);
  CHECK(text.find("warning       a warning of the reader\n") != std::string::npos);
}

TEST_CASE("a type B file is summarized as stored: raw angles, the peak with multiplier and ballast factor") {
  // Candela 10, 40, 20 at vertical −90, 0, 90 in both planes (horizontal −90 and 90), × 2 × 0.5:
  // the peak 40 cd at vertical 0.
  const IesFile ies = parseIes(iesText("500", "10 40 20", 2, "-90 90", "-90 0 90"), "b.ies", ".");
  const auto json = iesTypeABSummaryJson(ies, "b.ies");
  CHECK(json["photometric_type"] == "B");
  CHECK(json["converted"] == false);
  CHECK(json["vertical_angles"]["count"] == 3);
  CHECK(json["horizontal_angles"]["first_deg"].get<double>() == -90.0);
  CHECK(json["horizontal_angles"]["last_deg"].get<double>() == 90.0);
  CHECK(json["symmetry"] == std::string(symmetryName(CSymmetry::None)));
  CHECK(json["lamp"]["lumens"].get<double>() == 500.0);
  CHECK(json["max_intensity_cd"]["value"].get<double>() == doctest::Approx(40.0));
  CHECK(json["max_intensity_cd"]["vertical_deg"].get<double>() == 0.0);
  CHECK(json["max_intensity_cd"]["horizontal_deg"].get<double>() == -90.0);  // the first plane's
  CHECK_FALSE(json.contains("flux_lm"));
  const std::string text = iesTypeABSummaryText(ies, "b.ies");
  CHECK(text.find("photometric type B: not converted to C-gamma, no flux computed") != std::string::npos);
  CHECK(text.find("horizontal    2, -90..90 deg\n") != std::string::npos);
  CHECK(text.find("symmetry      none\n") != std::string::npos);  // as the JSON says (it had no line)
  CHECK(text.find("lamps         1 lamp, 500 lm rated in total, multiplier 2\n") != std::string::npos);
  CHECK(text.find("max intensity 40 cd at horizontal -90, vertical 0 deg\n") != std::string::npos);
  // An IESNA91 file's ballast-lamp photometric factor scales the peak as it scales a type C
  // file's candela (the type B peak left it out: 40 cd where type C said 20).
  std::string older = iesText("500", "10 40 20", 2, "-90 90", "-90 0 90");
  older.replace(0, older.find('\n'), "IESNA91");
  older.replace(older.find("0.5 1 20"), 8, "0.5 0.5 20");
  const auto halved = iesTypeABSummaryJson(parseIes(older, "b91.ies", "."), "b91.ies");
  CHECK(halved["max_intensity_cd"]["value"].get<double>() == doctest::Approx(20.0));
}

TEST_CASE("a type B file reports the header facts of a type C one, worded the same") {
  // One text as type C and as type B: the same manufacturer, luminaire, metadata and lamp line.
  const std::string typeC = iesText("-1", "10 40 20", 1, "0", "0 45 90"), typeB = iesText("-1", "10 40 20", 2, "0", "0 45 90");
  const auto c = photometricSummaryJson(iesFile(typeC));
  const auto b = iesTypeABSummaryJson(parseIes(typeB, "lamp.ies", "."), "lamp.ies");
  CHECK(b["manufacturer"] == c["manufacturer"]);
  CHECK(b["luminaire"] == c["luminaire"]);
  CHECK(b["metadata"] == c["metadata"]);
  const std::string lampLine = "lamps         1 lamp, absolute photometry, multiplier 2\n";
  CHECK(photometricSummaryText(iesFile(typeC)).find(lampLine) != std::string::npos);
  const std::string text = iesTypeABSummaryText(parseIes(typeB, "lamp.ies", "."), "lamp.ies");
  CHECK(text.find(lampLine) != std::string::npos);
  CHECK(text.find("manufacturer  Acme Lighting\n") != std::string::npos);
  CHECK(text.find("luminaire     Dome 1\n") != std::string::npos);

  // photompy's LM-63-2019 type B file: units, opening, watts, ballast factor, file generation type.
  const auto path = test::sharedData("photometry/ies/photompy_type_b_symmetric.ies");
  const auto shared = iesTypeABSummaryJson(parseIes(test::slurp(path), path.string(), path.parent_path()), path.string());
  auto value = [&](const std::string& key) {
    for (const auto& entry : shared["metadata"])
      if (entry[0] == key) return entry[1].get<std::string>();
    return std::string("<absent>");
  };
  CHECK(value("units") == "feet");
  CHECK(value("width (m)") == "0.09144");  // 0.3 ft
  CHECK(value("length (m)") == "0.12192");  // 0.4 ft
  CHECK(value("input watts (W)") == "100");
  CHECK(value("ballast factor") == "1");
  CHECK(value("file generation type") == "1.00001 (undefined)");
  CHECK(value("MANUFAC") == "PhotomPy Synthetic");
  CHECK(shared["manufacturer"] == "PhotomPy Synthetic");
  CHECK(shared["luminaire"] == "Floodlight fixture - symmetric distribution");
}

TEST_CASE("a .cgamma file in candela is absolute photometry in the summary") {
  // (It said "absolute": false beside "unit": "cd" and no rated lumens.)
  const PhotometricFile file = readPhotometricFile(test::sourceDir() / "assets" / "samples" / "downlight.cgamma");
  const auto json = photometricSummaryJson(file);
  CHECK(json["unit"] == "cd");
  CHECK_FALSE(json["lamp"].contains("lumens"));
  CHECK(json["lamp"]["absolute"] == true);
}
