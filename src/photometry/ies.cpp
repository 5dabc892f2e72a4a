#include "photometry/ies.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <system_error>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_encoding.h"
#include "core/text_scanner.h"
#include "photometry/eulumdat.h"

namespace reflector {

namespace {

constexpr double kAngleTolerance = 1e-6;  // degrees; the tolerance symmetry.cpp uses
// Counts above this are refused outright; smaller ones are checked against the text that is left.
constexpr long kMaxAngleCount = 1'000'000'000'000;
constexpr std::size_t kMaxLineLength = 80;
// LM-63-2002's own limit; only a word that fits no 80-character line is written past 80.
constexpr std::size_t kMaxLongLineLength = 256;
constexpr std::size_t kMaxKeywordLength = 40;
constexpr double kMetresPerFoot = 0.3048;

// Metadata keys toPhotometricFile derives from the numeric block; formatIes writes these facts
// as numbers, never as keywords.
constexpr std::string_view kWidthKey = ies_key::kWidth;
constexpr std::string_view kLengthKey = ies_key::kLength;
constexpr std::string_view kHeightKey = ies_key::kHeight;
constexpr std::string_view kInputWattsKey = ies_key::kInputWatts;
constexpr std::string_view kDerivedKeys[] = {"units",
                                             kWidthKey,
                                             kLengthKey,
                                             kHeightKey,
                                             kInputWattsKey,
                                             "ballast factor",
                                             "ballast-lamp photometric factor",
                                             "future use",
                                             "file generation type",
                                             "tilt"};

// The keywords LM-63-2002 defines. The writer labels its files LM-63-2002, so any other keyword a
// source carries (LM-63-1995's [DATE], LM-63-2019's [LUMINOUSGEOMETRY], Radiance's [FIXT], an
// EULUMDAT company as [COMPANY]) is written as a user keyword ([_FIXT]), which LM-63-2002 allows.
constexpr std::string_view kLm63_2002Keywords[] = {
    "TEST",  "TESTLAB",    "TESTDATE",  "NEARFIELD",    "MANUFAC",    "LUMCAT",        "LUMINAIRE",
    "LAMPCAT", "LAMP",     "BALLAST",   "BALLASTCAT",   "MAINTCAT",   "DISTRIBUTION",  "FLASHAREA",
    "COLORCONSTANT", "LAMPPOSITION", "ISSUEDATE", "OTHER", "SEARCH", "MORE"};

// Each number takes at least two characters ("0 "), so n bytes hold at most n/2 + 1 numbers:
// counts beyond that are refused before anything is allocated.
std::size_t maxNumbersIn(std::string_view text) {
  return text.size() / 2 + 1;
}

std::string formatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.9g", value);
  return buffer;
}

std::string upper(std::string_view text) {
  std::string out(text);
  for (char& ch : out)
    if (ch >= 'a' && ch <= 'z') ch = static_cast<char>(ch - 'a' + 'A');
  return out;
}

bool startsWithNoCase(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() && upper(text.substr(0, prefix.size())) == prefix;
}

bool near(double a, double b) {
  return std::abs(a - b) <= kAngleTolerance;
}

// IES files carry no encoding; old ones are often Latin-1. Valid UTF-8 is kept, anything else
// is read as Latin-1, so the common view always holds UTF-8.
std::string toUtf8(std::string_view text) { return utf8OrLatin1ToUtf8(text); }

// The line (1-based) of the first NUL or other control byte, for the binary-data message.
int lineOfFirstControlByte(std::string_view text) {
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    auto byte = static_cast<unsigned char>(text[i]);
    if (byte == '\n' || (byte == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n'))) {
      ++line;
    } else if (byte == 0 || (byte < 0x20 && byte != '\t' && byte != '\r' && byte != '\f' && byte != '\v' &&
                             byte != 0x1a)) {
      return line;
    }
  }
  return 1;
}

// Walks the header line by line, counting lines as TextScanner does (LF, CRLF, lone CR).
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}
  // The next line without its ending; false at the end of the text.
  bool next(std::string_view& line) {
    if (position_ >= text_.size()) return false;
    std::size_t start = position_;
    while (position_ < text_.size() && text_[position_] != '\n' && text_[position_] != '\r') ++position_;
    line = text_.substr(start, position_ - start);
    if (position_ < text_.size()) {
      if (text_[position_] == '\r' && position_ + 1 < text_.size() && text_[position_ + 1] == '\n')
        ++position_;
      ++position_;
    }
    ++number_;
    return true;
  }
  int number() const { return number_; }            // line number of the line returned last
  std::size_t offset() const { return position_; }  // start of the next line

 private:
  std::string_view text_;
  std::size_t position_ = 0;
  int number_ = 0;
};

struct VersionLine {
  std::string version;
  std::string warning;  // empty unless the line is non-standard
};

bool isDigits(std::string_view text) {
  return !text.empty() &&
         std::all_of(text.begin(), text.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
}

// The version a first line names, or nullopt when the line is no version line (LM-63-1986).
std::optional<VersionLine> versionOfFirstLine(std::string_view line) {
  std::string text = upper(trim(line));
  std::string_view view = text;
  if (startsWithNoCase(view, "IESNA:") || startsWithNoCase(view, "IES:")) {
    std::string_view rest = trim(view.substr(view.find(':') + 1));
    VersionLine result{std::string(rest), ""};
    if (rest.substr(0, 6) == "LM-63-" && isDigits(rest.substr(6))) {
      std::string_view year = rest.substr(6);
      if (year.size() == 2)
        result.version = "LM-63-" + std::string(year < "86" ? "20" : "19") + std::string(year);
      // (LM-63-1986 files have no first line; one that names it is read as it says, its
      // ballast-lamp photometric factor applied.)
      if (result.version != "LM-63-1986" && result.version != "LM-63-1991" && result.version != "LM-63-1995" &&
          result.version != "LM-63-2002" && result.version != "LM-63-2019")
        result.warning = "first line " + quoteForMessage(trim(line)) +
                         " names an LM-63 revision this reader does not "
                         "know; read as LM-63-2002";
    } else {
      result.warning =
          "first line " + quoteForMessage(trim(line)) + " names no LM-63 revision; read as LM-63-2002";
    }
    return result;
  }
  if (startsWithNoCase(view, "IESNA")) {
    // LM-63-1991 writes "IESNA91"; other years ("IESNA95") are non-standard but read the same.
    VersionLine result{std::string(view), ""};
    if (view != "IESNA91") {
      result.warning = "non-standard first line " + quoteForMessage(trim(line)) +
                       " (LM-63-1995 and later write " + "IESNA:LM-63-YYYY); read like LM-63-1995";
    }
    return result;
  }
  return std::nullopt;
}

// "TILT=..." (spaces allowed around '='): the text after '=', or nullopt for any other line.
std::optional<std::string_view> tiltValue(std::string_view trimmedLine) {
  if (!startsWithNoCase(trimmedLine, "TILT")) return std::nullopt;
  std::string_view rest = trimmedLine.substr(4);
  while (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
  if (rest.empty() || rest.front() != '=') return std::nullopt;
  return trim(rest.substr(1));
}

// Throws when the scanner holds no more numbers: "expected N WHAT, found K".
void requireMore(TextScanner& scanner, std::size_t found, std::size_t expected, std::string_view what) {
  if (scanner.atEnd()) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      "expected " + std::to_string(expected) + " " + std::string(what) + ", found " +
                          std::to_string(found) + " before the end of the file");
  }
}

// The note a list read by a declared count adds to a value that breaks it: the list may have
// run past its end, or (previous: the list before it) that one stopped short, so the value is
// another list's. "(20 vertical angles declared on line 10: is the count too large?)".
struct DeclaredCount {
  long count = 0;
  int line = 0;
  std::string name;  // plural, "vertical angles"
};
std::string countHint(const DeclaredCount& declared, const DeclaredCount* previous = nullptr) {
  std::string hint = " (" + std::to_string(declared.count) + " " + declared.name + " declared on line " +
                     std::to_string(declared.line) + ": is the count too large";
  if (previous)
    hint += ", or the " + std::to_string(previous->count) + " " + previous->name + " declared on line " +
            std::to_string(previous->line) + " too few";
  return hint + "?)";
}

// Reads `count` strictly ascending angles in [minimum, maximum] degrees. `name` is singular
// ("vertical angle"); messages add the plural "s", and hint (countHint) to a value out of range
// or out of order.
std::vector<double> readAngles(TextScanner& scanner, std::size_t count, const std::string& name,
                               double minimum, double maximum, int& firstLine, const std::string& hint) {
  std::vector<double> angles(count);
  for (std::size_t k = 0; k < count; ++k) {
    requireMore(scanner, k, count, name + "s");
    double angle = scanner.nextDouble(name + " " + std::to_string(k + 1));
    if (k == 0) firstLine = scanner.line();
    if (angle < minimum || angle > maximum) {
      throw errorAtLine(scanner.source(), scanner.line(),
                        name + " " + formatNumber(angle) + " is outside [" + formatNumber(minimum) + ", " +
                            formatNumber(maximum) + "]" + hint);
    }
    if (k > 0 && !(angle > angles[k - 1])) {
      throw errorAtLine(scanner.source(), scanner.line(),
                        name + "s must ascend strictly: " + formatNumber(angle) + " after " +
                            formatNumber(angles[k - 1]) + hint);
    }
    angles[k] = angle;
  }
  return angles;
}

// The tilt table of TILT=INCLUDE or of a tilt file: geometry, count, angles, factors. Returns
// the declared count and its line.
DeclaredCount readTiltTable(TextScanner& scanner, IesTilt& tilt) {
  tilt.lampGeometry =
      static_cast<int>(scanner.nextInteger("the TILT lamp-to-luminaire geometry (1, 2 or 3)", 1, 3));
  long count = scanner.nextInteger("the number of TILT angles", 1, kMaxAngleCount);
  const DeclaredCount declared{count, scanner.line(), count == 1 ? "TILT angle" : "TILT angles"};
  if (2.0 * static_cast<double>(count) > static_cast<double>(maxNumbersIn(scanner.rest()))) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      std::to_string(count) + " TILT angles and factors cannot fit in the " +
                          std::to_string(scanner.rest().size()) + " bytes that follow");
  }
  const auto n = static_cast<std::size_t>(count);
  int firstLine = 0;
  tilt.angles = readAngles(scanner, n, "TILT angle", -180.0, 180.0, firstLine, countHint(declared));
  tilt.factors.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    requireMore(scanner, k, n, "TILT multiplying factors");
    double factor = scanner.nextDouble("TILT multiplying factor " + std::to_string(k + 1));
    if (factor < 0.0) {
      throw errorAtLine(scanner.source(), scanner.line(),
                        "negative TILT multiplying factor " + formatNumber(factor) + countHint(declared));
    }
    tilt.factors[k] = factor;
  }
  return declared;
}

// TILT=<file>: the table read from a file beside the IES file.
void readTiltFile(const std::string& source, int tiltLine, const std::filesystem::path& baseDirectory,
                  IesTilt& tilt) {
  std::filesystem::path path = baseDirectory / std::filesystem::path(tilt.kind);
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) {
    throw errorAtLine(source, tiltLine,
                      "TILT file " + quoteForMessage(tilt.kind, 200) + " not found (looked for " +
                          quoteForMessage(path.string(), 400) + ")");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw errorAtLine(source, tiltLine,
                      "TILT file " + quoteForMessage(path.string(), 400) + " is not a regular file");
  }
  std::string text;
  try {
    text = readFile(path);
  } catch (const InputError& error) {
    throw errorAtLine(source, tiltLine, std::string("cannot read the TILT file: ") + error.what());
  }
  const std::string tiltSource = path.string();
  if (looksLikeUtf16(text)) throw errorAtLine(tiltSource, 1, std::string(kUtf16NotSupported) + " (named by " + source + ")");
  if (looksBinary(text)) {
    throw errorAtLine(tiltSource, lineOfFirstControlByte(text),
                      "binary data, not a TILT file (named by " + source + ")");
  }
  TextScanner scanner(text, tiltSource, 1, {.commaIsSpace = true, .commentChar = '\0'});
  if (scanner.atEnd()) throw errorAtLine(tiltSource, 1, "empty TILT file (named by " + source + ")");
  // A fault in the table names the IES file that names it too (helper-82: the TILT file alone
  // was a file the user had not passed).
  const std::string namedBy = " (the TILT file named by " + source + ":" + std::to_string(tiltLine) + ")";
  try {
    readTiltTable(scanner, tilt);
  } catch (const InputError& error) {
    throw InputError(error.what() + namedBy);
  }
  if (!scanner.atEnd()) {
    std::string_view extra = scanner.next("");
    throw errorAtLine(tiltSource, scanner.line(),
                      "unexpected " + quoteForMessage(extra) + " after the TILT table" + namedBy);
  }
}

// The name of the field after the ballast factor in this version.
std::string futureUseName(const std::string& version) {
  if (version == "LM-63-2019") return "file generation type";
  if (version == "LM-63-1986" || version == "LM-63-1991" || version == "LM-63-1995" ||
      startsWithNoCase(version, "IESNA"))
    return "ballast-lamp photometric factor";
  return "future use";
}

// Raw candela × this = candela: the multiplier, the ballast factor and, where the revision
// says so (appliesBallastLampFactor), a positive ballast-lamp photometric factor.
double candelaScale(const IesFile& ies) {
  const double factor = appliesBallastLampFactor(ies) && ies.futureUse > 0.0 ? ies.futureUse : 1.0;
  return ies.candelaMultiplier * ies.ballastFactor * factor;
}

std::string photometricTypeName(int type) {
  switch (type) {
    case 1:
      return "C (1)";
    case 2:
      return "B (2)";
    case 3:
      return "A (3)";
  }
  return std::to_string(type);
}

// ----- writing -----

// A metadata key as an IES keyword (iesKeyword, ies.h).
std::string keywordFor(std::string_view utf8Key) {
  // (Transliterated first, as values are: "MARKÉ" lost its letter, [_MARK].)
  const std::string key = utf8ToAscii(utf8Key);
  std::string name;
  bool wasKeyword = !key.empty();
  for (char ch : key) {
    char up = ch >= 'a' && ch <= 'z' ? static_cast<char>(ch - 'a' + 'A') : ch;
    bool valid = (up >= 'A' && up <= 'Z') || (up >= '0' && up <= '9') || up == '_' || up == '-';
    if (!valid) wasKeyword = false;
    char out = valid ? up : '_';
    if (out == '_' && !name.empty() && name.back() == '_') continue;
    name += out;
  }
  while (!name.empty() && name.back() == '_') name.pop_back();
  if (name.empty()) name = "_METADATA";
  if (std::find(std::begin(kLm63_2002Keywords), std::end(kLm63_2002Keywords), name) == std::end(kLm63_2002Keywords))
    wasKeyword = false;
  if (!wasKeyword && name.front() != '_') name = "_" + name;
  if (name.size() > kMaxKeywordLength) name.resize(kMaxKeywordLength);
  return name;
}

// Control characters become spaces, so a value stays on its keyword lines.
std::string keywordValue(std::string_view value) {
  std::string out(value);
  for (char& ch : out) {
    auto byte = static_cast<unsigned char>(ch);
    if (byte < 0x20 || byte == 0x7f) ch = ' ';
  }
  return std::string(trim(out));
}

// The longest leading piece of text, at most width bytes, ending before a single space when it
// can (a reader joins [MORE] lines with one space, so the text comes back unchanged), else
// before any space. A first word longer than width is taken whole when it fits in longWidth
// (a line of LM-63-2002's 256 characters), so it too comes back unchanged; a longer one is cut,
// never inside a UTF-8 sequence. Removes the piece and the spaces after it.
std::string takeChunk(std::string_view& text, std::size_t width, std::size_t longWidth) {
  if (text.size() <= width) {
    std::string chunk(text);
    text = {};
    return chunk;
  }
  std::size_t cut = 0;
  for (std::size_t p = width; p > 0 && cut == 0; --p) {
    if (text[p] == ' ' && text[p - 1] != ' ' && (p + 1 >= text.size() || text[p + 1] != ' ')) cut = p;
  }
  if (cut == 0) {
    std::size_t space = text.rfind(' ', width);
    cut = space == std::string_view::npos ? 0 : space;
  }
  if (cut == 0) {
    const std::size_t wordEnd = std::min(text.find(' '), text.size());
    cut = wordEnd <= longWidth ? wordEnd : longWidth;
    while (cut > 1 && cut < text.size() && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  }
  std::string chunk(trim(text.substr(0, cut)));
  text.remove_prefix(cut);
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  return chunk;
}

// Writes [keyword] value (and [MORE] lines) in ASCII, as LM-63 files are: UTF-8 text is
// transliterated (utf8ToAscii: é → e, ° → deg, '?' for what has no ASCII form), and a warning
// naming the keyword goes to warnings (when given) for a value that changed so.
void writeKeyword(std::vector<std::string>& lines, const std::string& keyword, std::string_view rawValue,
                  std::vector<std::string>* warnings) {
  const std::string text = keywordValue(rawValue);
  std::string value = utf8ToAscii(text);
  if (value != text && warnings)
    warnings->push_back("[" + keyword + "] written in ASCII, as LM-63 files are: " + quoteForMessage(value, 80));
  std::string_view rest = value;
  std::string head = "[" + keyword + "]";
  if (rest.empty()) {
    lines.push_back(head);
    return;
  }
  lines.push_back(head + " " +
                  takeChunk(rest, kMaxLineLength - head.size() - 1, kMaxLongLineLength - head.size() - 1));
  const std::string more = "[MORE] ";
  while (!rest.empty())
    lines.push_back(more + takeChunk(rest, kMaxLineLength - more.size(), kMaxLongLineLength - more.size()));
}

// Numbers packed greedily onto lines of at most 80 characters; the list starts a new line.
void writeNumbers(std::vector<std::string>& lines, const std::vector<double>& values, std::size_t first,
                  std::size_t count) {
  std::string line;
  for (std::size_t k = first; k < first + count; ++k) {
    std::string number = formatNumber(values[k]);
    if (!line.empty() && line.size() + 1 + number.size() > kMaxLineLength) {
      lines.push_back(line);
      line.clear();
    }
    if (!line.empty()) line += ' ';
    line += number;
  }
  if (!line.empty()) lines.push_back(line);
}

std::optional<double> metadataNumber(const PhotometricFile& file, std::string_view key) {
  for (const auto& [name, value] : file.metadata)
    if (name == key) return parseFiniteDouble(trim(value));
  return std::nullopt;
}

bool isDerivedKey(std::string_view key) {
  return std::find(std::begin(kDerivedKeys), std::end(kDerivedKeys), key) != std::end(kDerivedKeys);
}

}  // namespace

std::string iesKeyword(std::string_view metadataKey) { return keywordFor(metadataKey); }

std::optional<std::string> IesFile::keyword(std::string_view name) const {
  const std::string wanted = upper(name);
  for (const auto& [key, value] : keywords)
    if (upper(key) == wanted) return value;
  return std::nullopt;
}

namespace {

// The two lines of numeric header fields after TILT: lamps, lumens, multiplier, the angle counts
// (refused when the text that follows cannot hold them), photometric and units types, opening,
// ballast factor, the field after it and the input watts.
struct NumericHeaderCounts {
  DeclaredCount vertical;
  DeclaredCount horizontal;
};
NumericHeaderCounts readNumericHeader(TextScanner& scanner, IesFile& ies) {
  ies.lampCount = static_cast<int>(scanner.nextInteger("the number of lamps", 1, 1'000'000));
  ies.dataStartLine = scanner.line();
  ies.lumensPerLamp = scanner.nextDouble("the lumens per lamp");
  if (!(ies.lumensPerLamp > 0.0 || ies.lumensPerLamp == -1.0)) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      "lumens per lamp " + formatNumber(ies.lumensPerLamp) +
                          " must be positive, or -1 for absolute photometry");
  }
  ies.candelaMultiplier = scanner.nextDouble("the candela multiplier");
  if (!(ies.candelaMultiplier > 0.0)) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      "candela multiplier " + formatNumber(ies.candelaMultiplier) + " must be positive");
  }
  const long verticalCount = scanner.nextInteger("the number of vertical angles", 1, kMaxAngleCount);
  NumericHeaderCounts counts;
  counts.vertical = {verticalCount, scanner.line(), verticalCount == 1 ? "vertical angle" : "vertical angles"};
  const long horizontalCount = scanner.nextInteger("the number of horizontal angles", 1, kMaxAngleCount);
  counts.horizontal = {horizontalCount, scanner.line(),
                       horizontalCount == 1 ? "horizontal angle" : "horizontal angles"};
  const double numbersNeeded = static_cast<double>(verticalCount) * static_cast<double>(horizontalCount) +
                               static_cast<double>(verticalCount + horizontalCount);
  if (numbersNeeded > static_cast<double>(maxNumbersIn(scanner.rest()))) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      std::to_string(verticalCount) + " vertical x " + std::to_string(horizontalCount) +
                          " horizontal angles need " + formatNumber(numbersNeeded) +
                          " numbers, which cannot fit in the " + std::to_string(scanner.rest().size()) +
                          " bytes that follow");
  }
  ies.photometricType =
      static_cast<int>(scanner.nextInteger("the photometric type (1 = C, 2 = B, 3 = A)", 1, 3));
  ies.photometricTypeLine = scanner.line();
  ies.unitsType = static_cast<int>(scanner.nextInteger("the units type (1 = feet, 2 = metres)", 1, 2));
  // The opening's sizes (negative: round, LM-63-2019), each within 10 km, no luminaire's (1e300
  // ft was read and written to a EULUMDAT file as 1e+303 mm; helper-72).
  for (double* size : {&ies.width, &ies.length, &ies.height}) {
    const char* name = size == &ies.width ? "width" : size == &ies.length ? "length" : "height";
    *size = scanner.nextDouble(std::string("the luminous opening ") + name);
    const double metres = std::abs(*size) * (ies.unitsType == 1 ? 0.3048 : 1.0);
    if (!(metres <= 1e4)) {
      throw errorAtLine(scanner.source(), scanner.line(),
                        std::string("luminous opening ") + name + " " + formatNumber(*size) + (ies.unitsType == 1 ? " ft" : " m") +
                            " is beyond 10 km: no luminaire's");
    }
  }
  ies.ballastFactor = scanner.nextDouble("the ballast factor");
  if (!(ies.ballastFactor > 0.0)) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      "ballast factor " + formatNumber(ies.ballastFactor) + " must be positive");
  }
  ies.futureUse = scanner.nextDouble("the " + futureUseName(ies.version) + " field");
  ies.futureUseLine = scanner.line();
  ies.inputWatts = scanner.nextDouble("the input watts");
  if (ies.inputWatts < 0.0) {
    throw errorAtLine(scanner.source(), scanner.line(),
                      "input watts " + formatNumber(ies.inputWatts) + " must not be negative");
  }
  return counts;
}

}  // namespace

IesFile parseIes(std::string_view text, const std::string& source,
                 const std::filesystem::path& baseDirectory) {
  if (looksLikeUtf16(text)) throw errorAtLine(source, 1, kUtf16NotSupported);
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  if (trim(text).empty()) {
    throw errorAtLine(source, 1,
                      "empty file: expected an IES LM-63 header (IESNA:LM-63-2002, ..., TILT=NONE)");
  }
  if (looksBinary(text))
    throw errorAtLine(source, lineOfFirstControlByte(text), "binary data, not an IES text file");

  IesFile ies;
  ies.version = "LM-63-1986";

  // Header: the version line, keywords and free text, up to TILT=.
  LineReader reader(text);
  std::string_view line;
  int tiltLine = 0;
  int firstNumericLine = 0;  // a header line that starts with a number: TILT= is probably missing
  std::optional<std::string_view> tilt;
  bool seenContent = false;  // the first non-blank line may be the version line
  while (!tilt && reader.next(line)) {
    std::string_view trimmed = trim(line);
    if (trimmed.empty()) continue;
    if (!seenContent) {
      seenContent = true;
      if (std::optional<VersionLine> version = versionOfFirstLine(trimmed)) {
        ies.version = version->version;
        ies.firstLine = std::string(trimmed);
        if (!version->warning.empty()) ies.warnings.push_back(version->warning);
        continue;
      }
    }
    if ((tilt = tiltValue(trimmed))) {
      tiltLine = reader.number();
      break;
    }
    std::size_t close = trimmed.find(']');
    if (trimmed.front() == '[' && close != std::string_view::npos) {
      std::string key(trim(trimmed.substr(1, close - 1)));
      std::string value(trim(trimmed.substr(close + 1)));
      if (upper(key) != "MORE") {
        ies.keywords.emplace_back(std::move(key), std::move(value));
      } else if (ies.keywords.empty()) {
        ies.freeTextLines.emplace_back(trimmed);
        ies.warnings.push_back("line " + std::to_string(reader.number()) +
                               ": [MORE] before any keyword; kept as a header line");
      } else if (!value.empty()) {
        std::string& previous = ies.keywords.back().second;
        previous += previous.empty() ? value : " " + value;
      }
      continue;
    }
    if (firstNumericLine == 0) {
      std::size_t end = trimmed.find_first_of(" \t,");
      if (parseFiniteDouble(trimmed.substr(0, end))) firstNumericLine = reader.number();
    }
    ies.freeTextLines.emplace_back(trimmed);
    if (ies.version != "LM-63-1986") {
      ies.warnings.push_back("line " + std::to_string(reader.number()) +
                             " is not a [KEYWORD] line; kept as a header line");
    }
  }
  if (!tilt) {
    const std::string what =
        "an IES file needs a TILT= line (TILT=NONE, TILT=INCLUDE or TILT=<file>) between the header and the "
        "photometric data";
    if (firstNumericLine != 0)
      throw errorAtLine(source, firstNumericLine, "numbers before any TILT= line: " + what);
    throw errorAtLine(source, std::max(1, reader.number()), "no TILT= line found: " + what);
  }

  // TILT: NONE, INCLUDE (the table follows) or a file name.
  TextScanner scanner(text.substr(reader.offset()), source, tiltLine + 1,
                      {.commaIsSpace = true, .commentChar = '\0'});
  const std::string tiltUpper = upper(*tilt);
  std::optional<DeclaredCount> includedTilt;
  int tiltEndLine = 0;  // the line of the table's last factor
  if (tiltUpper == "NONE") {
    ies.tilt.kind = "NONE";
  } else if (tiltUpper == "INCLUDE") {
    ies.tilt.kind = "INCLUDE";
    includedTilt = readTiltTable(scanner, ies.tilt);
    tiltEndLine = scanner.line();
  } else if (tilt->empty()) {
    throw errorAtLine(source, tiltLine,
                      "TILT= names nothing: expected TILT=NONE, TILT=INCLUDE or TILT=<file>");
  } else {
    ies.tilt.kind = std::string(*tilt);
    readTiltFile(source, tiltLine, baseDirectory, ies.tilt);
  }

  // The two lines of numeric header fields. After a TILT=INCLUDE table whose last factor shares
  // its line with the number of lamps (or where that number is what fails), a fault in them most
  // often means the table gave fewer or more factors than its count, so that every field is read
  // a place off: the message names the table. (Not otherwise: a ballast factor of 0 two lines
  // below a sound table was asked about its factors; helper-75.)
  NumericHeaderCounts counts;
  try {
    counts = readNumericHeader(scanner, ies);
  } catch (const InputError& error) {
    if (!includedTilt || (ies.dataStartLine != 0 && ies.dataStartLine != tiltEndLine)) throw;
    throw InputError(std::string(error.what()) + " (after the TILT=INCLUDE table of " +
                     std::to_string(includedTilt->count) + " " + includedTilt->name + " declared on line " +
                     std::to_string(includedTilt->line) + ": does it give as many factors?)");
  }
  const DeclaredCount& verticalDeclared = counts.vertical;
  const DeclaredCount& horizontalDeclared = counts.horizontal;
  const long verticalCount = verticalDeclared.count;
  const long horizontalCount = horizontalDeclared.count;

  // Angles: type C vertical angles are γ in [0, 180], horizontal angles C in [0, 360]; types
  // A and B run over [−90, 90] both ways.
  const bool typeC = ies.photometricType == 1;
  const auto nV = static_cast<std::size_t>(verticalCount);
  const auto nH = static_cast<std::size_t>(horizontalCount);
  ies.verticalAngles = readAngles(scanner, nV, "vertical angle", typeC ? 0.0 : -90.0, typeC ? 180.0 : 90.0,
                                  ies.verticalAnglesLine, countHint(verticalDeclared));
  ies.horizontalAngles = readAngles(scanner, nH, "horizontal angle", typeC ? 0.0 : -90.0,
                                    typeC ? 360.0 : 90.0, ies.horizontalAnglesLine,
                                    countHint(horizontalDeclared, &verticalDeclared));

  // Candela, horizontal-major, without the multiplier.
  const std::size_t total = nV * nH;
  const std::string what =
      "candela values (" + std::to_string(nH) + " horizontal x " + std::to_string(nV) + " vertical angles)";
  ies.candela.resize(total);
  for (std::size_t k = 0; k < total; ++k) {
    requireMore(scanner, k, total, what);
    double value =
        scanner.nextDouble("the candela value at horizontal " + formatNumber(ies.horizontalAngles[k / nV]) +
                           ", vertical " + formatNumber(ies.verticalAngles[k % nV]));
    if (value < 0.0) {
      throw errorAtLine(source, scanner.line(),
                        "negative candela value " + formatNumber(value) + " at horizontal " +
                            formatNumber(ies.horizontalAngles[k / nV]) + ", vertical " +
                            formatNumber(ies.verticalAngles[k % nV]));
    }
    if (value * candelaScale(ies) > kMaxIntensity) {
      throw errorAtLine(source, scanner.line(),
                        "candela value " + formatNumber(value) + " at horizontal " +
                            formatNumber(ies.horizontalAngles[k / nV]) + ", vertical " +
                            formatNumber(ies.verticalAngles[k % nV]) +
                            " (times the multiplier and ballast factor) is above 1e12 cd (no luminaire comes near)");
    }
    ies.candela[k] = value;
  }
  if (!scanner.atEnd()) {
    std::string_view extra = scanner.next("");
    throw errorAtLine(source, scanner.line(),
                      "unexpected " + quoteForMessage(extra) + " after the " + std::to_string(total) +
                          " candela values: the angle counts say the data ends there");
  }
  return ies;
}

std::optional<CSymmetry> horizontalSymmetry(const IesFile& ies) {
  const std::vector<double>& angles = ies.horizontalAngles;
  if (angles.empty()) return std::nullopt;
  const double first = angles.front(), last = angles.back();
  if (angles.size() == 1) return near(first, 0.0) ? std::optional(CSymmetry::Rotational) : std::nullopt;
  if (ies.photometricType != 1) {
    if (near(first, 0.0) && near(last, 90.0)) return CSymmetry::Quadrant;
    if (near(first, -90.0) && near(last, 90.0)) return CSymmetry::None;
    return std::nullopt;
  }
  if (near(first, 0.0)) {
    if (near(last, 90.0)) return CSymmetry::Quadrant;
    if (near(last, 180.0)) return CSymmetry::BilateralC0C180;
    if (last > 180.0 && last <= 360.0 + kAngleTolerance) return CSymmetry::None;
    return std::nullopt;
  }
  if (near(first, 90.0) && near(last, 270.0)) return CSymmetry::BilateralC90C270;
  return std::nullopt;
}

PhotometricFile toPhotometricFile(const IesFile& ies, const std::string& source) {
  if (ies.photometricType != 1) {
    throw errorAtLine(source, ies.photometricTypeLine,
                      "photometric type " + photometricTypeName(ies.photometricType) +
                          " is not supported: its angles are not C-gamma angles; this tool reads type C only (another tool must convert it; `reflector info` shows it as stored)");
  }
  const std::size_t nV = ies.verticalAngles.size(), nH = ies.horizontalAngles.size();
  if (nV == 0 || nH == 0 || ies.candela.size() != nV * nH) {
    throw errorInFile(source, "inconsistent IES data: " + std::to_string(ies.candela.size()) +
                                  " candela values for " + std::to_string(nH) + " horizontal x " +
                                  std::to_string(nV) + " vertical angles");
  }
  std::optional<CSymmetry> symmetry = horizontalSymmetry(ies);
  if (!symmetry) {
    throw errorAtLine(
        source, ies.horizontalAnglesLine,
        "horizontal angles " + formatNumber(ies.horizontalAngles.front()) + ".." +
            formatNumber(ies.horizontalAngles.back()) +
            " are not an LM-63 type C range: expected the single angle 0 (rotational symmetry), 0..90, "
            "0..180, 90..270, or 0 to more than 180 (0..360)");
  }
  for (double gamma : ies.verticalAngles) {
    if (!(gamma >= 0.0 && gamma <= 180.0)) {
      throw errorAtLine(source, ies.verticalAnglesLine,
                        "vertical angle " + formatNumber(gamma) + " is outside [0, 180], the type C range");
    }
  }

  PhotometricFile file;
  file.format = PhotometricFormat::Ies;
  file.version = ies.version;
  file.source = source;
  file.warnings = ies.warnings;
  // Ranges LM-63 does not name are read as given, and said (they were accepted unsaid).
  const double firstV = ies.verticalAngles.front(), lastV = ies.verticalAngles.back();
  if (!(near(firstV, 0.0) || near(firstV, 90.0)) || !(near(lastV, 90.0) || near(lastV, 180.0)) || nV == 1) {
    file.warnings.push_back("line " + std::to_string(ies.verticalAnglesLine) + ": vertical angles " + formatNumber(firstV) +
                            ".." + formatNumber(lastV) +
                            " are not an LM-63 type C range (0..90, 90..180 or 0..180): read as given, each row's "
                            "cell reaching halfway to its neighbours, an end row's half a step beyond unless that end is "
                            "0, 90 or 180 (within 0..180)");
  }
  // (0..355 in steps of 5 is a whole circle without its repeated 360: only a gap to 360 wider
  // than every step between the stored planes leaves part of the circle unmeasured.)
  double widestStep = 0.0;
  for (std::size_t k = 1; k < nH; ++k) widestStep = std::max(widestStep, ies.horizontalAngles[k] - ies.horizontalAngles[k - 1]);
  if (*symmetry == CSymmetry::None && nH > 1 && 360.0 - ies.horizontalAngles.back() > widestStep + kAngleTolerance) {
    file.warnings.push_back("line " + std::to_string(ies.horizontalAnglesLine) + ": horizontal angles " +
                            formatNumber(ies.horizontalAngles.front()) + ".." + formatNumber(ies.horizontalAngles.back()) +
                            " end short of 360 (LM-63 type C without symmetry: 0..360): read as given, the last "
                            "plane's cell and the first's reaching halfway across the gap to 360");
  }

  // Candela = raw × multiplier × ballast factor (× the ballast-lamp photometric factor of
  // LM-63-1986/1991, which those revisions apply to every value; other readers often ignore
  // it, hence the warning); a 360° plane repeats 0° and is dropped.
  const double scale = candelaScale(ies);
  if (ies.futureUse != 1.0 && futureUseName(ies.version) == "ballast-lamp photometric factor") {
    const std::string what = "line " + std::to_string(ies.futureUseLine) + ": ballast-lamp photometric factor " +
                             formatNumber(ies.futureUse);
    if (!appliesBallastLampFactor(ies))
      file.warnings.push_back(
          what + " is not applied: LM-63-1995 reserves the field (future use, 1)" +
          (ies.version == "LM-63-1995" ? std::string() : ", and this " + ies.version + " file is read as LM-63-1995"));
    else if (ies.futureUse > 0.0)
      file.warnings.push_back(what + " is applied, as " + ies.version + " says: every candela value is multiplied by it");
    else
      file.warnings.push_back(what + " is not applied: it must be positive");
  }
  std::vector<double> storedC = ies.horizontalAngles;
  std::vector<double> values(ies.candela.size());
  for (std::size_t k = 0; k < values.size(); ++k) values[k] = ies.candela[k] * scale;
  if (*symmetry == CSymmetry::None && storedC.size() > 1 && near(storedC.back(), 360.0)) {
    const std::size_t last = storedC.size() - 1;
    double peak = 0.0, largestDifference = 0.0;
    for (std::size_t j = 0; j < nV; ++j) {
      peak = std::max(peak, values[j]);
      largestDifference = std::max(largestDifference, std::abs(values[last * nV + j] - values[j]));
    }
    if (largestDifference > 1e-6 * peak) {
      file.warnings.push_back("the 360 degree plane differs from the 0 degree plane by up to " +
                              formatNumber(largestDifference) + " cd; the 0 degree plane is used");
    }
    storedC.pop_back();
    values.resize(last * nV);
  }
  std::vector<double> fullC = mirroredCAngles(storedC, *symmetry);
  file.matrix = expandSymmetry(storedC, ies.verticalAngles, values, *symmetry, fullC, source);
  file.matrix.unit = IntensityUnit::Candela;
  file.matrix.horizonBounded = true;  // LM-63: vertical angles 0–90° (or 90–180°) hold one hemisphere
  validateMatrix(file.matrix, source);

  file.symmetry = *symmetry;
  file.storedCCount = nH;
  file.storedGammaCount = nV;
  file.storedCFirst = ies.horizontalAngles.front();
  file.storedCLast = ies.horizontalAngles.back();
  file.storedGammaFirst = ies.verticalAngles.front();
  file.storedGammaLast = ies.verticalAngles.back();
  file.absolutePhotometry = ies.lumensPerLamp == -1.0;
  if (!file.absolutePhotometry) file.lampLumens = ies.lumensPerLamp * ies.lampCount;
  file.lampCount = ies.lampCount;
  file.multiplier = ies.candelaMultiplier;
  file.manufacturer = iesManufacturer(ies);
  file.luminaireName = iesLuminaireName(ies);
  file.metadata = iesMetadata(ies);
  if (!ies.tilt.angles.empty()) {
    file.warnings.push_back("TILT=" + toUtf8(ies.tilt.kind) + ": the tilt table (lamp geometry " +
                            std::to_string(ies.tilt.lampGeometry) + ", " +
                            std::to_string(ies.tilt.angles.size()) +
                            " angles) is kept but not applied; the intensities are as measured");
  }
  return file;
}

std::string iesManufacturer(const IesFile& ies) {
  // ([COMPANY], not an LM-63 keyword, is what some writers call the manufacturer: the EULUMDAT
  // company field took "unknown" where a file had it.)
  std::string manufacturer = toUtf8(ies.keyword("MANUFAC").value_or(""));
  if (trim(manufacturer).empty()) manufacturer = toUtf8(ies.keyword("COMPANY").value_or(""));  // (an empty [MANUFAC] says nothing)
  return manufacturer;
}

std::string iesLuminaireName(const IesFile& ies) {
  return toUtf8(ies.keyword("LUMINAIRE").value_or(ies.keyword("LUMCAT").value_or("")));
}

std::vector<std::pair<std::string, std::string>> iesMetadata(const IesFile& ies) {
  // The free header lines, every keyword, then the facts of the numeric block.
  std::vector<std::pair<std::string, std::string>> metadata;
  for (const std::string& line : ies.freeTextLines) metadata.emplace_back("header line", toUtf8(line));
  for (const auto& [key, value] : ies.keywords) metadata.emplace_back(toUtf8(key), toUtf8(value));
  const double toMetres = ies.unitsType == 1 ? kMetresPerFoot : 1.0;
  metadata.emplace_back("units", ies.unitsType == 1 ? "feet" : "metres");
  metadata.emplace_back(kWidthKey, formatNumber(ies.width * toMetres));
  metadata.emplace_back(kLengthKey, formatNumber(ies.length * toMetres));
  metadata.emplace_back(kHeightKey, formatNumber(ies.height * toMetres));
  metadata.emplace_back(kInputWattsKey, formatNumber(ies.inputWatts));
  metadata.emplace_back("ballast factor", formatNumber(ies.ballastFactor));
  if (ies.version == "LM-63-2019") {
    char raw[32];
    std::snprintf(raw, sizeof raw, "%.5f", ies.futureUse);
    metadata.emplace_back("file generation type", std::string(raw) + " (" + describeFileGenerationType(ies.futureUse) + ")");
  } else {
    metadata.emplace_back(futureUseName(ies.version), formatNumber(ies.futureUse));
  }
  metadata.emplace_back("tilt", toUtf8(ies.tilt.kind));
  return metadata;
}

bool appliesBallastLampFactor(const IesFile& ies) {
  return ies.version == "LM-63-1986" || ies.version == "LM-63-1991" || ies.version == "IESNA91";
}

CGammaMatrix withLm63VerticalRange(const CGammaMatrix& m) {
  const std::vector<double>& g = m.gammaAngles;
  const std::size_t t = g.size(), s = m.cCount();
  const double first = g.front(), last = g.back();
  // A row added at a pole is one direction: the end row's mean over C (by its cells' widths)
  // there, which keeps the flux as well.
  auto meanOverC = [&](std::size_t j) {
    double sum = 0.0, width = 0.0;
    for (std::size_t i = 0; i < s; ++i) {
      const CellBounds b = cellBounds(m, i, j);
      sum += (b.cHiDeg - b.cLoDeg) * m.at(i, j);
      width += b.cHiDeg - b.cLoDeg;
    }
    return width > 0.0 ? sum / width : m.at(0, j);
  };
  if (t == 1) {
    // One row is the same intensity over every γ (its cell is the whole range): written so.
    CGammaMatrix whole = m;
    whole.gammaAngles = first == 0.0 || first == 180.0 ? std::vector<double>{0.0, 180.0} : std::vector<double>{0.0, first, 180.0};
    whole.values.clear();
    // (Its poles one direction each: the row's mean over C there.)
    for (std::size_t i = 0; i < s; ++i) {
      for (double angle : whole.gammaAngles) whole.values.push_back(angle == 0.0 || angle == 180.0 ? meanOverC(0) : m.at(i, 0));
    }
    return whole;
  }
  // The end cells' outer edges (half a step past the end angles, within 0..180).
  const double stepBelow = g[1] - g[0], stepAbove = g[t - 1] - g[t - 2];
  const double edgeBelow = first == 0.0 || (m.horizonBounded && first == 90.0) ? first : std::max(0.0, first - 0.5 * stepBelow);
  const double edgeAbove = last == 180.0 || (m.horizonBounded && last == 90.0) ? last : std::min(180.0, last + 0.5 * stepAbove);
  // An allowed range is written as it is (a 0–90° table of the tool's own cells reads back as
  // one hemisphere: the documented convention). Another gets the allowed range that holds every
  // cell: 90 at an end only when the cells stay beyond it (60–90° of the tool's cells, its last
  // reaching 95°, is written over 0–180°).
  if ((first == 0.0 && (last == 90.0 || last == 180.0)) || (first == 90.0 && last == 180.0)) return m;
  const double lo = edgeBelow >= 90.0 ? 90.0 : 0.0;
  const double hi = lo == 0.0 && edgeAbove <= 90.0 ? 90.0 : 180.0;
  // Rows added at each end: a dark row a whole step out (the end cell keeps its edge) and one at
  // the range's end; where the range ends within a step, one row there that carries the end
  // cell's light out to its edge (the reader bounds its cell at the pole or the horizon).
  struct Added {
    double angle;
    double share;  // of the end row's intensity
  };
  auto cosDeg = [](double a) { return std::cos(radians(a)); };
  std::vector<Added> below, above;
  if (first > lo) {
    if (first - lo >= stepBelow) {
      below.push_back({lo, 0.0});
      if (first - stepBelow > lo) below.push_back({first - stepBelow, 0.0});
    } else {
      const double mid = 0.5 * (lo + first);
      below.push_back({lo, (cosDeg(edgeBelow) - cosDeg(mid)) / (cosDeg(lo) - cosDeg(mid))});
    }
  }
  if (last < hi) {
    if (hi - last >= stepAbove) {
      if (last + stepAbove < hi) above.push_back({last + stepAbove, 0.0});
      above.push_back({hi, 0.0});
    } else {
      const double mid = 0.5 * (last + hi);
      above.push_back({hi, (cosDeg(mid) - cosDeg(edgeAbove)) / (cosDeg(mid) - cosDeg(hi))});
    }
  }
  CGammaMatrix padded = m;
  padded.gammaAngles.clear();
  for (const Added& a : below) padded.gammaAngles.push_back(a.angle);
  padded.gammaAngles.insert(padded.gammaAngles.end(), g.begin(), g.end());
  for (const Added& a : above) padded.gammaAngles.push_back(a.angle);
  auto addedValue = [&](const Added& a, std::size_t i, std::size_t end) {
    if (a.share == 0.0) return 0.0;
    return a.share * (a.angle == 0.0 || a.angle == 180.0 ? meanOverC(end) : m.at(i, end));
  };
  padded.values.clear();
  for (std::size_t i = 0; i < s; ++i) {
    for (const Added& a : below) padded.values.push_back(addedValue(a, i, 0));
    for (std::size_t j = 0; j < t; ++j) padded.values.push_back(m.at(i, j));
    for (const Added& a : above) padded.values.push_back(addedValue(a, i, t - 1));
  }
  return padded;
}

std::string formatIes(const PhotometricFile& file, std::vector<std::string>* warnings) {
  validateMatrix(file.matrix, file.source);
  const CGammaMatrix m = withLm63VerticalRange(file.matrix);
  const std::size_t t = m.gammaCount();
  std::vector<std::string> lines;
  lines.emplace_back("IESNA:LM-63-2002");
  auto writeAsciiKeyword = [&](const std::string& keyword, std::string_view value) {
    writeKeyword(lines, keyword, value, warnings);
  };

  // Keywords: the four LM-63-2002 requires, then everything else the metadata holds.
  struct Required {
    std::string keyword;
    std::string_view older;  // the keyword an older or non-standard file holds it under ("" none)
    std::string fallback;
  };
  // (The test and its lab are the source's, else "unknown": a converted measurement is neither
  // computed nor the tool's; the files design and simulate write say what they are in both.
  // LM-63-1995's [DATE] is its issue date: a 2004 file converted today is not issued today.
  // [COMPANY], an EULUMDAT company or a non-standard keyword, is the manufacturer.)
  const Required required[] = {{"TEST", "", "unknown"},
                               {"TESTLAB", "", "unknown"},
                               {"ISSUEDATE", "DATE", todayUtc()},
                               {"MANUFAC", "COMPANY", "unknown"}};
  std::vector<bool> written(file.metadata.size(), false);
  bool hasLuminaire = false;
  for (std::size_t k = 0; k < file.metadata.size(); ++k) {
    const std::string& key = file.metadata[k].first;
    // (Derived keys are numbers of the numeric block; an empty value is no fact: "[BALL]" alone.)
    if (isDerivedKey(key)) written[k] = true;
    if (keywordValue(file.metadata[k].second).empty()) {
      written[k] = true;
      continue;
    }
    std::string keyword = keywordFor(key);
    // (An IES file's name falls back to its [LUMCAT]: that one is not written again as [LUMINAIRE].)
    if (keyword == "LUMINAIRE" ||
        (keyword == "LUMCAT" && file.format == PhotometricFormat::Ies && file.metadata[k].second == file.luminaireName))
      hasLuminaire = true;
  }
  // The first unwritten entry under keyword (a metadata key as upper case letters), or npos.
  auto entryFor = [&](std::string_view keyword) {
    for (std::size_t k = 0; k < file.metadata.size(); ++k)
      if (!written[k] && upper(keywordValue(file.metadata[k].first)) == keyword) return k;
    return std::string::npos;
  };
  for (const Required& entry : required) {
    std::string value = entry.fallback;
    std::size_t found = entryFor(entry.keyword);
    if (found == std::string::npos && entry.keyword == "MANUFAC" && !keywordValue(file.manufacturer).empty()) {
      value = file.manufacturer;
    } else {
      if (found == std::string::npos && !entry.older.empty()) found = entryFor(entry.older);
      if (found != std::string::npos) {
        value = file.metadata[found].second;
        written[found] = true;
      }
    }
    // The older keyword is written only when it says something else ([_DATE] beside [ISSUEDATE]).
    if (!entry.older.empty()) {
      const std::size_t older = entryFor(entry.older);
      if (older != std::string::npos && trim(file.metadata[older].second) == trim(value)) written[older] = true;
    }
    writeAsciiKeyword(entry.keyword, value);
  }
  if (!hasLuminaire && !file.luminaireName.empty()) {
    writeAsciiKeyword("LUMINAIRE", file.luminaireName);
    // (An EULUMDAT luminaire name is that [LUMINAIRE]: not again as [_LUMINAIRE_NAME].)
    for (std::size_t k = 0; k < file.metadata.size(); ++k) {
      if (file.metadata[k].first == eulumdat_key::kLuminaireName && trim(file.metadata[k].second) == trim(file.luminaireName)) written[k] = true;
    }
  }
  for (std::size_t k = 0; k < file.metadata.size(); ++k) {
    if (!written[k]) writeAsciiKeyword(keywordFor(file.metadata[k].first), file.metadata[k].second);
  }
  lines.emplace_back("TILT=NONE");

  // The most compact horizontal range that holds the matrix exactly.
  const CSymmetry symmetry = detectSymmetry(m);
  std::vector<double> horizontal, candela;
  switch (symmetry) {
    case CSymmetry::Rotational:
      horizontal = {0.0};
      candela.assign(m.values.begin(), m.values.begin() + static_cast<std::ptrdiff_t>(t));
      break;
    case CSymmetry::Quadrant:
    case CSymmetry::BilateralC0C180:
    case CSymmetry::BilateralC90C270: {
      StoredPlanes planes = storedPlanes(m, symmetry);
      horizontal = std::move(planes.cAngles);
      candela = std::move(planes.values);
      break;
    }
    case CSymmetry::None: {
      // 0..360 with the 360° plane repeating 0°; a missing 0° plane is interpolated in C.
      std::vector<double> zeroPlane;
      if (m.cAngles.front() == 0.0) {
        zeroPlane.assign(m.values.begin(), m.values.begin() + static_cast<std::ptrdiff_t>(t));
      } else {
        zeroPlane =
            expandSymmetry(m.cAngles, m.gammaAngles, m.values, CSymmetry::None, {0.0}, file.source).values;
        horizontal.push_back(0.0);
        candela = zeroPlane;
      }
      horizontal.insert(horizontal.end(), m.cAngles.begin(), m.cAngles.end());
      candela.insert(candela.end(), m.values.begin(), m.values.end());
      horizontal.push_back(360.0);
      candela.insert(candela.end(), zeroPlane.begin(), zeroPlane.end());
      break;
    }
  }

  // Lamps: relative photometry keeps the file's lumens per lamp; cd/klm is one 1000 lm lamp.
  int lamps = file.lampCount && *file.lampCount > 0 ? *file.lampCount : 1;
  double lumensPerLamp = -1.0;
  if (m.unit == IntensityUnit::CandelaPerKilolumen) {
    lamps = 1;
    lumensPerLamp = 1000.0;
  } else if (!file.absolutePhotometry && file.lampLumens && *file.lampLumens > 0.0) {
    lumensPerLamp = *file.lampLumens / lamps;
  }
  const double width = metadataNumber(file, kWidthKey).value_or(0.0);
  const double length = metadataNumber(file, kLengthKey).value_or(0.0);
  const double height = metadataNumber(file, kHeightKey).value_or(0.0);
  const double watts = std::max(0.0, metadataNumber(file, kInputWattsKey).value_or(0.0));
  lines.push_back(std::to_string(lamps) + " " + formatNumber(lumensPerLamp) + " 1 " + std::to_string(t) +
                  " " + std::to_string(horizontal.size()) + " 1 2 " + formatNumber(width) + " " +
                  formatNumber(length) + " " + formatNumber(height));
  lines.push_back("1 1 " + formatNumber(watts));
  writeNumbers(lines, m.gammaAngles, 0, t);
  writeNumbers(lines, horizontal, 0, horizontal.size());
  for (std::size_t i = 0; i < horizontal.size(); ++i) writeNumbers(lines, candela, i * t, t);

  std::string text;
  for (const std::string& line : lines) {
    text += line;
    text += "\r\n";
  }
  return text;
}

bool looksLikeIes(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  while (!text.empty() &&
         (text.front() == ' ' || text.front() == '\t' || text.front() == '\r' || text.front() == '\n'))
    text.remove_prefix(1);
  if (startsWithNoCase(text, "IESNA") || startsWithNoCase(text, "IES:")) return true;
  if (text.empty() || text.front() != '[') return false;
  std::string_view firstLine = text.substr(0, text.find_first_of("\r\n"));
  return firstLine.find(']') != std::string_view::npos;
}

std::string describeFileGenerationType(double value) {
  // LM-63-2019 Table 2, as eulumdat-rs's FileGenerationType encodes it too. (photompy's test
  // reads the digits as other flags, 1.01000 "simulated" and 1.00010 "interpolated"; the
  // standard's table, not a flag per digit, decides: 1.00010 is a computer simulation, and
  // 1.00000 a test at an unaccredited lab.)
  struct Entry {
    long digits;  // (value − 1) × 10^5
    const char* title;
  };
  static constexpr Entry kTable[] = {
      {1, "undefined"},
      {10, "computer simulation"},
      {0, "test at an unaccredited lab"},
      {100, "test at an unaccredited lab, lumen scaled"},
      {1000, "test at an unaccredited lab, interpolated angle set"},
      {1100, "test at an unaccredited lab, interpolated angle set, lumen scaled"},
      {10000, "test at an accredited lab"},
      {10100, "test at an accredited lab, lumen scaled"},
      {11000, "test at an accredited lab, interpolated angle set"},
      {11100, "test at an accredited lab, interpolated angle set, lumen scaled"},
  };
  const double scaled = (value - 1.0) * 1e5;
  if (!std::isfinite(scaled) || scaled < -0.001 || scaled > 11111.001) return "unrecognised";
  const long digits = std::lround(scaled);
  if (std::abs(scaled - static_cast<double>(digits)) > 1e-3) return "unrecognised";
  for (const Entry& entry : kTable) {
    if (entry.digits == digits) return entry.title;
  }
  return "unrecognised";
}

}  // namespace reflector
