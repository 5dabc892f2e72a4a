#include "photometry/photometric_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_encoding.h"
#include "core/text_scanner.h"
#include "photometry/cgamma_format.h"
#include "photometry/eulumdat.h"
#include "photometry/ies.h"
#include "photometry/symmetry.h"

namespace reflector {

PhotometricFormat formatForExtension(const std::filesystem::path& path) {
  std::string extension = lowerExtension(path);
  if (extension == ".cgamma") return PhotometricFormat::CGamma;
  if (extension == ".ies") return PhotometricFormat::Ies;
  if (extension == ".ldt") return PhotometricFormat::Eulumdat;
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) {
    throw errorInFile(path.string(), "is a directory: name a file in it (.cgamma, .ies or .ldt)");
  }
  if (path.empty()) throw InputError("an output path is empty: name a file (.cgamma, .ies or .ldt)");
  if (!path.has_filename()) throw errorInFile(path.string(), "ends in a separator: name a file (.cgamma, .ies or .ldt)");
  if (extension.empty()) throw errorInFile(path.string(), "has no extension: name it .cgamma, .ies or .ldt");
  throw errorInFile(path.string(), "unknown photometric format '" + extension + "' (expected .cgamma, .ies or .ldt)");
}

PhotometricFormat detectPhotometricFormat(const std::filesystem::path& path, std::string_view text) {
  std::string extension = lowerExtension(path);
  if (extension == ".cgamma" || extension == ".ies" || extension == ".ldt") return formatForExtension(path);
  if (looksLikeIes(text)) return PhotometricFormat::Ies;
  if (looksLikeCGamma(text)) return PhotometricFormat::CGamma;
  return PhotometricFormat::Eulumdat;  // EULUMDAT has no signature; its reader checks every field
}

std::string readPhotometricText(const std::filesystem::path& path) {
  std::string text = readFile(path);
  if (looksLikeUtf16(text)) throw errorInFile(path.string(), kUtf16NotSupported);
  if (trim(text).empty()) throw errorInFile(path.string(), "empty file");
  if (looksBinary(text)) throw errorInFile(path.string(), "binary data, not a photometric text file");
  return text;
}

PhotometricFile readPhotometricFile(const std::filesystem::path& path) {
  return parsePhotometricText(readPhotometricText(path), path);
}

PhotometricFile parsePhotometricText(const std::string& text, const std::filesystem::path& path) {
  const std::string source = path.string();
  switch (detectPhotometricFormat(path, text)) {
    case PhotometricFormat::CGamma: return parseCGamma(text, source);
    case PhotometricFormat::Ies: {
      IesFile ies = parseIes(text, source, path.parent_path());
      return toPhotometricFile(ies, source);
    }
    case PhotometricFormat::Eulumdat: {
      const std::string extension = lowerExtension(path);
      if (extension == ".ldt") return toPhotometricFile(parseEulumdat(text, source), source);
      // Read as EULUMDAT because it is neither IES nor .cgamma by its content: a message about
      // an "Ityp" field alone left a user of a .txt file guessing.
      try {
        return toPhotometricFile(parseEulumdat(text, source), source);
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + " (read as EULUMDAT: the extension '" + extension +
                         "' names no format and the content is neither IES nor .cgamma)");
      }
    }
  }
  throw std::logic_error("unreachable photometric format");
}

namespace {

using Metadata = std::vector<std::pair<std::string, std::string>>;

bool sameKey(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

Metadata::iterator findKey(Metadata& metadata, std::string_view key) {
  return std::find_if(metadata.begin(), metadata.end(), [&](const auto& entry) { return sameKey(entry.first, key); });
}

bool hasKey(Metadata& metadata, std::string_view key) { return findKey(metadata, key) != metadata.end(); }

std::optional<double> numberAt(Metadata& metadata, std::string_view key) {
  auto found = findKey(metadata, key);
  if (found == metadata.end()) return std::nullopt;
  return parseFiniteDouble(trim(found->second));
}

void addNumber(Metadata& metadata, std::string_view key, double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);  // millimetres, metres, watts: 9 digits read back within 5e-9
  metadata.emplace_back(std::string(key), text);
}

// from → to, where `to` is absent and `from` present and not empty (an empty field is no fact:
// it became an empty [ISSUEDATE] ahead of the source's [DATE]); moving drops `from`.
void carryText(Metadata& metadata, std::string_view from, std::string_view to, bool move) {
  if (hasKey(metadata, to)) return;
  auto found = findKey(metadata, from);
  if (found == metadata.end() || trim(found->second).empty()) return;
  std::string value = found->second;
  if (move) metadata.erase(found);
  metadata.emplace_back(std::string(to), std::move(value));
}

// EULUMDAT fields an IES writer kept as user keywords ("_LUMINAIRE_HEIGHT_MM") come back under
// their own names.
void restoreEulumdatFields(Metadata& metadata) {
  namespace key = eulumdat_key;
  auto restore = [&](const std::string& name) {
    if (hasKey(metadata, name)) return;
    auto found = findKey(metadata, iesKeyword(name));
    if (found != metadata.end()) metadata.emplace_back(name, found->second);
  };
  for (const char* name : key::kHeaderFields) restore(name);
  const std::optional<double> sets = numberAt(metadata, key::kLampSetCount);
  for (std::size_t k = 0; sets && static_cast<double>(k) < *sets && k < 1000; ++k)
    for (const char* field : key::kLampSetFields) restore(key::lampSet(k, field));
}

void carryToEulumdat(Metadata& metadata) {
  namespace key = eulumdat_key;
  restoreEulumdatFields(metadata);
  const std::optional<double> width = numberAt(metadata, ies_key::kWidth), length = numberAt(metadata, ies_key::kLength),
                              height = numberAt(metadata, ies_key::kHeight);
  if (width && length && height && !hasKey(metadata, key::kLuminousLength)) {
    // Round: LM-63-2002's width = length = −diameter, or the older −diameter, 0 (ERCO, Cooper,
    // Lithonia write it so).
    const bool round = *width < 0.0 && (*width == *length || *length == 0.0);
    const double lengthMm = 1000.0 * std::abs(round ? *width : *length), widthMm = round ? 0.0 : 1000.0 * std::abs(*width),
                 heightMm = 1000.0 * std::abs(*height);
    addNumber(metadata, key::kLuminaireLength, lengthMm);
    addNumber(metadata, key::kLuminaireWidth, widthMm);
    addNumber(metadata, key::kLuminaireHeight, heightMm);
    addNumber(metadata, key::kLuminousLength, lengthMm);
    addNumber(metadata, key::kLuminousWidth, widthMm);
    for (const char* side : {key::kLuminousHeightC0, key::kLuminousHeightC90, key::kLuminousHeightC180,
                             key::kLuminousHeightC270})
      addNumber(metadata, side, heightMm);
  }
  const std::string wattage = key::lampSet(0, key::kWattage);
  if (std::optional<double> watts = numberAt(metadata, ies_key::kInputWatts); watts && !hasKey(metadata, wattage))
    addNumber(metadata, wattage, std::max(0.0, *watts));
  carryText(metadata, "TEST", key::kMeasurementReport, false);
  carryText(metadata, "LUMCAT", key::kLuminaireNumber, false);
  carryText(metadata, "LAMP", key::lampSet(0, key::kLampType), false);
  carryText(metadata, "LAMPCAT", key::lampSet(0, key::kLampType), false);  // (a lamp's catalogue name when no [LAMP])
  carryText(metadata, "ISSUEDATE", key::kDateUser, false);
  carryText(metadata, "DATE", key::kDateUser, false);  // (LM-63-1995's issue date: a 2004 file was dated today)
}

// The EULUMDAT grid fields (Isym, Mc, Dc, Ng, Dg) an IES file keeps as user keywords, dropped
// where the grid written differs (a resampled file said [_C_PLANES_MC] 24 of its 12 planes):
// written is the matrix as formatIes writes it.
void dropStaleGridFields(Metadata& metadata, const CGammaMatrix& written) {
  namespace key = eulumdat_key;
  auto statedStep = [](const std::vector<double>& angles) {  // as formatEulumdat states Dc and Dg
    if (angles.size() < 2 || angles.front() != 0.0) return 0.0;
    const double step = angles[1] - angles[0];
    for (std::size_t k = 2; k < angles.size(); ++k)
      if (std::abs(angles[k] - angles[k - 1] - step) > 1e-6) return 0.0;
    return step;
  };
  int indicator = 0;
  switch (detectSymmetry(written)) {
    case CSymmetry::None: indicator = 0; break;
    case CSymmetry::Rotational: indicator = 1; break;
    case CSymmetry::BilateralC0C180: indicator = 2; break;
    case CSymmetry::BilateralC90C270: indicator = 3; break;
    case CSymmetry::Quadrant: indicator = 4; break;
  }
  const std::pair<const char*, double> grid[] = {{key::kSymmetryIndicator, indicator},
                                                 {key::kCPlaneCount, static_cast<double>(written.cCount())},
                                                 {key::kCPlaneStep, statedStep(written.cAngles)},
                                                 {key::kGammaCount, static_cast<double>(written.gammaCount())},
                                                 {key::kGammaStep, statedStep(written.gammaAngles)}};
  for (const auto& [name, value] : grid) {
    for (const std::string& stored : {std::string(name), iesKeyword(name)}) {
      auto found = findKey(metadata, stored);
      if (found == metadata.end()) continue;
      const std::optional<double> kept = parseFiniteDouble(trim(found->second));
      if (!kept || std::abs(*kept - value) > 1e-6) metadata.erase(found);
    }
  }
}

void carryToIes(Metadata& metadata, const CGammaMatrix& matrix) {
  namespace key = eulumdat_key;
  // (A matrix formatIes refuses is not measured here: it says why.)
  if (matrix.cCount() > 0 && matrix.gammaCount() > 0 && matrix.values.size() == matrix.cCount() * matrix.gammaCount())
    dropStaleGridFields(metadata, withLm63VerticalRange(matrix));
  const std::optional<double> length = numberAt(metadata, key::kLuminousLength),
                              width = numberAt(metadata, key::kLuminousWidth);
  if (length && width && !hasKey(metadata, ies_key::kWidth)) {
    const bool round = *width == 0.0 && *length > 0.0;
    double heights = 0.0;
    int count = 0;
    for (const char* side : {key::kLuminousHeightC0, key::kLuminousHeightC90, key::kLuminousHeightC180,
                             key::kLuminousHeightC270}) {
      if (std::optional<double> height = numberAt(metadata, side)) {
        heights += std::abs(*height);
        ++count;
      }
    }
    addNumber(metadata, ies_key::kWidth, round ? -*length / 1000.0 : std::abs(*width) / 1000.0);
    addNumber(metadata, ies_key::kLength, round ? -*length / 1000.0 : std::abs(*length) / 1000.0);
    addNumber(metadata, ies_key::kHeight, count > 0 ? heights / count / 1000.0 : 0.0);
  }
  if (!hasKey(metadata, ies_key::kInputWatts)) {
    const std::optional<double> sets = numberAt(metadata, key::kLampSetCount);
    double watts = 0.0;
    bool any = false;
    for (int k = 0; sets && k < *sets && k < 1000; ++k) {
      if (std::optional<double> wattage = numberAt(metadata, key::lampSet(static_cast<std::size_t>(k), key::kWattage))) {
        watts += std::max(0.0, *wattage);
        any = true;
      }
    }
    if (any) addNumber(metadata, ies_key::kInputWatts, watts);
  }
  carryText(metadata, key::kMeasurementReport, "TEST", true);
  carryText(metadata, key::kLuminaireNumber, "LUMCAT", true);
  carryText(metadata, key::lampSet(0, key::kLampType), "LAMP", true);
  carryText(metadata, key::kDateUser, "ISSUEDATE", true);
}

}  // namespace

PhotometricFile carryMetadata(PhotometricFile file, PhotometricFormat format) {
  if (format == PhotometricFormat::Eulumdat) carryToEulumdat(file.metadata);
  if (format == PhotometricFormat::Ies) carryToIes(file.metadata, file.matrix);
  return file;
}

void writePhotometricFile(const std::filesystem::path& path, const PhotometricFile& file,
                          std::vector<std::string>* warnings) {
  std::string text;
  const PhotometricFormat format = formatForExtension(path);
  switch (format) {
    case PhotometricFormat::CGamma: text = formatCGamma(file.matrix, "from " + file.source); break;
    case PhotometricFormat::Ies: text = formatIes(carryMetadata(file, format), warnings); break;
    case PhotometricFormat::Eulumdat: {
      const PhotometricFile carried = carryMetadata(file, format);
      if (warnings) {
        for (const std::string& field : eulumdatCutFields(carried))
          warnings->push_back("EULUMDAT holds 78 characters in a text field: the " + field + " cut there");
        for (const std::string& field : eulumdatReplacedCharacters(carried)) warnings->push_back("EULUMDAT text is Latin-1: " + field);
      }
      text = formatEulumdat(carried);
      break;
    }
  }
  writeFileAtomic(path, text);
}

std::optional<std::string> fluxKeptPastHorizon(const CGammaMatrix& matrix, PhotometricFormat format) {
  if (format == PhotometricFormat::CGamma) return std::nullopt;
  CGammaMatrix asRead = format == PhotometricFormat::Ies ? withLm63VerticalRange(matrix) : matrix;
  asRead.horizonBounded = true;
  const double before = luminousFlux(matrix), after = luminousFlux(asRead);
  if (!(std::abs(after - before) > 1e-6 * std::abs(before))) return std::nullopt;
  const char* unit = matrix.unit == IntensityUnit::CandelaPerKilolumen ? "lm/klm" : "lm";
  char flux[160];
  std::snprintf(flux, sizeof flux, "%.6g %s of its %.6g %s (%+.1f %%)", after, unit, before, unit, 100.0 * (after - before) / before);
  return std::string(flux);
}

}  // namespace reflector
