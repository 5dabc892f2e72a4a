#include "app/photometric_summary.h"

#include <cstdio>
#include <optional>
#include <sstream>

namespace reflector {

namespace {
std::string formatNumber(double value, const char* format = "%.6g") {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// Beam (50 %) and field (10 %) angles in the planes C0-C180 and C90-C270 (spreadAngle).
struct Spreads {
  std::optional<double> beam[2], field[2];
};
Spreads spreadsOf(const CGammaMatrix& m) {
  Spreads spreads;
  for (int plane = 0; plane < 2; ++plane) {
    spreads.beam[plane] = spreadAngle(m, 90.0 * plane, 0.5);
    spreads.field[plane] = spreadAngle(m, 90.0 * plane, 0.1);
  }
  return spreads;
}
nlohmann::ordered_json spreadJson(const std::optional<double> (&angles)[2]) {
  auto value = [](const std::optional<double>& angle) { return angle ? nlohmann::ordered_json(*angle) : nlohmann::ordered_json(); };
  return {{"c0_c180", value(angles[0])}, {"c90_c270", value(angles[1])}};
}
std::string spreadText(const std::optional<double> (&angles)[2]) {
  auto one = [](const std::optional<double>& angle) { return angle ? formatNumber(*angle, "%.1f") + " deg" : std::string("none"); };
  return "C0-C180 " + one(angles[0]) + ", C90-C270 " + one(angles[1]);
}
}  // namespace

nlohmann::ordered_json photometricSummaryJson(const PhotometricFile& file) {
  const CGammaMatrix& m = file.matrix;
  FluxSplit flux = fluxSplit(m);
  PeakIntensity peak = peakIntensity(m);
  nlohmann::ordered_json j;
  j["file"] = file.source;
  j["format"] = formatName(file.format);
  j["version"] = file.version;
  j["unit"] = m.unit == IntensityUnit::Candela ? "cd" : "cd/klm";
  j["c_angles"] = {{"count", m.cCount()},
                   {"first_deg", m.cAngles.front()},
                   {"last_deg", m.cAngles.back()},
                   {"stored_count", file.storedCCount},
                   {"stored_first_deg", file.storedCFirst},
                   {"stored_last_deg", file.storedCLast}};
  j["gamma_angles"] = {{"count", m.gammaCount()},
                       {"first_deg", m.gammaAngles.front()},
                       {"last_deg", m.gammaAngles.back()},
                       {"stored_count", file.storedGammaCount},
                       {"stored_first_deg", file.storedGammaFirst},
                       {"stored_last_deg", file.storedGammaLast}};
  j["symmetry"] = symmetryName(file.symmetry);
  if (file.format == PhotometricFormat::Ies) j["photometric_type"] = "C";
  nlohmann::ordered_json lamp = nlohmann::ordered_json::object();
  if (file.lampCount) lamp["count"] = *file.lampCount;
  if (file.lampLumens) lamp["lumens"] = *file.lampLumens;
  if (file.multiplier) lamp["multiplier"] = *file.multiplier;
  // (A .cgamma file in cd holds absolute intensities and no lamp: absolute, as an IES file's −1 lumens.)
  lamp["absolute"] = file.absolutePhotometry ||
                     (file.format == PhotometricFormat::CGamma && file.matrix.unit == IntensityUnit::Candela && !file.lampLumens);
  j["lamp"] = lamp;
  j["max_intensity_cd"] = {{"value", peak.value}, {"c_deg", peak.cDeg}, {"gamma_deg", peak.gammaDeg}};
  const Spreads spreads = spreadsOf(m);
  j["beam_angle_deg"] = spreadJson(spreads.beam);
  j["field_angle_deg"] = spreadJson(spreads.field);
  j["flux_lm"] = {{"total", flux.total}, {"downward", flux.downward}, {"upward", flux.upward}};
  if (!file.manufacturer.empty()) j["manufacturer"] = file.manufacturer;
  if (!file.luminaireName.empty()) j["luminaire"] = file.luminaireName;
  nlohmann::ordered_json metadata = nlohmann::ordered_json::array();
  for (const auto& [key, value] : file.metadata) metadata.push_back({key, value});
  j["metadata"] = metadata;
  j["warnings"] = file.warnings;
  return j;
}

std::string photometricSummaryText(const PhotometricFile& file) {
  const CGammaMatrix& m = file.matrix;
  FluxSplit flux = fluxSplit(m);
  PeakIntensity peak = peakIntensity(m);
  const char* unit = m.unit == IntensityUnit::Candela ? "cd" : "cd/klm";
  const char* fluxUnit = m.unit == IntensityUnit::Candela ? "lm" : "lm/klm";
  std::ostringstream out;
  out << "file          " << file.source << "\n";
  out << "format        " << formatName(file.format) << " (" << file.version << ")\n";
  if (!file.manufacturer.empty()) out << "manufacturer  " << file.manufacturer << "\n";
  if (!file.luminaireName.empty()) out << "luminaire     " << file.luminaireName << "\n";
  out << "C angles      " << file.storedCCount << " stored, " << formatNumber(file.storedCFirst) << ".."
      << formatNumber(file.storedCLast) << " deg; " << m.cCount() << " after symmetry expansion, "
      << formatNumber(m.cAngles.front()) << ".." << formatNumber(m.cAngles.back()) << " deg\n";
  out << "gamma angles  " << m.gammaCount() << ", " << formatNumber(m.gammaAngles.front()) << ".."
      << formatNumber(m.gammaAngles.back()) << " deg\n";
  out << "symmetry      " << symmetryName(file.symmetry) << "\n";
  out << "lamps         ";
  // ("2 x 5800 lm rated in total" read as two lamps of 5800 lm: it was 2 of 2900.)
  if (file.lampCount) out << *file.lampCount << (*file.lampCount == 1 ? " lamp, " : " lamps, ");
  if (file.absolutePhotometry) out << "absolute photometry";
  else if (file.lampLumens) out << formatNumber(*file.lampLumens) << " lm rated in total";
  else out << "no rated lumens";
  if (file.multiplier) out << ", multiplier " << formatNumber(*file.multiplier);
  out << "\n";
  out << "max intensity " << formatNumber(peak.value) << " " << unit << " at C " << formatNumber(peak.cDeg)
      << ", gamma " << formatNumber(peak.gammaDeg) << " deg\n";
  const Spreads spreads = spreadsOf(m);
  out << "beam angle    " << spreadText(spreads.beam) << " (where each plane falls to 50 % of its peak)\n";
  out << "field angle   " << spreadText(spreads.field) << " (10 %)\n";
  auto percent = [&](double part) { return flux.total > 0 ? formatNumber(100.0 * part / flux.total, "%.1f") : "0"; };
  out << "flux          " << formatNumber(flux.total) << " " << fluxUnit << ": downward "
      << formatNumber(flux.downward) << " (" << percent(flux.downward) << " %), upward " << formatNumber(flux.upward)
      << " (" << percent(flux.upward) << " %)\n";
  for (const auto& warning : file.warnings) out << "warning       " << warning << "\n";
  return out.str();
}

namespace {
const char* typeLetter(int type) { return type == 1 ? "C" : type == 2 ? "B" : type == 3 ? "A" : "?"; }

PeakIntensity rawPeak(const IesFile& ies) {
  PeakIntensity peak;
  const std::size_t nV = ies.verticalAngles.size();
  for (std::size_t k = 0; k < ies.candela.size() && nV > 0; ++k) {
    // (As toPhotometricFile scales the candela: LM-63-1986/1991's ballast-lamp factor too.)
    const double lampFactor = appliesBallastLampFactor(ies) && ies.futureUse > 0.0 ? ies.futureUse : 1.0;
    double value = ies.candela[k] * ies.candelaMultiplier * ies.ballastFactor * lampFactor;
    if (k == 0 || value > peak.value) {
      peak.value = value;
      peak.cDeg = ies.horizontalAngles[k / nV];
      peak.gammaDeg = ies.verticalAngles[k % nV];
    }
  }
  return peak;
}
}  // namespace

nlohmann::ordered_json iesTypeABSummaryJson(const IesFile& ies, const std::string& source) {
  nlohmann::ordered_json j;
  PeakIntensity peak = rawPeak(ies);
  j["file"] = source;
  j["format"] = "ies";
  j["version"] = ies.version;
  j["photometric_type"] = typeLetter(ies.photometricType);
  j["converted"] = false;
  j["note"] = std::string("photometric type ") + typeLetter(ies.photometricType) +
              " angles are not C-gamma angles: shown as stored, not converted, no flux computed";
  j["vertical_angles"] = {{"count", ies.verticalAngles.size()},
                          {"first_deg", ies.verticalAngles.front()},
                          {"last_deg", ies.verticalAngles.back()}};
  j["horizontal_angles"] = {{"count", ies.horizontalAngles.size()},
                            {"first_deg", ies.horizontalAngles.front()},
                            {"last_deg", ies.horizontalAngles.back()}};
  std::optional<CSymmetry> symmetry = horizontalSymmetry(ies);
  j["symmetry"] = symmetry ? std::string(symmetryName(*symmetry)) : std::string("unknown");
  bool absolute = ies.lumensPerLamp < 0;
  nlohmann::ordered_json lamp;
  lamp["count"] = ies.lampCount;
  if (!absolute) lamp["lumens"] = ies.lumensPerLamp * ies.lampCount;
  lamp["multiplier"] = ies.candelaMultiplier;
  lamp["absolute"] = absolute;
  j["lamp"] = lamp;
  j["max_intensity_cd"] = {{"value", peak.value}, {"horizontal_deg", peak.cDeg}, {"vertical_deg", peak.gammaDeg}};
  // The same header facts as a type C file's (photometricSummaryJson): the keywords, units,
  // luminous opening, input watts, ballast factor, LM-63-2019 file generation type, tilt.
  if (const std::string manufacturer = iesManufacturer(ies); !manufacturer.empty()) j["manufacturer"] = manufacturer;
  if (const std::string luminaire = iesLuminaireName(ies); !luminaire.empty()) j["luminaire"] = luminaire;
  nlohmann::ordered_json metadata = nlohmann::ordered_json::array();
  for (const auto& [key, value] : iesMetadata(ies)) metadata.push_back({key, value});
  j["metadata"] = metadata;
  j["warnings"] = ies.warnings;
  return j;
}

std::string iesTypeABSummaryText(const IesFile& ies, const std::string& source) {
  PeakIntensity peak = rawPeak(ies);
  std::ostringstream out;
  out << "file          " << source << "\n";
  out << "format        ies (" << ies.version << "), photometric type " << typeLetter(ies.photometricType)
      << ": not converted to C-gamma, no flux computed\n";
  if (const std::string manufacturer = iesManufacturer(ies); !manufacturer.empty()) out << "manufacturer  " << manufacturer << "\n";
  if (const std::string luminaire = iesLuminaireName(ies); !luminaire.empty()) out << "luminaire     " << luminaire << "\n";
  out << "vertical      " << ies.verticalAngles.size() << ", " << formatNumber(ies.verticalAngles.front()) << ".."
      << formatNumber(ies.verticalAngles.back()) << " deg\n";
  out << "horizontal    " << ies.horizontalAngles.size() << ", " << formatNumber(ies.horizontalAngles.front())
      << ".." << formatNumber(ies.horizontalAngles.back()) << " deg\n";
  const std::optional<CSymmetry> symmetry = horizontalSymmetry(ies);
  out << "symmetry      " << (symmetry ? std::string(symmetryName(*symmetry)) : std::string("unknown")) << "\n";
  // (Worded as a type C file's: "1 lamp, absolute photometry", "2 lamps, 5800 lm rated in total".)
  out << "lamps         " << ies.lampCount << (ies.lampCount == 1 ? " lamp, " : " lamps, ");
  if (ies.lumensPerLamp < 0) out << "absolute photometry";
  else out << formatNumber(ies.lumensPerLamp * ies.lampCount) << " lm rated in total";
  out << ", multiplier " << formatNumber(ies.candelaMultiplier) << "\n";
  out << "max intensity " << formatNumber(peak.value) << " cd at horizontal " << formatNumber(peak.cDeg)
      << ", vertical " << formatNumber(peak.gammaDeg) << " deg\n";
  for (const auto& warning : ies.warnings) out << "warning       " << warning << "\n";
  return out.str();
}

}  // namespace reflector
