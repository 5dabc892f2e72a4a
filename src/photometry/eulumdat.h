#pragma once
// EULUMDAT (.ldt) photometric files: every symmetry indicator 0–4 with the right stored planes,
// several lamp sets, intensities in cd/klm, Latin-1 text (converted to UTF-8 on reading and
// back on writing).
//
// Reading is strict about content and tolerant of layout: the header (fields 1–26) is one field
// a line, text fields are whole lines (trimmed), a number may use a decimal comma ("12,5"), and
// the four number blocks at the end (direct ratios, C angles, γ angles, intensities) may spread
// their numbers over lines in any way. LF, CRLF and CR endings, a missing final newline, trailing
// blank lines and a leading UTF-8 byte-order mark (then the text is taken as UTF-8) are accepted.
//
// Stored planes follow the EULUMDAT definition Mc1..Mc2 (1-based, wrapping past Mc): Isym 0 all
// Mc planes; 1 the first plane; 2 C0..C180; 3 Mc1 = 3·Mc/4 + 1, i.e. C270, ..., C0, ..., C90 (the
// half that holds C0, which the mirror about the C90–C270 plane maps onto C270 ... C90 in
// descending order); 4 C0..C90. Relux reads sample_03 (Isym 3) this way: its luminance table in
// shared/data/photometry/reference matches this order and not the mirror image C90 → C270.

#include <string>
#include <string_view>
#include <vector>

#include "photometry/photometric_file.h"

namespace reflector {

// Metadata keys (PhotometricFile::metadata): the reader fills them, the writer keeps what a
// previous read left there, and a conversion from IES carries the facts both formats hold into
// them (carryMetadata, photometric_io.h).
namespace eulumdat_key {
inline constexpr const char* kCompany = "company";
inline constexpr const char* kTypeIndicator = "type indicator Ityp";
inline constexpr const char* kSymmetryIndicator = "symmetry indicator Isym";
inline constexpr const char* kCPlaneCount = "C planes Mc";
inline constexpr const char* kCPlaneStep = "C plane step Dc (deg)";
inline constexpr const char* kGammaCount = "gamma angles Ng";
inline constexpr const char* kGammaStep = "gamma step Dg (deg)";
inline constexpr const char* kMeasurementReport = "measurement report";
inline constexpr const char* kLuminaireName = "luminaire name";
inline constexpr const char* kLuminaireNumber = "luminaire number";
inline constexpr const char* kFileName = "file name";
inline constexpr const char* kDateUser = "date/user";
inline constexpr const char* kLuminaireLength = "luminaire length/diameter (mm)";
inline constexpr const char* kLuminaireWidth = "luminaire width (mm)";
inline constexpr const char* kLuminaireHeight = "luminaire height (mm)";
inline constexpr const char* kLuminousLength = "luminous area length/diameter (mm)";
inline constexpr const char* kLuminousWidth = "luminous area width (mm)";
inline constexpr const char* kLuminousHeightC0 = "luminous area height C0 (mm)";
inline constexpr const char* kLuminousHeightC90 = "luminous area height C90 (mm)";
inline constexpr const char* kLuminousHeightC180 = "luminous area height C180 (mm)";
inline constexpr const char* kLuminousHeightC270 = "luminous area height C270 (mm)";
inline constexpr const char* kDownwardFluxFraction = "downward flux fraction DFF (%)";
inline constexpr const char* kLightOutputRatio = "light output ratio LORL (%)";
inline constexpr const char* kConversionFactor = "conversion factor";
inline constexpr const char* kTilt = "tilt (deg)";
inline constexpr const char* kLampSetCount = "lamp sets";
inline constexpr const char* kDirectRatios = "direct ratios k=0.6..5";
// Lamp set fields, as lampSet(k, field): "lamp set 1 total flux (lm)".
inline constexpr const char* kLampCount = "number of lamps";
inline constexpr const char* kLampType = "lamp type";
inline constexpr const char* kLampFlux = "total flux (lm)";
inline constexpr const char* kColourTemperature = "colour temperature";
inline constexpr const char* kColourRendering = "colour rendering";
inline constexpr const char* kWattage = "wattage (W)";
inline std::string lampSet(std::size_t index, const char* field) {
  return "lamp set " + std::to_string(index + 1) + " " + field;
}
inline constexpr const char* kHeaderFields[] = {
    kCompany,          kTypeIndicator,    kSymmetryIndicator, kCPlaneCount,         kCPlaneStep,
    kGammaCount,       kGammaStep,        kMeasurementReport, kLuminaireName,       kLuminaireNumber,
    kFileName,         kDateUser,         kLuminaireLength,   kLuminaireWidth,      kLuminaireHeight,
    kLuminousLength,   kLuminousWidth,    kLuminousHeightC0,  kLuminousHeightC90,   kLuminousHeightC180,
    kLuminousHeightC270, kDownwardFluxFraction, kLightOutputRatio, kConversionFactor, kTilt,
    kLampSetCount,     kDirectRatios};
inline constexpr const char* kLampSetFields[] = {kLampCount,         kLampType,        kLampFlux,
                                                 kColourTemperature, kColourRendering, kWattage};
}  // namespace eulumdat_key

struct EulumdatLampSet {
  int lampCount = 1;  // negative in absolute photometry (the DIALux / Relux convention)
  std::string lampType;
  double totalFluxLm = 0;  // lm; in absolute photometry the luminaire's flux
  std::string colourTemperature;
  std::string colourRendering;
  double wattage = 0;  // W, ballast included
};

struct EulumdatFile {
  std::string company;        // line 1 (UTF-8)
  int typeIndicator = 1;      // Ityp 0–3
  int symmetryIndicator = 0;  // Isym 0–4
  int cPlaneCount = 0;        // Mc
  double cPlaneStep = 0;      // Dc (degrees; 0 for uneven steps)
  int gammaCount = 0;         // Ng
  double gammaStep = 0;       // Dg (degrees; 0 for uneven steps)
  std::string measurementReport, luminaireName, luminaireNumber, fileName, dateUser;
  double luminaireLength = 0, luminaireWidth = 0, luminaireHeight = 0;  // mm; width 0 = round
  double luminousLength = 0, luminousWidth = 0;                         // mm; width 0 = round
  double luminousHeightC0 = 0, luminousHeightC90 = 0, luminousHeightC180 = 0, luminousHeightC270 = 0;
  double downwardFluxFraction = 0;  // DFF %
  double lightOutputRatio = 0;      // LORL %
  double conversionFactor = 1;
  double tilt = 0;  // degrees
  std::vector<EulumdatLampSet> lampSets;
  std::vector<double> directRatios;   // 10 values, room indices k = 0.6 … 5
  std::vector<double> cAngles;        // Mc values, as listed (all of them, even for symmetric files)
  std::vector<double> gammaAngles;    // Ng values
  std::vector<double> intensities;    // stored planes only, in file order, plane-major, cd/klm
  std::vector<int> intensityLines;    // the line each intensity was read from
  std::vector<std::string> warnings;  // non-fatal oddities found while reading ("FILE:LINE: what")

  // Number of C planes stored for the symmetry indicator (Mc, 1, Mc/2+1, Mc/2+1, Mc/4+1);
  // 0 when Mc or Isym is out of range.
  int storedPlaneCount() const;
  // Index into cAngles of the first stored plane: for Isym 3 the listed C270 (or 3·Mc/4, where
  // C270 falls with even steps, when it is not listed), else 0.
  int firstStoredPlane() const;
  // Index into cAngles of stored plane p (0-based, file order): (firstStoredPlane() + p) mod Mc.
  int storedPlaneIndex(int plane) const;
  // True when the first lamp set has a negative number of lamps.
  bool absolutePhotometry() const { return !lampSets.empty() && lampSets.front().lampCount < 0; }
};

// Parses an EULUMDAT file's text. Throws InputError ("FILE:LINE: what") for anything malformed:
// empty or binary text, a truncated file (naming the field expected), counts out of range or
// too large for the file, Ityp/Isym out of range, Mc that the symmetry cannot split, non-numbers,
// NaN/inf, angles out of range or not ascending, negative intensities, extra content at the end.
EulumdatFile parseEulumdat(std::string_view text, const std::string& source);

// The common view: candela = cd/klm × (first lamp set's total flux / 1000 lm) × conversion
// factor; the number of lamps does not enter. In absolute photometry the flux field holds the
// luminaire's flux and the same formula applies. Planes are expanded by the symmetry indicator
// to the file's full list of Mc C angles (Isym 1: every plane equals the stored one).
// lampLumens and lampCount are the first lamp set's (lampLumens absent in absolute photometry);
// every header field is in metadata. Throws InputError (prefixed by source) when ldt is
// inconsistent (sizes that do not match the counts, no lamp set, a flux that is not positive).
PhotometricFile toPhotometricFile(const EulumdatFile& ldt, const std::string& source);

// The grid formatEulumdat writes the matrix on: C and γ lists that begin at 0° (fields 28 and
// 29; a missing C0 plane interpolated in C, the γ range padded as formatIes pads it, a 90–180°
// table given dark rows at 0° and just below 90°), one C plane as 24 planes 15° apart.
CGammaMatrix eulumdatGrid(const CGammaMatrix& matrix, const std::string& source);

// Writes a standard EULUMDAT file (CRLF, one field a line, the stored planes of the most
// compact symmetry that holds the matrix exactly). Intensities in cd/klm against the lamp flux
// (the file's lamp lumens, or the matrix's own flux when it has none), conversion factor 1, one
// lamp set whose lamp count is negative in absolute photometry (the file's, or a candela matrix
// with no lamp lumens, as a .cgamma file is: formatIes's lumens −1). Mc/Dc and Ng/Dg come from
// the matrix (a step of 0 when uneven). Header fields that a previous EULUMDAT read left in metadata
// are kept; DFF and LORL are computed from the matrix when unknown. Text is Latin-1 ('?' for
// characters it lacks), at most 78 characters a field. Throws InputError when the matrix is invalid.
std::string formatEulumdat(const PhotometricFile& file);
// The text fields formatEulumdat would cut to its 78 characters (e.g. "measurement report, 132
// characters"), for a warning: the file as it is handed to it (after carryMetadata).
std::vector<std::string> eulumdatCutFields(const PhotometricFile& file);
// The text fields formatEulumdat would write with '?' for characters Latin-1 lacks (e.g. "the
// company written with '?' for 2 characters Latin-1 lacks"), for a warning: the
// file as it is handed to it (after carryMetadata).
std::vector<std::string> eulumdatReplacedCharacters(const PhotometricFile& file);

}  // namespace reflector
