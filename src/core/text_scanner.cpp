#include "core/text_scanner.h"

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <string>

#include "core/error.h"

namespace reflector {

std::string_view skipByteOrderMark(std::string_view text) {
  constexpr std::string_view kMark = "\xEF\xBB\xBF";
  return text.substr(0, kMark.size()) == kMark ? text.substr(kMark.size()) : text;
}

std::string formatShortest(double value) {
  char buffer[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
    if (std::strtod(buffer, nullptr) == value) break;
  }
  return buffer;
}

std::vector<double> parseHeaderNumbers(std::string_view words, const std::vector<std::string_view>& names,
                                       std::string_view source, int line) {
  std::vector<double> values(names.size(), 0.0);
  std::vector<bool> seen(names.size(), false);
  std::size_t position = 0;
  while (true) {
    while (position < words.size() && (words[position] == ' ' || words[position] == '\t')) ++position;
    if (position >= words.size()) break;
    std::size_t end = position;
    while (end < words.size() && words[end] != ' ' && words[end] != '\t') ++end;
    const std::string_view word = trim(words.substr(position, end - position));
    position = end;
    if (word.empty()) continue;
    const std::size_t equals = word.find('=');
    const std::string_view name = word.substr(0, equals);
    std::size_t which = names.size();
    for (std::size_t n = 0; n < names.size(); ++n) {
      if (name == names[n]) which = n;
    }
    if (which == names.size() || equals == std::string_view::npos) {
      throw errorAtLine(source, line, "unknown header field " + quoteForMessage(word));
    }
    const std::optional<double> value = parseFiniteDouble(word.substr(equals + 1));
    if (!value) throw errorAtLine(source, line, "header field " + std::string(names[which]) + " is not a number");
    if (seen[which]) throw errorAtLine(source, line, "header field " + std::string(names[which]) + " is given twice");
    values[which] = *value;
    seen[which] = true;
  }
  for (std::size_t n = 0; n < names.size(); ++n) {
    if (!seen[n]) throw errorAtLine(source, line, "header misses " + std::string(names[n]) + "=");
  }
  return values;
}

namespace {
bool isSpace(char ch) { return ch == ' ' || ch == '\t' || ch == '\r' || ch == '\n' || ch == '\f' || ch == '\v'; }
}  // namespace

std::optional<double> parseFiniteDouble(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return std::nullopt;
  // from_chars accepts "nan", "inf" and hexadecimal-free decimal forms; reject the first two.
  char first = token.front() == '-' && token.size() > 1 ? token[1] : token.front();
  if (!(first == '.' || (first >= '0' && first <= '9'))) return std::nullopt;
  double value = 0.0;
  auto [end, status] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (status != std::errc() || end != token.data() + token.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::vector<std::string_view> splitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n' || text[i] == '\r') {
      lines.push_back(text.substr(start, i - start));
      if (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      start = i + 1;
    }
  }
  if (start < text.size()) lines.push_back(text.substr(start));
  return lines;
}

std::string_view trim(std::string_view text) {
  while (!text.empty() && isSpace(text.front())) text.remove_prefix(1);
  while (!text.empty() && isSpace(text.back())) text.remove_suffix(1);
  return text;
}

bool looksBinary(std::string_view text) {
  std::size_t control = 0;
  for (char ch : text) {
    auto byte = static_cast<unsigned char>(ch);
    if (byte == 0) return true;
    if (byte < 0x20 && !isSpace(ch) && byte != 0x1a) ++control;  // 0x1a: DOS end-of-file marker
  }
  return control > 8 && control * 100 > text.size();
}

TextScanner::TextScanner(std::string_view text, std::string source, int firstLine)
    : TextScanner(text, std::move(source), firstLine, Options{}) {}

TextScanner::TextScanner(std::string_view text, std::string source, int firstLine, Options options)
    : text_(text), source_(std::move(source)), options_(options), currentLine_(firstLine), tokenLine_(firstLine) {}

void TextScanner::skipSpace() {
  while (position_ < text_.size()) {
    char ch = text_[position_];
    if (ch == '\n' || (ch == '\r' && (position_ + 1 >= text_.size() || text_[position_ + 1] != '\n'))) {
      ++currentLine_;
      ++position_;
    } else if (isSpace(ch) || (options_.commaIsSpace && ch == ',') || ch == '\x1a') {
      ++position_;
    } else if (options_.commentChar != '\0' && ch == options_.commentChar) {
      while (position_ < text_.size() && text_[position_] != '\n' && text_[position_] != '\r') ++position_;
    } else {
      return;
    }
  }
}

bool TextScanner::atEnd() {
  skipSpace();
  return position_ >= text_.size();
}

std::string_view TextScanner::next(std::string_view what) {
  skipSpace();
  tokenLine_ = currentLine_;
  if (position_ >= text_.size()) {
    throw errorAtLine(source_, currentLine_, "expected " + std::string(what) + ", found end of file");
  }
  std::size_t start = position_;
  while (position_ < text_.size()) {
    char ch = text_[position_];
    if (isSpace(ch) || (options_.commaIsSpace && ch == ',') ||
        (options_.commentChar != '\0' && ch == options_.commentChar))
      break;
    ++position_;
  }
  return text_.substr(start, position_ - start);
}

double TextScanner::nextDouble(std::string_view what) {
  std::string_view token = next(what);
  std::optional<double> value = parseFiniteDouble(token);
  if (!value) {
    throw errorAtLine(source_, tokenLine_,
                      "expected " + std::string(what) + " (a finite number), found " + quoteForMessage(token));
  }
  return *value;
}

long TextScanner::nextInteger(std::string_view what, long minimum, long maximum) {
  std::string_view token = next(what);
  std::optional<double> value = parseFiniteDouble(token);
  if (!value || *value != std::floor(*value)) {
    throw errorAtLine(source_, tokenLine_,
                      "expected " + std::string(what) + " (an integer), found " + quoteForMessage(token));
  }
  if (*value < static_cast<double>(minimum) || *value > static_cast<double>(maximum)) {
    throw errorAtLine(source_, tokenLine_,
                      std::string(what) + " " + quoteForMessage(token) + " is outside [" + std::to_string(minimum) +
                          ", " + std::to_string(maximum) + "]");
  }
  return static_cast<long>(*value);
}

}  // namespace reflector
