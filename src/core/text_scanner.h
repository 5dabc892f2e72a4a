#pragma once
// Strict text parsing for the photometric readers: numbers that must be finite, counts that
// must lie in a range, and a line-aware token scanner so every message names its line.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace reflector {

// Parses the whole token as a finite decimal number (a leading '+' is allowed).
// Returns nullopt for anything else: empty, trailing characters, NaN, infinity, overflow.
std::optional<double> parseFiniteDouble(std::string_view token);

// Splits text into lines, accepting LF, CRLF and lone CR endings. A final line without an
// ending is kept; a trailing empty line after the last ending is not.
std::vector<std::string_view> splitLines(std::string_view text);

// text without a leading UTF-8 byte-order mark (a spreadsheet's UTF-8 export starts with one).
std::string_view skipByteOrderMark(std::string_view text);

// Trims ASCII whitespace (space, tab, CR, LF, FF, VT) from both ends.
std::string_view trim(std::string_view text);

// True when text holds a NUL byte or many control characters: such a file is binary, not text.
bool looksBinary(std::string_view text);

// A value a message names: the fewest digits (6 to 17) that read back as it, so that 89.0000001
// refused by [1, 89] is not shown as "got 89", nor 10.1 as 10.099999999999999.
std::string formatShortest(double value);

// The "name=number" words of a header line after its prefix ("nx=4 ny=8 xmin=-100 ..." of
// "# reflector heights nx=4 ..."): one value per name, in names' order. Throws InputError at
// source:line naming an unknown field, one that is not a number, or the first one missing.
std::vector<double> parseHeaderNumbers(std::string_view words, const std::vector<std::string_view>& names,
                                       std::string_view source, int line = 1);

// Reads whitespace-separated tokens (optionally also comma-separated, optionally with a
// comment character that skips to the end of the line) and remembers the line of each token.
class TextScanner {
 public:
  struct Options {
    bool commaIsSpace = false;
    char commentChar = '\0';  // '\0': no comments
  };

  TextScanner(std::string_view text, std::string source, int firstLine = 1);
  TextScanner(std::string_view text, std::string source, int firstLine, Options options);

  // True when only whitespace (and comments) remain.
  bool atEnd();
  // The next token; throws InputError "expected WHAT, found end of file" at the end.
  std::string_view next(std::string_view what);
  // The next token as a finite number; throws InputError naming WHAT and the line otherwise.
  double nextDouble(std::string_view what);
  // The next token as an integer in [minimum, maximum]. A number like "3.0" is accepted as 3.
  long nextInteger(std::string_view what, long minimum, long maximum);

  // The line of the token returned last (or of the current position before any token).
  int line() const { return tokenLine_; }
  const std::string& source() const { return source_; }
  // The text not yet consumed (for readers that switch back to line-based parsing).
  std::string_view rest() const { return text_.substr(position_); }

 private:
  void skipSpace();

  std::string_view text_;
  std::string source_;
  Options options_;
  std::size_t position_ = 0;
  int currentLine_ = 1;
  int tokenLine_ = 1;
};

}  // namespace reflector
