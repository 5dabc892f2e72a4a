#include "photometry/eulumdat.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <optional>

#include "core/error.h"
#include "core/text_encoding.h"
#include "core/text_scanner.h"
#include "photometry/ies.h"

namespace reflector {

namespace {

constexpr double kAngleTolerance = 1e-6;         // degrees: listed angles that agree this well are the same
constexpr std::size_t kMaxTextFieldLength = 78;  // characters a text field holds in a standard file
constexpr int kDirectRatioCount = 10;
constexpr double kMaxWrittenLampSets = 1000;  // lamp sets a writer keeps from metadata (a standard file has few)
constexpr std::string_view kUtf8ByteOrderMark = "\xEF\xBB\xBF";

namespace key = eulumdat_key;

// ---- Text encodings ----

// A text field as a standard file holds it: Latin-1 ('?' for characters Latin-1 lacks and for
// malformed UTF-8), control characters as spaces, trimmed, at most kMaxTextFieldLength bytes.
std::string latin1Field(std::string_view utf8) {
  std::string out;
  for (std::size_t position = 0; position < utf8.size();) {
    std::optional<char32_t> codePoint = decodeUtf8(utf8, position);
    if (!codePoint || *codePoint > 0xFF)
      out += '?';
    else if (*codePoint < 0x20 || *codePoint == 0x7F)
      out += ' ';
    else
      out += static_cast<char>(static_cast<unsigned char>(*codePoint));
  }
  std::string trimmed(trim(out));
  if (trimmed.size() > kMaxTextFieldLength) trimmed.resize(kMaxTextFieldLength);
  return std::string(trim(trimmed));
}

// ---- Numbers ----

// A number as EULUMDAT files write it: a decimal point, or a single decimal comma ("12,5").
std::optional<double> parseLdtNumber(std::string_view token) {
  std::size_t comma = token.find(',');
  if (comma == std::string_view::npos) return parseFiniteDouble(token);
  if (token.find(',', comma + 1) != std::string_view::npos || token.find('.') != std::string_view::npos)
    return std::nullopt;
  std::string withPoint(token);
  withPoint[comma] = '.';
  return parseFiniteDouble(withPoint);
}

// A number that reads back within 5e-9 relative: 9 significant digits, in fixed notation from
// 1e-4 up to 1e9 (%g's range), below 1e-4 with 15 decimals (absolute error 5e-16).
std::string formatNumber(double value) {
  if (value == 0.0) return "0";
  char buffer[48];
  const double magnitude = std::abs(value);
  if (magnitude >= 1e-4) {
    std::snprintf(buffer, sizeof buffer, "%.9g", value);
    return buffer;
  }
  std::snprintf(buffer, sizeof buffer, "%.15f", value);
  std::string text = buffer;
  while (!text.empty() && text.back() == '0') text.pop_back();
  if (!text.empty() && text.back() == '.') text.pop_back();
  return text == "-0" || text.empty() ? "0" : text;
}

bool isLineSpace(char ch) {
  return ch == ' ' || ch == '\t' || ch == '\f' || ch == '\v' || ch == '\r' || ch == '\n' || ch == '\x1a';
}

bool isBlank(std::string_view line) {
  return std::all_of(line.begin(), line.end(), isLineSpace);
}

// Whitespace-separated tokens in text.
std::size_t countTokens(std::string_view text) {
  std::size_t tokens = 0;
  bool inToken = false;
  for (char ch : text) {
    bool space = isLineSpace(ch);
    if (!space && !inToken) ++tokens;
    inToken = !space;
  }
  return tokens;
}

// Line (1-based) of the first byte that makes text look binary: a NUL, else the first control
// character that is not whitespace.
int lineOfFirstBinaryByte(std::string_view text) {
  std::size_t position = text.find('\0');
  if (position == std::string_view::npos) {
    position = 0;
    while (position < text.size()) {
      auto byte = static_cast<unsigned char>(text[position]);
      if (byte < 0x20 && !isLineSpace(text[position])) break;
      ++position;
    }
  }
  int line = 1;
  for (std::size_t k = 0; k < position && k < text.size(); ++k) {
    if (text[k] == '\n' || (text[k] == '\r' && (k + 1 >= text.size() || text[k + 1] != '\n'))) ++line;
  }
  return line;
}

// ---- The line reader ----

// Walks the lines of an EULUMDAT file. Header fields take one whole line each; the number blocks
// at the end take whitespace-separated tokens across lines (blank lines included). Every error
// names the line.
class LdtLineReader {
 public:
  LdtLineReader(std::vector<std::string_view> lines, const std::string& source)
      : lines_(std::move(lines)), source_(source) {}

  // Line (1-based) of the field or token read last.
  int line() const { return lastLine_; }
  std::size_t linesLeft() const { return lines_.size() - nextLine_; }
  // Numbers (tokens) not yet read: what the blocks at the end can still hold.
  std::size_t tokensLeft() const {
    std::size_t tokens = countTokens(rest_);
    for (std::size_t k = nextLine_; k < lines_.size(); ++k) tokens += countTokens(lines_[k]);
    return tokens;
  }

  // The next line, trimmed, as a text field.
  std::string_view textLine(std::string_view what) {
    if (nextLine_ >= lines_.size()) throw endOfFile(what);
    lastLine_ = static_cast<int>(nextLine_) + 1;
    return trim(lines_[nextLine_++]);
  }

  // The next line as one finite number.
  double headerNumber(std::string_view what) {
    std::string_view field = textLine(what);
    if (field.empty())
      throw errorAtLine(source_, lastLine_, "expected " + std::string(what) + ", found an empty line");
    std::optional<double> value = parseLdtNumber(field);
    if (value) return *value;
    bool severalTokens = std::any_of(field.begin(), field.end(), isLineSpace);
    throw errorAtLine(source_, lastLine_,
                      "expected " + std::string(what) +
                          (severalTokens ? " (one number a line), found " : " (a finite number), found ") +
                          quoteForMessage(field));
  }

  // The next line as an integer in [minimum, maximum] ("3.0" counts as 3).
  long headerInteger(std::string_view what, long minimum, long maximum) {
    double value = headerNumber(what);
    if (value != std::floor(value))
      throw errorAtLine(source_, lastLine_,
                        "expected " + std::string(what) + " (an integer), found " + formatNumber(value));
    if (value < static_cast<double>(minimum) || value > static_cast<double>(maximum))
      throw errorAtLine(source_, lastLine_,
                        std::string(what) + " " + formatNumber(value) + " is outside [" +
                            std::to_string(minimum) + ", " + std::to_string(maximum) + "]");
    return static_cast<long>(value);
  }

  // The next number of the blocks at the end; describe() names it for messages. The blocks may
  // hold several numbers a line and blank lines, but EULUMDAT holds one value a line: when the
  // numbers run out, a blank line among them is the empty field, and the message names it.
  template <class Describe>
  double blockNumber(const Describe& describe) {
    int blank = 0;
    std::optional<std::string_view> token = nextToken(&blank);
    if (blank != 0 && firstBlankLine_ == 0) {
      firstBlankLine_ = blank;
      firstBlankWhat_ = describe();
    }
    if (token && firstBlankLine_ != 0) valueAfterBlank_ = true;
    if (!token) {
      // (Blank lines at the end with no value after them: the file is short, not a field empty.)
      if (firstBlankLine_ == 0 || !valueAfterBlank_) throw endOfFile(describe());
      throw errorAtLine(source_, firstBlankLine_,
                        "empty field where " + firstBlankWhat_ +
                            " was expected (EULUMDAT holds one value a line; the values after it came a line "
                            "early, and the file ended at line " +
                            std::to_string(std::max(1, static_cast<int>(lines_.size()))) + " without " +
                            describe() + ")");
    }
    std::optional<double> value = parseLdtNumber(*token);
    if (!value)
      throw errorAtLine(source_, lastLine_,
                        "expected " + describe() + " (a finite number), found " + quoteForMessage(*token) +
                            blankNote());
    return *value;
  }

  // " (line L is empty where WHAT was expected: ...)" when a blank line came among the block
  // numbers read so far (a value out of place after it may be the next field's), else "".
  std::string blankNote() const {
    if (firstBlankLine_ == 0) return {};
    return " (line " + std::to_string(firstBlankLine_) + " is empty where " + firstBlankWhat_ +
           " was expected: EULUMDAT holds one value a line, so the values after it may be a field early)";
  }

  // The first non-blank token left after the last field, if any (its line becomes line()).
  std::optional<std::string_view> leftover() { return nextToken(); }

  // "expected WHAT, found end of file" at the last line, with an optional explanation.
  InputError endOfFile(std::string_view what, std::string_view why = {}) const {
    int lastLine = std::max(1, static_cast<int>(lines_.size()));
    return errorAtLine(source_, lastLine,
                       "expected " + std::string(what) + ", found end of file" +
                           (why.empty() ? std::string() : " (" + std::string(why) + ")"));
  }

 private:
  // The next token; *blank gets the first wholly blank line skipped on the way (0: none).
  std::optional<std::string_view> nextToken(int* blank = nullptr) {
    for (;;) {
      while (!rest_.empty() && isLineSpace(rest_.front())) rest_.remove_prefix(1);
      if (!rest_.empty()) break;
      if (nextLine_ >= lines_.size()) return std::nullopt;
      rest_ = lines_[nextLine_++];
      lastLine_ = static_cast<int>(nextLine_);
      if (blank && *blank == 0 && isBlank(rest_)) *blank = lastLine_;
    }
    std::size_t length = 0;
    while (length < rest_.size() && !isLineSpace(rest_[length])) ++length;
    std::string_view token = rest_.substr(0, length);
    rest_.remove_prefix(length);
    return token;
  }

  std::vector<std::string_view> lines_;
  const std::string& source_;
  std::size_t nextLine_ = 0;  // index of the next unread line
  std::string_view rest_;     // unread part of the line the blocks are in
  int lastLine_ = 1;
  int firstBlankLine_ = 0;      // the first blank line among the block numbers (0: none yet)
  std::string firstBlankWhat_;  // the number expected there
  bool valueAfterBlank_ = false;  // a number came after that blank line
};

CSymmetry symmetryOfIndicator(int symmetryIndicator) {
  switch (symmetryIndicator) {
    case 1:
      return CSymmetry::Rotational;
    case 2:
      return CSymmetry::BilateralC0C180;
    case 3:
      return CSymmetry::BilateralC90C270;
    case 4:
      return CSymmetry::Quadrant;
    default:
      return CSymmetry::None;
  }
}

int indicatorOfSymmetry(CSymmetry symmetry) {
  switch (symmetry) {
    case CSymmetry::None:
      return 0;
    case CSymmetry::Rotational:
      return 1;
    case CSymmetry::BilateralC0C180:
      return 2;
    case CSymmetry::BilateralC90C270:
      return 3;
    case CSymmetry::Quadrant:
      return 4;
  }
  return 0;
}

// Stored planes for Isym and Mc (see EulumdatFile::storedPlaneCount); 0 when out of range.
int storedPlanesFor(int symmetryIndicator, int cPlaneCount) {
  if (cPlaneCount < 1) return 0;
  switch (symmetryIndicator) {
    case 0:
      return cPlaneCount;
    case 1:
      return 1;
    case 2:
    case 3:
      return cPlaneCount / 2 + 1;
    case 4:
      return cPlaneCount / 4 + 1;
    default:
      return 0;
  }
}

// Index of angle in a list, or -1.
long indexOfAngle(const std::vector<double>& angles, double angle) {
  for (std::size_t k = 0; k < angles.size(); ++k)
    if (std::abs(angles[k] - angle) <= kAngleTolerance) return static_cast<long>(k);
  return -1;
}

// The common step of an evenly spaced list, or nullopt (also for fewer than two angles).
std::optional<double> evenStep(const std::vector<double>& angles) {
  if (angles.size() < 2) return std::nullopt;
  const double step = angles[1] - angles[0];
  for (std::size_t k = 2; k < angles.size(); ++k)
    if (std::abs(angles[k] - angles[k - 1] - step) > kAngleTolerance) return std::nullopt;
  return step;
}

// A warning when the header step (Dc or Dg) disagrees with the listed angles, which win.
void checkStep(EulumdatFile& ldt, const std::string& source, int headerLine, const char* name,
               double headerStep, const std::vector<double>& angles, const char* angleName) {
  if (headerStep == 0.0 || angles.size() < 2) return;  // 0: the file declares uneven steps
  std::optional<double> step = evenStep(angles);
  if (step && std::abs(*step - headerStep) <= kAngleTolerance) return;
  std::string listed = std::to_string(angles.size()) + " listed " + angleName + " angles (" +
                       formatNumber(angles.front()) + " to " + formatNumber(angles.back()) +
                       (step ? ", step " + formatNumber(*step) : std::string(", uneven steps")) + ")";
  ldt.warnings.push_back(source + ":" + std::to_string(headerLine) + ": " + name + " = " +
                         formatNumber(headerStep) + " in the header disagrees with the " + listed +
                         "; the listed angles are used");
}

// The note an angle list read by a declared count (Mc, Ng) adds to a value that breaks it: the
// list may have run past its end, or (previous) the list before it stopped short, so the value
// is another field's. "(Ng = 38 gamma angles declared on line 6: is the count too large?)".
struct DeclaredCount {
  const char* field;  // "Mc"
  long count;
  int line;
  const char* name;  // "C angles"
};
std::string countHint(const DeclaredCount& declared, const DeclaredCount* previous = nullptr) {
  std::string hint = " (" + std::string(declared.field) + " = " + std::to_string(declared.count) + " " +
                     declared.name + " declared on line " + std::to_string(declared.line) +
                     ": is the count too large";
  if (previous)
    hint += ", or " + std::string(previous->field) + " = " + std::to_string(previous->count) + " on line " +
            std::to_string(previous->line) + " too small";
  return hint + "?)";
}

// Reads an angle list of the blocks: count values in [low, high] (high excluded unless
// highIncluded), strictly ascending; a value that breaks the list is refused with hint
// (countHint) and the reader's blankNote. Returns the line of each angle.
std::vector<int> readAngles(LdtLineReader& in, const std::string& source, std::size_t count, const char* name,
                            const char* field, double low, double high, bool highIncluded,
                            std::vector<double>& angles, const std::string& hint) {
  std::vector<int> lines;
  angles.reserve(count);
  lines.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    double angle = in.blockNumber([&] {
      return std::string(name) + " angle " + std::to_string(k + 1) + " of " + std::to_string(count) + " (" +
             field + ")";
    });
    bool inRange = angle >= low && (highIncluded ? angle <= high : angle < high);
    if (!inRange)
      throw errorAtLine(source, in.line(),
                        std::string(name) + " angle " + formatNumber(angle) + " is outside [" +
                            formatNumber(low) + ", " + formatNumber(high) + (highIncluded ? "]" : ")") + hint +
                            in.blankNote());
    if (k > 0 && !(angle > angles.back()))
      throw errorAtLine(source, in.line(),
                        std::string(name) + " angles must ascend strictly: " + formatNumber(angle) +
                            " after " + formatNumber(angles.back()) + hint + in.blankNote());
    angles.push_back(angle);
    lines.push_back(in.line());
  }
  return lines;
}

// The listed C angles must hold the planes the symmetry indicator stores: C0..C180 for Isym 2,
// C270 through C0 to C90 for Isym 3, C0..C90 for Isym 4.
void checkStoredRange(const EulumdatFile& ldt, const std::string& source, const std::vector<int>& cLines) {
  const int isym = ldt.symmetryIndicator;
  if (isym < 2) return;
  const int stored = ldt.storedPlaneCount();
  const double first = isym == 3 ? 270.0 : 0.0;
  const double last = isym == 2 ? 180.0 : 90.0;
  const std::string planes = "Isym " + std::to_string(isym) + " stores the " + std::to_string(stored) +
                             " planes C" + formatNumber(first) + (isym == 3 ? " through C0" : "") + " to C" +
                             formatNumber(last);
  if (isym == 3 && indexOfAngle(ldt.cAngles, 270.0) < 0)
    throw errorAtLine(source, cLines.front(), planes + ", but C 270 is not among the listed C angles");
  const auto firstIndex = static_cast<std::size_t>(ldt.firstStoredPlane());
  if (std::abs(ldt.cAngles[firstIndex] - first) > kAngleTolerance)
    throw errorAtLine(source, cLines[firstIndex],
                      planes + ", but the listed C angles start at " + formatNumber(ldt.cAngles.front()));
  const auto lastIndex = static_cast<std::size_t>(ldt.storedPlaneIndex(stored - 1));
  if (std::abs(ldt.cAngles[lastIndex] - last) > kAngleTolerance)
    throw errorAtLine(source, cLines[lastIndex],
                      planes + ", but stored plane " + std::to_string(stored) + " is C" +
                          formatNumber(ldt.cAngles[lastIndex]));
}

}  // namespace

int EulumdatFile::storedPlaneCount() const {
  return storedPlanesFor(symmetryIndicator, cPlaneCount);
}

int EulumdatFile::firstStoredPlane() const {
  if (symmetryIndicator != 3) return 0;
  long index = indexOfAngle(cAngles, 270.0);
  return index >= 0 ? static_cast<int>(index) : 3 * (std::max(cPlaneCount, 0) / 4);
}

int EulumdatFile::storedPlaneIndex(int plane) const {
  if (cPlaneCount < 1) return 0;
  long index = static_cast<long>(firstStoredPlane()) + plane;
  return static_cast<int>(index % cPlaneCount);
}

EulumdatFile parseEulumdat(std::string_view text, const std::string& source) {
  // Refuse what is not text, and note a UTF-8 byte-order mark (the text is then UTF-8).
  if (looksLikeUtf16(text)) throw errorAtLine(source, 1, kUtf16NotSupported);
  if (looksBinary(text))
    throw errorAtLine(source, lineOfFirstBinaryByte(text), "binary data, not an EULUMDAT text file");
  bool utf8Text = false;
  if (text.substr(0, kUtf8ByteOrderMark.size()) == kUtf8ByteOrderMark) {
    text.remove_prefix(kUtf8ByteOrderMark.size());
    utf8Text = true;
  }
  if (isBlank(text)) throw errorAtLine(source, 1, "empty file: expected the company name (field 1)");

  LdtLineReader in(splitLines(text), source);
  auto textField = [&](std::string_view what) {
    std::string_view field = in.textLine(what);
    return utf8Text && isValidUtf8(field) ? std::string(field) : latin1ToUtf8(field);
  };
  auto refuseAtLine = [&](const std::string& what) { return errorAtLine(source, in.line(), what); };

  EulumdatFile ldt;
  // Fields 1–7: company, indicators, grid.
  ldt.company = textField("the company name (field 1)");
  ldt.typeIndicator = static_cast<int>(in.headerInteger("the type indicator Ityp (field 2)", 0, 3));
  ldt.symmetryIndicator = static_cast<int>(in.headerInteger("the symmetry indicator Isym (field 3)", 0, 4));
  ldt.cPlaneCount = static_cast<int>(in.headerInteger("the number of C planes Mc (field 4)", 1, INT_MAX));
  const int mcLine = in.line();
  const int isym = ldt.symmetryIndicator, mc = ldt.cPlaneCount;
  if ((isym == 2 || isym == 3) && mc % 2 != 0)
    throw refuseAtLine("Isym " + std::to_string(isym) +
                       " stores Mc/2 + 1 planes, so Mc must be even; found Mc = " + std::to_string(mc));
  if (isym == 4 && mc % 4 != 0)
    throw refuseAtLine(
        "Isym 4 stores Mc/4 + 1 planes (C0 to C90), so Mc must be a multiple of 4; found Mc = " +
        std::to_string(mc));
  ldt.cPlaneStep = in.headerNumber("the C plane step Dc (field 5)");
  const int dcLine = in.line();
  if (ldt.cPlaneStep < 0.0 || ldt.cPlaneStep > 360.0)
    throw refuseAtLine("the C plane step Dc " + formatNumber(ldt.cPlaneStep) + " is outside [0, 360]");
  ldt.gammaCount = static_cast<int>(in.headerInteger("the number of gamma angles Ng (field 6)", 1, INT_MAX));
  const int ngLine = in.line();
  const int ng = ldt.gammaCount;
  ldt.gammaStep = in.headerNumber("the gamma step Dg (field 7)");
  const int dgLine = in.line();
  if (ldt.gammaStep < 0.0 || ldt.gammaStep > 180.0)
    throw refuseAtLine("the gamma step Dg " + formatNumber(ldt.gammaStep) + " is outside [0, 180]");

  // Fields 8–12: text.
  ldt.measurementReport = textField("the measurement report (field 8)");
  ldt.luminaireName = textField("the luminaire name (field 9)");
  ldt.luminaireNumber = textField("the luminaire number (field 10)");
  ldt.fileName = textField("the file name (field 11)");
  ldt.dateUser = textField("the date/user (field 12)");

  // Fields 13–25: dimensions (mm), DFF, LORL, conversion factor, tilt.
  ldt.luminaireLength = in.headerNumber("the luminaire length/diameter (field 13)");
  ldt.luminaireWidth = in.headerNumber("the luminaire width (field 14)");
  ldt.luminaireHeight = in.headerNumber("the luminaire height (field 15)");
  ldt.luminousLength = in.headerNumber("the luminous area length/diameter (field 16)");
  ldt.luminousWidth = in.headerNumber("the luminous area width (field 17)");
  ldt.luminousHeightC0 = in.headerNumber("the luminous area height at C0 (field 18)");
  ldt.luminousHeightC90 = in.headerNumber("the luminous area height at C90 (field 19)");
  ldt.luminousHeightC180 = in.headerNumber("the luminous area height at C180 (field 20)");
  ldt.luminousHeightC270 = in.headerNumber("the luminous area height at C270 (field 21)");
  ldt.downwardFluxFraction = in.headerNumber("the downward flux fraction DFF (field 22)");
  ldt.lightOutputRatio = in.headerNumber("the light output ratio LORL (field 23)");
  ldt.conversionFactor = in.headerNumber("the conversion factor for intensities (field 24)");
  if (!(ldt.conversionFactor > 0.0))
    throw refuseAtLine("the conversion factor for intensities must be positive, found " +
                       formatNumber(ldt.conversionFactor));
  ldt.tilt = in.headerNumber("the tilt during measurement (field 25)");

  // Field 26: n lamp sets, written block-wise (all lamp counts, then all types, ...), one a line.
  // n must fit in the lines left before anything is allocated; a file that ends inside the lamp
  // sets (or an absurd n) is told which field it lacks.
  const long setCount = in.headerInteger("the number of lamp sets n (field 26)", 1, INT_MAX);
  auto setField = [](std::size_t k, const char* what, const char* field) {
    return what + (" of lamp set " + std::to_string(k + 1)) + " (field " + field + ")";
  };
  if (static_cast<double>(setCount) * 6.0 > static_cast<double>(in.linesLeft())) {
    static const char* const kSetFields[6][2] = {
        {"the number of lamps", "26a"},    {"the lamp type", "26b"},        {"the total flux", "26c"},
        {"the colour temperature", "26d"}, {"the colour rendering", "26e"}, {"the wattage", "26f"}};
    const std::size_t left = in.linesLeft(), sets = static_cast<std::size_t>(setCount);
    const std::size_t group = left / sets, set = left % sets;
    throw in.endOfFile(setField(set, kSetFields[group][0], kSetFields[group][1]),
                       "n = " + std::to_string(setCount) + " lamp sets need " + std::to_string(6 * setCount) +
                           " lines, " + std::to_string(left) + " remain");
  }
  ldt.lampSets.resize(static_cast<std::size_t>(setCount));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k)
    ldt.lampSets[k].lampCount =
        static_cast<int>(in.headerInteger(setField(k, "the number of lamps", "26a"), -INT_MAX, INT_MAX));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k)
    ldt.lampSets[k].lampType = textField(setField(k, "the lamp type", "26b"));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k) {
    double flux = in.headerNumber(setField(k, "the total flux", "26c"));
    if (k == 0 && !(flux > 0.0))
      throw refuseAtLine("the total flux of lamp set 1 must be positive (it turns cd/klm into cd), found " +
                         formatNumber(flux));
    if (flux < 0.0)
      throw refuseAtLine("the total flux of lamp set " + std::to_string(k + 1) +
                         " is negative: " + formatNumber(flux));
    ldt.lampSets[k].totalFluxLm = flux;
  }
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k)
    ldt.lampSets[k].colourTemperature = textField(setField(k, "the colour temperature", "26d"));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k)
    ldt.lampSets[k].colourRendering = textField(setField(k, "the colour rendering", "26e"));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k)
    ldt.lampSets[k].wattage = in.headerNumber(setField(k, "the wattage", "26f"));

  // Field 27: direct ratios; fields 28–29: the angles (the listed angles win over Dc and Dg).
  // They must fit in the numbers left before anything is allocated; a file that ends inside them
  // (or an absurd Mc or Ng) is told which number it lacks.
  const std::size_t numbersLeft = in.tokensLeft();
  const std::size_t angleNumbers = static_cast<std::size_t>(kDirectRatioCount) +
                                   static_cast<std::size_t>(mc) + static_cast<std::size_t>(ng);
  if (angleNumbers > numbersLeft) {
    const std::size_t missing = numbersLeft + 1;  // 1-based position of the first number the file lacks
    const std::size_t ratiosAndC = static_cast<std::size_t>(kDirectRatioCount) + static_cast<std::size_t>(mc);
    std::string what;
    if (missing <= static_cast<std::size_t>(kDirectRatioCount))
      what = "direct ratio " + std::to_string(missing) + " of " + std::to_string(kDirectRatioCount) +
             " (field 27)";
    else if (missing <= ratiosAndC)
      what = "C angle " + std::to_string(missing - kDirectRatioCount) + " of " + std::to_string(mc) +
             " (field 28)";
    else
      what =
          "gamma angle " + std::to_string(missing - ratiosAndC) + " of " + std::to_string(ng) + " (field 29)";
    throw in.endOfFile(what, "Mc = " + std::to_string(mc) + " and Ng = " + std::to_string(ng) + " need " +
                                 std::to_string(angleNumbers) + " numbers in fields 27-29, " +
                                 std::to_string(numbersLeft) + " remain");
  }
  ldt.directRatios.reserve(kDirectRatioCount);
  for (int k = 0; k < kDirectRatioCount; ++k)
    ldt.directRatios.push_back(in.blockNumber([&] {
      return "direct ratio " + std::to_string(k + 1) + " of " + std::to_string(kDirectRatioCount) +
             " (field 27)";
    }));
  const DeclaredCount mcDeclared{"Mc", mc, mcLine, mc == 1 ? "C angle" : "C angles"};
  const DeclaredCount ngDeclared{"Ng", ng, ngLine, ng == 1 ? "gamma angle" : "gamma angles"};
  std::vector<int> cLines = readAngles(in, source, static_cast<std::size_t>(mc), "C", "field 28", 0.0, 360.0,
                                       false, ldt.cAngles, countHint(mcDeclared));
  readAngles(in, source, static_cast<std::size_t>(ng), "gamma", "field 29", 0.0, 180.0, true, ldt.gammaAngles,
             countHint(ngDeclared, &mcDeclared));
  checkStoredRange(ldt, source, cLines);
  checkStep(ldt, source, dcLine, "Dc", ldt.cPlaneStep, ldt.cAngles, "C");
  checkStep(ldt, source, dgLine, "Dg", ldt.gammaStep, ldt.gammaAngles, "gamma");

  // Field 30: the stored planes' intensities (cd/klm), plane-major.
  const std::size_t stored = static_cast<std::size_t>(ldt.storedPlaneCount());
  const std::size_t t = static_cast<std::size_t>(ng);
  ldt.intensities.reserve(std::min(stored * t, in.tokensLeft()));
  for (std::size_t plane = 0; plane < stored; ++plane) {
    const double c = ldt.cAngles[static_cast<std::size_t>(ldt.storedPlaneIndex(static_cast<int>(plane)))];
    for (std::size_t j = 0; j < t; ++j) {
      double value = in.blockNumber([&] {
        return "the intensity at C " + formatNumber(c) + ", gamma " + formatNumber(ldt.gammaAngles[j]) +
               " (field 30, value " + std::to_string(plane * t + j + 1) + " of " +
               std::to_string(stored * t) + ")";
      });
      if (value < 0.0) throw refuseAtLine("negative intensity " + formatNumber(value) + in.blankNote());
      ldt.intensities.push_back(value);
      ldt.intensityLines.push_back(in.line());
    }
  }
  if (std::optional<std::string_view> extra = in.leftover())
    throw refuseAtLine("unexpected " + quoteForMessage(*extra) + " after the " + std::to_string(stored * t) +
                       " intensities of field 30");
  if (ldt.lampSets.size() > 1)
    ldt.warnings.push_back(source + ": " + std::to_string(ldt.lampSets.size()) +
                           " lamp sets; the intensities are scaled with the first set's flux");
  // (0 lamps of 4828 lm was read without a word; helper-72. Negative counts mark absolute
  // photometry in some files.)
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k) {
    if (ldt.lampSets[k].lampCount == 0 && ldt.lampSets[k].totalFluxLm > 0.0) {
      ldt.warnings.push_back(source + ": lamp set " + std::to_string(k + 1) + " has 0 lamps (field 26a) but a total flux of " +
                             formatNumber(ldt.lampSets[k].totalFluxLm) + " lm (field 26c): read as one lamp set of that flux");
    }
  }
  return ldt;
}

PhotometricFile toPhotometricFile(const EulumdatFile& ldt, const std::string& source) {
  // The counts must match the lists (ldt need not come from parseEulumdat).
  const int isym = ldt.symmetryIndicator;
  if (isym < 0 || isym > 4)
    throw errorInFile(source, "symmetry indicator Isym " + std::to_string(isym) + " is outside [0, 4]");
  if (ldt.cPlaneCount < 1 || ldt.cAngles.size() != static_cast<std::size_t>(ldt.cPlaneCount))
    throw errorInFile(source, "Mc = " + std::to_string(ldt.cPlaneCount) + " but " +
                                  std::to_string(ldt.cAngles.size()) + " C angles are listed");
  if (ldt.gammaCount < 1 || ldt.gammaAngles.size() != static_cast<std::size_t>(ldt.gammaCount))
    throw errorInFile(source, "Ng = " + std::to_string(ldt.gammaCount) + " but " +
                                  std::to_string(ldt.gammaAngles.size()) + " gamma angles are listed");
  const std::size_t stored = static_cast<std::size_t>(ldt.storedPlaneCount());
  const std::size_t t = ldt.gammaAngles.size();
  if (stored < 1 || stored > ldt.cAngles.size())
    throw errorInFile(source, "Isym " + std::to_string(isym) + " cannot store its planes among Mc = " +
                                  std::to_string(ldt.cPlaneCount) + " C planes");
  if (ldt.intensities.size() != stored * t)
    throw errorInFile(source, "expected " + std::to_string(stored * t) + " intensities (" +
                                  std::to_string(stored) + " stored planes x " + std::to_string(t) +
                                  "), found " + std::to_string(ldt.intensities.size()));
  if (ldt.lampSets.empty()) throw errorInFile(source, "no lamp set, so no flux to turn cd/klm into cd");
  const double lampFlux = ldt.lampSets.front().totalFluxLm;
  if (!std::isfinite(lampFlux) || !(lampFlux > 0.0))
    throw errorInFile(source,
                      "the first lamp set's total flux must be positive, found " + formatNumber(lampFlux));
  if (!std::isfinite(ldt.conversionFactor) || !(ldt.conversionFactor > 0.0))
    throw errorInFile(source,
                      "the conversion factor must be positive, found " + formatNumber(ldt.conversionFactor));
  // Angles must be valid before expandSymmetry searches them.
  CGammaMatrix grid;
  grid.cAngles = ldt.cAngles;
  grid.gammaAngles = ldt.gammaAngles;
  grid.values.assign(ldt.cAngles.size() * t, 0.0);
  validateMatrix(grid, source);

  // cd/klm × (lamp flux / 1000 lm) × conversion factor = cd.
  const double candelaPerFileUnit = lampFlux / 1000.0 * ldt.conversionFactor;
  std::vector<double> storedC(stored);
  for (std::size_t plane = 0; plane < stored; ++plane)
    storedC[plane] = ldt.cAngles[static_cast<std::size_t>(ldt.storedPlaneIndex(static_cast<int>(plane)))];
  const double storedFirst = storedC.front(), storedLast = storedC.back();
  std::vector<double> storedValues = ldt.intensities;
  for (std::size_t k = 0; k < storedValues.size(); ++k) {
    storedValues[k] *= candelaPerFileUnit;
    if (storedValues[k] > kMaxIntensity) {
      const std::string what = "the intensity " + formatNumber(ldt.intensities[k]) + " cd/klm (" +
                               formatNumber(storedValues[k]) + " cd) is above 1e12 cd (no luminaire comes near)";
      if (k < ldt.intensityLines.size()) throw errorAtLine(source, ldt.intensityLines[k], what);
      throw errorInFile(source, what);
    }
  }
  if (isym == 3) {
    // The block runs C270 -> C0 -> C90; its mirror images about the C90-C270 plane run C270
    // down to C90. Reverse the planes so expandSymmetry sees C90..C270 ascending.
    for (double& c : storedC) c = storedAngleFor(c, CSymmetry::BilateralC90C270);
    std::reverse(storedC.begin(), storedC.end());
    std::vector<double> reversed;
    reversed.reserve(storedValues.size());
    for (std::size_t plane = stored; plane-- > 0;)
      reversed.insert(reversed.end(), storedValues.begin() + static_cast<std::ptrdiff_t>(plane * t),
                      storedValues.begin() + static_cast<std::ptrdiff_t>((plane + 1) * t));
    storedValues = std::move(reversed);
  }
  for (std::size_t plane = 1; plane < stored; ++plane)
    if (!(storedC[plane] > storedC[plane - 1]))
      throw errorInFile(source, "the stored planes of Isym " + std::to_string(isym) +
                                    " do not match the listed C angles (C " + formatNumber(storedFirst) +
                                    " to C " + formatNumber(storedLast) + ")");

  PhotometricFile file;
  file.format = PhotometricFormat::Eulumdat;
  file.version = "EULUMDAT";
  file.source = source;
  file.symmetry = symmetryOfIndicator(isym);
  file.matrix = expandSymmetry(storedC, ldt.gammaAngles, storedValues, file.symmetry, ldt.cAngles, source);
  file.matrix.unit = IntensityUnit::Candela;
  file.matrix.horizonBounded = true;  // a 0–90° (or 90–180°) table is one hemisphere
  validateMatrix(file.matrix, source);
  file.storedCCount = stored;
  file.storedGammaCount = t;
  file.storedCFirst = storedFirst;  // file order: C270 and C90 for Isym 3
  file.storedCLast = storedLast;
  file.storedGammaFirst = ldt.gammaAngles.front();
  file.storedGammaLast = ldt.gammaAngles.back();

  const EulumdatLampSet& firstSet = ldt.lampSets.front();
  file.absolutePhotometry = ldt.absolutePhotometry();
  if (!file.absolutePhotometry) file.lampLumens = lampFlux;
  long long lamps = firstSet.lampCount;
  file.lampCount = static_cast<int>(std::min<long long>(lamps < 0 ? -lamps : lamps, INT_MAX));
  file.multiplier = ldt.conversionFactor;
  file.manufacturer = ldt.company;
  file.luminaireName = ldt.luminaireName;

  // Every header field by name.
  auto& meta = file.metadata;
  auto addNumber = [&](std::string name, double value) {
    meta.emplace_back(std::move(name), formatNumber(value));
  };
  meta.emplace_back(key::kCompany, ldt.company);
  meta.emplace_back(key::kTypeIndicator, std::to_string(ldt.typeIndicator));
  meta.emplace_back(key::kSymmetryIndicator, std::to_string(ldt.symmetryIndicator));
  meta.emplace_back(key::kCPlaneCount, std::to_string(ldt.cPlaneCount));
  addNumber(key::kCPlaneStep, ldt.cPlaneStep);
  meta.emplace_back(key::kGammaCount, std::to_string(ldt.gammaCount));
  addNumber(key::kGammaStep, ldt.gammaStep);
  meta.emplace_back(key::kMeasurementReport, ldt.measurementReport);
  meta.emplace_back(key::kLuminaireName, ldt.luminaireName);
  meta.emplace_back(key::kLuminaireNumber, ldt.luminaireNumber);
  meta.emplace_back(key::kFileName, ldt.fileName);
  meta.emplace_back(key::kDateUser, ldt.dateUser);
  addNumber(key::kLuminaireLength, ldt.luminaireLength);
  addNumber(key::kLuminaireWidth, ldt.luminaireWidth);
  addNumber(key::kLuminaireHeight, ldt.luminaireHeight);
  addNumber(key::kLuminousLength, ldt.luminousLength);
  addNumber(key::kLuminousWidth, ldt.luminousWidth);
  addNumber(key::kLuminousHeightC0, ldt.luminousHeightC0);
  addNumber(key::kLuminousHeightC90, ldt.luminousHeightC90);
  addNumber(key::kLuminousHeightC180, ldt.luminousHeightC180);
  addNumber(key::kLuminousHeightC270, ldt.luminousHeightC270);
  addNumber(key::kDownwardFluxFraction, ldt.downwardFluxFraction);
  addNumber(key::kLightOutputRatio, ldt.lightOutputRatio);
  addNumber(key::kConversionFactor, ldt.conversionFactor);
  addNumber(key::kTilt, ldt.tilt);
  meta.emplace_back(key::kLampSetCount, std::to_string(ldt.lampSets.size()));
  for (std::size_t k = 0; k < ldt.lampSets.size(); ++k) {
    const EulumdatLampSet& set = ldt.lampSets[k];
    meta.emplace_back(key::lampSet(k, key::kLampCount), std::to_string(set.lampCount));
    meta.emplace_back(key::lampSet(k, key::kLampType), set.lampType);
    addNumber(key::lampSet(k, key::kLampFlux), set.totalFluxLm);
    meta.emplace_back(key::lampSet(k, key::kColourTemperature), set.colourTemperature);
    meta.emplace_back(key::lampSet(k, key::kColourRendering), set.colourRendering);
    addNumber(key::lampSet(k, key::kWattage), set.wattage);
  }
  std::string ratios;
  for (double ratio : ldt.directRatios) {
    if (!ratios.empty()) ratios += ' ';
    ratios += formatNumber(ratio);
  }
  meta.emplace_back(key::kDirectRatios, ratios);
  file.warnings = ldt.warnings;
  return file;
}

namespace {

const std::string* findMetadata(const PhotometricFile& file, std::string_view name) {
  for (const auto& [metaKey, value] : file.metadata)
    if (metaKey == name) return &value;
  return nullptr;
}

double metadataNumber(const PhotometricFile& file, std::string_view name, double fallback) {
  const std::string* value = findMetadata(file, name);
  if (!value) return fallback;
  std::optional<double> number = parseLdtNumber(trim(*value));
  return number ? *number : fallback;
}

std::string metadataText(const PhotometricFile& file, std::string_view name, std::string_view fallback) {
  const std::string* value = findMetadata(file, name);
  return value ? *value : std::string(fallback);
}

// The ten direct ratios a previous read left in metadata, or ten zeros (not computed here).
std::vector<double> metadataDirectRatios(const PhotometricFile& file) {
  std::vector<double> ratios(kDirectRatioCount, 0.0);
  const std::string* value = findMetadata(file, key::kDirectRatios);
  if (!value) return ratios;
  TextScanner scanner(*value, file.source);
  std::vector<double> found;
  while (!scanner.atEnd() && found.size() <= static_cast<std::size_t>(kDirectRatioCount)) {
    std::optional<double> number = parseLdtNumber(scanner.next("a direct ratio"));
    if (!number) return ratios;
    found.push_back(*number);
  }
  return found.size() == ratios.size() ? found : ratios;
}

// The step Dc / Dg a writer states: the common step of evenly spaced angles from 0, else 0
// (readers that place plane i at i · Dc turned C planes 5, 15, … written with Dc 10 by 5°).
double headerStep(const std::vector<double>& angles) {
  if (angles.empty() || angles.front() != 0.0) return 0.0;
  std::optional<double> step = evenStep(angles);
  return step ? *step : 0.0;
}

}  // namespace

// (eulumdat.h) The matrix on angle lists that begin at 0°, as EULUMDAT's fields 28 and 29 require (readers
// that build the angles from Dc / Dg, or take the first as 0°, turned a C list from 45° by 45°
// and put a 90–180° uplight in the lower hemisphere). The γ range as formatIes pads it
// (withLm63VerticalRange); a 90–180° table, which LM-63 allows and EULUMDAT not, gets dark rows
// at 0° and a thousandth of a step below 90°, so that the horizon row's cell still reads as
// starting there (the flux changes by a thousandth of that cell's). A missing C0 plane is
// interpolated in C from its neighbours, as formatIes does it; one C plane becomes 24.
CGammaMatrix eulumdatGrid(const CGammaMatrix& matrix, const std::string& source) {
  CGammaMatrix m = withLm63VerticalRange(matrix);
  if (m.gammaAngles.front() > 0.0) {
    const std::size_t s = m.cCount(), t = m.gammaCount();
    const double first = m.gammaAngles.front();
    const double step = t > 1 ? m.gammaAngles[1] - first : first;
    std::vector<double> below{0.0};
    if (first - 1e-3 * step > 0.0) below.push_back(first - 1e-3 * step);
    CGammaMatrix padded = m;
    padded.gammaAngles = below;
    padded.gammaAngles.insert(padded.gammaAngles.end(), m.gammaAngles.begin(), m.gammaAngles.end());
    padded.values.clear();
    for (std::size_t i = 0; i < s; ++i) {
      padded.values.insert(padded.values.end(), below.size(), 0.0);
      for (std::size_t j = 0; j < t; ++j) padded.values.push_back(m.at(i, j));
    }
    m = std::move(padded);
  }
  // One C plane (an IES file's rotational profile, nH = 1) as real Isym 1 files write it: 24
  // planes 15° apart, one stored (Mc 1 with Dc 0 stopped readers that step by Dc; helper-82),
  // whatever C the one plane had (C 30 alone became C 0 and C 30; helper-84).
  if (m.cCount() == 1) {
    CGammaMatrix planes = m;
    planes.cAngles.clear();
    planes.values.clear();
    for (int i = 0; i < 24; ++i) {
      planes.cAngles.push_back(15.0 * i);
      planes.values.insert(planes.values.end(), m.values.begin(), m.values.end());
    }
    m = std::move(planes);
  }
  if (m.cAngles.front() > 0.0) {
    CGammaMatrix withZero =
        expandSymmetry(m.cAngles, m.gammaAngles, m.values, CSymmetry::None, {0.0}, source);
    withZero.cAngles.insert(withZero.cAngles.end(), m.cAngles.begin(), m.cAngles.end());
    withZero.values.insert(withZero.values.end(), m.values.begin(), m.values.end());
    withZero.unit = m.unit;
    withZero.horizonBounded = m.horizonBounded;
    m = std::move(withZero);
  }
  return m;
}

std::string formatEulumdat(const PhotometricFile& file) {
  validateMatrix(file.matrix, file.source);
  const CGammaMatrix m = eulumdatGrid(file.matrix, file.source);

  // The flux the cd/klm values relate to: the rated lamp lumens, else the matrix's own flux.
  // A cd/klm matrix is written as it is, against the lamp lumens or 1000 lm.
  const bool relativeMatrix = m.unit == IntensityUnit::CandelaPerKilolumen;
  // DFF and LORL as the table will be read back: a 0–90° table is one hemisphere (the reader's
  // horizonBounded), where the tool's own grid's last cell reached half a step past the horizon
  // (a design's result.ldt said DFF 98.68 % and LORL 89.14 % of a table that reads 100 % and 87.97 %).
  CGammaMatrix asRead = m;
  asRead.horizonBounded = true;
  const FluxSplit split = fluxSplit(asRead);
  if (!std::isfinite(split.total))
    throw errorInFile(file.source, "the intensities are too large to integrate");
  double lampFlux = 1000.0;
  const bool rated = file.lampLumens && std::isfinite(*file.lampLumens) && *file.lampLumens > 0.0;
  if (rated)
    lampFlux = *file.lampLumens;
  else if (!relativeMatrix && split.total > 0.0)
    lampFlux = split.total;
  // Candela with no rated lamp (a .cgamma file, an absolute IES or EULUMDAT one) is absolute
  // photometry, as formatIes writes it (lumens −1) and `info` reports it: a positive lamp count
  // made up a lamp of the matrix's flux and said LORL 100 %. A design's result has its lamp.
  const bool absolute = !relativeMatrix && (file.absolutePhotometry || !rated);
  const double fileUnitsPerMatrixUnit = relativeMatrix ? 1.0 : 1000.0 / lampFlux;
  const double luminaireFlux = relativeMatrix ? split.total * lampFlux / 1000.0 : split.total;

  // The most compact symmetry that holds the matrix exactly, and the planes it stores.
  CSymmetry symmetry = detectSymmetry(m);
  StoredPlanes planes = storedPlanes(m, symmetry);
  const int mc = static_cast<int>(std::min<std::size_t>(m.cCount(), INT_MAX));
  if (planes.cAngles.size() != static_cast<std::size_t>(storedPlanesFor(indicatorOfSymmetry(symmetry), mc))) {
    symmetry = CSymmetry::None;  // a grid the indicator's plane count cannot describe
    planes = storedPlanes(m, symmetry);
  }
  const int isym = indicatorOfSymmetry(symmetry);
  // Keep a previous Ityp unless it claims rotational symmetry (1) that the matrix lacks.
  const double keptType = metadataNumber(file, key::kTypeIndicator, -1.0);
  int ityp = isym == 1 ? 1 : 3;
  if (keptType >= 0.0 && keptType <= 3.0 && keptType == std::floor(keptType) &&
      !(keptType == 1.0 && isym != 1))
    ityp = static_cast<int>(keptType);

  double dff = split.total > 0.0 ? 100.0 * split.downward / split.total : 0.0;
  double lorl = 100.0 * luminaireFlux / lampFlux;
  dff = metadataNumber(file, key::kDownwardFluxFraction, dff);
  lorl = metadataNumber(file, key::kLightOutputRatio, lorl);

  std::string out;
  auto line = [&](std::string_view field) {
    out += field;
    out += "\r\n";
  };
  auto text = [&](std::string_view utf8) { line(latin1Field(utf8)); };
  auto number = [&](double value) { line(formatNumber(value)); };
  auto kept = [&](std::string_view name, std::string_view fallback) {
    text(metadataText(file, name, fallback));
  };
  auto keptNumber = [&](std::string_view name) { number(metadataNumber(file, name, 0.0)); };

  text(file.manufacturer.empty() ? "unknown" : file.manufacturer);    // 1
  line(std::to_string(ityp));                                           // 2
  line(std::to_string(isym));                                           // 3
  line(std::to_string(m.cCount()));                                     // 4
  number(headerStep(m.cAngles));                                        // 5
  line(std::to_string(m.gammaCount()));                                 // 6
  number(headerStep(m.gammaAngles));                                    // 7
  kept(key::kMeasurementReport, "unknown");                           // 8
  text(file.luminaireName.empty() ? "unknown" : file.luminaireName);  // 9
  kept(key::kLuminaireNumber, "unknown");                             // 10
  kept(key::kFileName, "unknown");                                    // 11
  kept(key::kDateUser, todayUtc());                                     // 12
  for (const char* dimension : {key::kLuminaireLength, key::kLuminaireWidth, key::kLuminaireHeight,
                                key::kLuminousLength, key::kLuminousWidth, key::kLuminousHeightC0,
                                key::kLuminousHeightC90, key::kLuminousHeightC180, key::kLuminousHeightC270})
    keptNumber(dimension);  // 13–21
  number(dff);              // 22
  number(lorl);             // 23
  number(1.0);              // 24: the intensities below are already scaled
  keptNumber(key::kTilt);   // 25

  // 26: the lamp sets a previous read left (the first one's lamps and flux the matrix's), else
  // one, block-wise as the reader takes them; a negative lamp count marks absolute photometry.
  const int lamps = file.lampCount && *file.lampCount > 0 ? *file.lampCount : 1;
  const double keptSets = metadataNumber(file, key::kLampSetCount, 1.0);
  const std::size_t sets =
      keptSets >= 1.0 && keptSets <= kMaxWrittenLampSets && keptSets == std::floor(keptSets)
          ? static_cast<std::size_t>(keptSets)
          : 1;
  line(std::to_string(sets));
  line(std::to_string(absolute ? -lamps : lamps));
  for (std::size_t k = 1; k < sets; ++k) {
    const double count = metadataNumber(file, key::lampSet(k, key::kLampCount), 1.0);
    line(std::to_string(std::abs(count) <= INT_MAX ? static_cast<int>(count) : 1));
  }
  for (std::size_t k = 0; k < sets; ++k) kept(key::lampSet(k, key::kLampType), "unknown");
  number(lampFlux);
  for (std::size_t k = 1; k < sets; ++k) number(std::max(0.0, metadataNumber(file, key::lampSet(k, key::kLampFlux), 0.0)));
  for (std::size_t k = 0; k < sets; ++k) kept(key::lampSet(k, key::kColourTemperature), "");
  for (std::size_t k = 0; k < sets; ++k) kept(key::lampSet(k, key::kColourRendering), "");
  for (std::size_t k = 0; k < sets; ++k) keptNumber(key::lampSet(k, key::kWattage));

  // 27–30: direct ratios, every C angle, every gamma angle, the stored planes in cd/klm.
  for (double ratio : metadataDirectRatios(file)) number(ratio);
  for (double c : m.cAngles) number(c);
  for (double gamma : m.gammaAngles) number(gamma);
  // Isym 3 stores C270 -> C0 -> C90, the mirror images of C90..C270 in descending order.
  const std::size_t t = m.gammaCount(), planeCount = planes.cAngles.size();
  for (std::size_t k = 0; k < planeCount; ++k) {
    const std::size_t plane = symmetry == CSymmetry::BilateralC90C270 ? planeCount - 1 - k : k;
    for (std::size_t j = 0; j < t; ++j) number(planes.values[plane * t + j] * fileUnitsPerMatrixUnit);
  }
  return out;
}

namespace {
// Every text field formatEulumdat writes from the file (after carryMetadata): its name and value.
template <class Visit>
void forEachEulumdatTextField(const PhotometricFile& file, const Visit& visit) {
  namespace key = eulumdat_key;
  visit("company", file.manufacturer);
  visit("luminaire name", file.luminaireName);
  for (const auto& [name, value] : file.metadata) {
    if (name == key::kMeasurementReport || name == key::kLuminaireNumber || name == key::kFileName || name == key::kDateUser ||
        name.find(key::kLampType) != std::string::npos || name.find(key::kColourTemperature) != std::string::npos ||
        name.find(key::kColourRendering) != std::string::npos)
      visit(name, value);
  }
}
}  // namespace

std::vector<std::string> eulumdatCutFields(const PhotometricFile& file) {
  std::vector<std::string> cut;
  forEachEulumdatTextField(file, [&](const std::string& what, std::string_view value) {
    // (Measured as written: Latin-1, one byte a character, trimmed.)
    std::string latin1;
    for (std::size_t position = 0; position < value.size();) {
      decodeUtf8(value, position);
      latin1 += 'x';
    }
    const std::size_t length = trim(value).empty() ? 0 : latin1.size();
    if (length > kMaxTextFieldLength) cut.push_back(what + ", " + std::to_string(length) + " characters");
  });
  return cut;
}

std::vector<std::string> eulumdatReplacedCharacters(const PhotometricFile& file) {
  std::vector<std::string> replaced;
  forEachEulumdatTextField(file, [&](const std::string& what, std::string_view value) {
    std::size_t lacking = 0;
    for (std::size_t position = 0; position < value.size();) {
      const std::optional<char32_t> codePoint = decodeUtf8(value, position);
      if (!codePoint || *codePoint > 0xFF) ++lacking;
    }
    if (lacking > 0) {
      replaced.push_back("the " + what + " written with '?' for " + std::to_string(lacking) +
                         (lacking == 1 ? " character" : " characters") + " Latin-1 lacks");
    }
  });
  return replaced;
}

}  // namespace reflector
