#pragma once
// IES LM-63 photometric files: 1986 (no first line), 1991, 1995, 2002 and 2019 headers, and
// the non-standard first lines seen in the wild (IESNA95).
//
// Reading keeps the file's raw numbers (IesFile); toPhotometricFile() turns them into the
// project's full-range candela matrix. Photometric type C is the design type. Types A and B
// are read (so `reflector info` can report them) but refused by toPhotometricFile() with a
// message, because their angles are not C-γ angles.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "photometry/photometric_file.h"

namespace reflector {

// Metadata keys (PhotometricFile::metadata) for the facts of the numeric block: the luminous
// opening in metres (negative values name a round shape, as in the file) and the input watts.
// Keywords are kept under their own names ("TEST", "LUMCAT", ...).
namespace ies_key {
inline constexpr std::string_view kWidth = "width (m)";    // along the 90°–270° plane
inline constexpr std::string_view kLength = "length (m)";  // along the 0°–180° plane
inline constexpr std::string_view kHeight = "height (m)";
inline constexpr std::string_view kInputWatts = "input watts (W)";
}  // namespace ies_key

// The keyword formatIes writes a metadata key under: upper case, [A-Z0-9_-] only, a key that is
// not an LM-63-2002 keyword a user keyword ("header line" → "_HEADER_LINE", LM-63-1995's "DATE"
// or Radiance's "FIXT" → "_DATE", "_FIXT"); at most 40 characters.
std::string iesKeyword(std::string_view metadataKey);

struct IesTilt {
  std::string kind = "NONE";    // "NONE", "INCLUDE", or the file name given after TILT=
  int lampGeometry = 0;         // 1, 2 or 3 when a tilt table is present
  std::vector<double> angles;   // degrees
  std::vector<double> factors;  // multiplying factors
};

struct IesFile {
  // The version its first line names: "LM-63-1995", "LM-63-2002", "LM-63-2019" for
  // "IESNA:LM-63-YYYY" / "IES:LM-63-YYYY"; the line itself for the 1991 form "IESNA91" and
  // non-standard ones like "IESNA95" (with a warning); "LM-63-1986" when there is no first line.
  std::string version;
  std::string firstLine;                                      // empty for LM-63-1986
  std::vector<std::pair<std::string, std::string>> keywords;  // [KEY] value, continued [MORE] lines joined
  // Header lines before TILT= that are not [KEY] lines: the labels of an LM-63-1986 file, or
  // odd lines such as the SCCSid line of Radiance's examp1.ies. Kept, never an error.
  std::vector<std::string> freeTextLines;
  IesTilt tilt;
  int lampCount = 1;
  double lumensPerLamp = 0;  // −1 means absolute photometry
  double candelaMultiplier = 1;
  int photometricType = 1;                   // 1 = C, 2 = B, 3 = A
  int unitsType = 2;                         // 1 = feet, 2 = metres
  double width = 0, length = 0, height = 0;  // in the file's units
  double ballastFactor = 1;
  double futureUse =
      1;  // ballast-lamp photometric factor in 1986–1995, future use in 2002, file generation type in 2019
  double inputWatts = 0;
  std::vector<double> verticalAngles;    // as in the file
  std::vector<double> horizontalAngles;  // as in the file
  std::vector<double> candela;           // raw values, horizontal-major: candela[h * nV + v], no multiplier
  int dataStartLine = 0;                 // line of the first number after TILT (for messages)
  int photometricTypeLine = 0;           // line of the photometric type field
  int verticalAnglesLine = 0;            // line of the first vertical angle
  int horizontalAnglesLine = 0;          // line of the first horizontal angle
  int futureUseLine = 0;                 // line of the ballast-lamp photometric factor / future use field
  std::vector<std::string> warnings;     // non-fatal oddities found while reading

  double rawCandela(std::size_t horizontal, std::size_t vertical) const {
    return candela[horizontal * verticalAngles.size() + vertical];
  }
  // The value of a keyword (first occurrence, name compared without case), or nullopt.
  std::optional<std::string> keyword(std::string_view name) const;
};

// Parses an IES file's text. source names it in messages ("FILE:LINE: what"). A TILT=<file>
// is read relative to baseDirectory (an absolute name is used as is); it must be a regular
// file. Numbers may be separated by whitespace or commas and wrap across lines anywhere.
// Throws InputError for anything malformed: counts that the text cannot hold are refused
// before anything is allocated.
IesFile parseIes(std::string_view text, const std::string& source,
                 const std::filesystem::path& baseDirectory);

// The symmetry the file's horizontal angle range stands for, or nullopt when the range is
// none of LM-63's. Type C: one angle 0 → Rotational; 0–90 → Quadrant; 0–180 →
// BilateralC0C180; 90–270 → BilateralC90C270; 0 to more than 180 (0–360 included) → None.
// Types A and B: one angle 0 → Rotational; 0–90 (laterally symmetric, photompy's "QUAD") →
// Quadrant; −90–90 → None.
std::optional<CSymmetry> horizontalSymmetry(const IesFile& ies);

// The metadata toPhotometricFile gives an IES file, of any photometric type (`info` reports a
// type A or B file with the same): its free header lines ("header line"), every keyword, then
// the facts of the numeric block: "units", the luminous opening in metres (ies_key), the input
// watts, "ballast factor", the field after it under its revision's name ("file generation type"
// of LM-63-2019 decoded by describeFileGenerationType) and "tilt". Text as UTF-8.
std::vector<std::pair<std::string, std::string>> iesMetadata(const IesFile& ies);
// The manufacturer: [MANUFAC], else (absent or empty) [COMPANY]; "" for neither. UTF-8.
std::string iesManufacturer(const IesFile& ies);
// The luminaire's name: [LUMINAIRE], else [LUMCAT]; "" for neither. UTF-8.
std::string iesLuminaireName(const IesFile& ies);

// True for the revisions whose field after the ballast factor is the ballast-lamp photometric
// factor that every candela value is multiplied by: LM-63-1986 and LM-63-1991 (IESNA91).
// LM-63-1995 made it "future use" (1), and IESNA95 is read like LM-63-1995.
bool appliesBallastLampFactor(const IesFile& ies);

// The common view, with the matrix in candela: raw × candela multiplier × ballast factor
// (× the ballast-lamp photometric factor of LM-63-1986/1991, with a warning naming its line
// when it is not 1; a value that is not positive is not applied, nor the field of a later
// revision, with a warning for an LM-63-1995 one that is not 1), the stored horizontal range expanded
// to the full C range by horizontalSymmetry() (a 360° plane is dropped as the duplicate of
// 0°). Measured values are kept as they are: the poles are not corrected. A tilt table is
// kept in the IesFile but not applied (a warning says so). Throws InputError ("FILE:LINE:
// what") for photometric types A and B, for unsupported horizontal ranges, and for γ angles
// outside [0°, 180°].
PhotometricFile toPhotometricFile(const IesFile& ies, const std::string& source);

// Writes an LM-63-2002 file with CRLF line endings, every line at most 80 characters but for a
// keyword's word that no such line holds (a URL: whole on a line of up to LM-63-2002's 256,
// cut only beyond):
//  - keywords [TEST], [TESTLAB], [ISSUEDATE], [MANUFAC] first, from the file's metadata or
//    defaults ("unknown", the source's LM-63-1995 [DATE] or else today's date in UTC, the
//    manufacturer, else a [COMPANY] or "unknown"), then every other metadata entry that is not
//    empty: LM-63-2002 keywords as they are, other keys as user keywords (iesKeyword: "header
//    line" → [_HEADER_LINE], [FIXT] → [_FIXT]; a [DATE] or [COMPANY] that the first four hold
//    is not repeated); the facts the numeric block holds (units, dimensions, watts, tilt, ...)
//    are not repeated. Long values continue on [MORE] lines.
//  - TILT=NONE; multiplier 1, ballast factor 1, future use 1, type C, units metres,
//    dimensions from the metadata "width (m)" / "length (m)" / "height (m)" or 0, input
//    watts from "input watts (W)" or 0.
//  - lamp lumens: the file's lumens per lamp when it has them, else −1 (absolute); a cd/klm
//    matrix is written as one lamp of 1000 lm (relative photometry), its values unchanged.
//  - the most compact horizontal range detectSymmetry() finds: Rotational writes the one
//    angle 0; Quadrant 0–90; BilateralC0C180 0–180; BilateralC90C270 90–270; None 0–360,
//    with a 360° plane repeating 0° (a 0° plane is interpolated in C when the matrix has none).
//  - candela values with 9 significant digits.
// Text is written in ASCII, as LM-63 files are: a keyword value with other characters (the
// metadata hold UTF-8) is transliterated (é → e, ß → ss, ° → deg; '?' for what has no ASCII
// form), and warnings, when given, gets one line naming each keyword so changed.
std::string formatIes(const PhotometricFile& file, std::vector<std::string>* warnings = nullptr);

// LM-63 type C allows the vertical angles 0–90°, 90–180° or 0–180° only. The matrix as formatIes
// writes it: an allowed range unchanged; another γ range (target_grid.gamma_max_deg 120: 0–120°)
// gets the allowed range that holds every cell (90° at an end only when its cells stay beyond
// it), a dark row a whole step past an end and one at the range's end, or, where the range ends
// within a step, one row there carrying the end cell's light out to its edge (at a pole, the
// same in every C); one γ row is written over 0–180°. The flux as the file reads back (one
// hemisphere at 90°) is the matrix's.
CGammaMatrix withLm63VerticalRange(const CGammaMatrix& matrix);

// True when the text starts, after an optional UTF-8 byte order mark and whitespace, like an
// IES file: "IESNA", "IES:" or a "[KEYWORD]" line.
bool looksLikeIes(std::string_view text);

// LM-63-2019 §5.13 file generation type: the title of its value in the standard's Table 2
// ("undefined" 1.00001, "computer simulation" 1.00010, "test at an unaccredited lab" 1.00000,
// "test at an accredited lab, interpolated angle set, lumen scaled" 1.11100, …), or
// "unrecognised" for a value not in the table (to 1e-8).
std::string describeFileGenerationType(double value);

}  // namespace reflector
