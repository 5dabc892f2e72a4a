#pragma once
// Reading and writing any photometric file, the format chosen by extension and content.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "photometry/photometric_file.h"

namespace reflector {

// Reads .cgamma, .ies or .ldt. The extension chooses the reader; an unknown extension is
// resolved by content. Throws InputError naming the file (and line) for anything malformed.
PhotometricFile readPhotometricFile(const std::filesystem::path& path);
// The same from text already read (readPhotometricText) from path, which names it and chooses
// the reader as there: a pipe can be read once only (`info <(cat x.cgamma)` read it twice, the
// second time empty).
PhotometricFile parsePhotometricText(const std::string& text, const std::filesystem::path& path);

// The reader a file needs: its extension when it names one (.cgamma, .ies, .ldt), else its
// content (IES and .cgamma have signatures; anything else is tried as EULUMDAT).
PhotometricFormat detectPhotometricFormat(const std::filesystem::path& path, std::string_view text);

// Reads a file's text for a photometric reader: throws InputError for a missing, empty or
// binary file, one that is no regular file (readFile), and UTF-16 text (kUtf16NotSupported).
std::string readPhotometricText(const std::filesystem::path& path);

// The header facts both IES and EULUMDAT hold, carried from the other format's metadata into
// the keys `format`'s writer reads (where the file has none of its own), so that a conversion
// keeps them. Directions: IES length along the 0°–180° plane = EULUMDAT length, width along
// 90°–270° = width.
// - to EULUMDAT: the luminous opening (metres; width = length < 0, IES's round opening, becomes
//   a diameter with width 0) as the luminous area and, IES knowing no other, as the luminaire's
//   dimensions too (mm), its height as the four luminous heights; the input watts as the lamp
//   set's wattage; [TEST], [LUMCAT], [LAMP] and [ISSUEDATE] (else LM-63-1995's [DATE]) as the
//   measurement report, the luminaire number, the lamp type and date/user.
// - to IES: the luminous area as the opening (a round one, width 0, as width = length =
//   −diameter; its height the mean of the four), every lamp set's wattage summed as the input
//   watts; the measurement report, luminaire number, first lamp type and date/user as [TEST],
//   [LUMCAT], [LAMP] and [ISSUEDATE] (moved: not written twice); the EULUMDAT grid fields (Isym,
//   Mc, Dc, Ng, Dg) are dropped where the grid formatIes writes differs (a resampled matrix).
// An empty field carries nothing.
// Other formats' keys pass unchanged (an IES writer keeps the rest as user keywords).
PhotometricFile carryMetadata(PhotometricFile file, PhotometricFormat format);

// Writes by extension (.cgamma, .ies, .ldt), atomically, after carryMetadata. Throws
// InputError for an unknown extension or an unwritable path. warnings, when given, gets what
// the written file could not hold as it was (formatIes: text transliterated to ASCII;
// formatEulumdat: text fields cut at 78 characters, characters Latin-1 lacks given '?').
void writePhotometricFile(const std::filesystem::path& path, const PhotometricFile& file,
                          std::vector<std::string>* warnings = nullptr);

// The format an extension names; throws InputError for anything else.
PhotometricFormat formatForExtension(const std::filesystem::path& path);

// What an IES or EULUMDAT file of format holds of matrix's flux when its γ cells reach past 90°
// (a file ending at 90° holds one hemisphere, the light past the horizon dropped), as
// "932.68 lm of its 939.02 lm (-0.7 %)"; nothing when it keeps the flux (or format is .cgamma).
std::optional<std::string> fluxKeptPastHorizon(const CGammaMatrix& matrix, PhotometricFormat format);

}  // namespace reflector
