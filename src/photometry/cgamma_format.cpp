#include "photometry/cgamma_format.h"

#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "core/text_scanner.h"

namespace reflector {

namespace {
// Each number takes at least two characters ("0 "), so no valid file of n bytes can hold more
// than n/2 numbers: counts beyond that are refused before anything is allocated.
std::size_t maxNumbersIn(std::string_view text) { return text.size() / 2 + 1; }

// An angle or intensity as the IES and EULUMDAT messages print it ("0 after 90", not
// "0.000000 after 90.000000").
std::string shown(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}
}  // namespace

PhotometricFile parseCGamma(std::string_view text, const std::string& source) {
  if (looksBinary(text)) throw errorInFile(source, "binary data, not a .cgamma text file");
  text = skipByteOrderMark(text);  // as the IES, EULUMDAT and CSV readers (an editor's UTF-8 mark)
  TextScanner scanner(text, source, 1, {.commaIsSpace = false, .commentChar = '#'});
  if (scanner.atEnd()) throw errorInFile(source, "empty file: expected 's t' (the C and gamma angle counts)");
  constexpr long kMaxCount = 1000000000;
  long s = scanner.nextInteger("the number of C angles s", 1, kMaxCount);
  long t = scanner.nextInteger("the number of gamma angles t", 1, kMaxCount);
  if (static_cast<double>(s) * static_cast<double>(t) + static_cast<double>(s + t) >
      static_cast<double>(maxNumbersIn(text))) {
    throw errorAtLine(source, scanner.line(),
                      "s x t = " + std::to_string(s) + " x " + std::to_string(t) +
                          " intensities cannot fit in a file of " + std::to_string(text.size()) + " bytes");
  }

  PhotometricFile file;
  file.format = PhotometricFormat::CGamma;
  file.version = "cgamma";
  file.source = source;
  CGammaMatrix& m = file.matrix;
  m.cAngles.resize(static_cast<std::size_t>(s));
  m.gammaAngles.resize(static_cast<std::size_t>(t));
  for (long i = 0; i < s; ++i) {
    double c = scanner.nextDouble("C angle " + std::to_string(i + 1));
    if (c < 0.0 || c >= 360.0) throw errorAtLine(source, scanner.line(), "C angle " + shown(c) + " is outside [0, 360)");
    if (i > 0 && c <= m.cAngles[i - 1])
      throw errorAtLine(source, scanner.line(), "C angles must ascend strictly: " + shown(c) + " after " +
                                                    shown(m.cAngles[i - 1]));
    m.cAngles[i] = c;
  }
  for (long j = 0; j < t; ++j) {
    double g = scanner.nextDouble("gamma angle " + std::to_string(j + 1));
    if (g < 0.0 || g > 180.0) throw errorAtLine(source, scanner.line(), "gamma angle " + shown(g) + " is outside [0, 180]");
    if (j > 0 && g <= m.gammaAngles[j - 1])
      throw errorAtLine(source, scanner.line(), "gamma angles must ascend strictly: " + shown(g) +
                                                    " after " + shown(m.gammaAngles[j - 1]));
    m.gammaAngles[j] = g;
  }
  m.values.resize(static_cast<std::size_t>(s * t));
  for (long i = 0; i < s; ++i) {
    for (long j = 0; j < t; ++j) {
      double v = scanner.nextDouble("the intensity at C " + shown(m.cAngles[i]) + ", gamma " +
                                    shown(m.gammaAngles[j]));
      if (v < 0.0) throw errorAtLine(source, scanner.line(), "negative intensity " + shown(v));
      // (As the IES and EULUMDAT readers: 1.7e308 cd read, and a target of it gave Error_2 inf.)
      if (v > kMaxIntensity) {
        char message[120];
        std::snprintf(message, sizeof message, "the intensity %.6g at C %g, gamma %g is above 1e12 (no luminaire comes near)", v,
                      m.cAngles[i], m.gammaAngles[j]);
        throw errorAtLine(source, scanner.line(), message);
      }
      m.at(i, j) = v;
    }
  }
  if (!scanner.atEnd()) {
    std::string_view extra = scanner.next("");
    throw errorAtLine(source, scanner.line(),
                      "unexpected " + quoteForMessage(extra) + " after the " + std::to_string(s * t) + " intensities");
  }
  // A comment line "# hemisphere: ..." (formatCGamma writes it) bounds the end cells at 90°.
  for (std::size_t at = 0; (at = text.find("# hemisphere:", at)) != std::string_view::npos; ++at) {
    if (at == 0 || text[at - 1] == '\n' || text[at - 1] == '\r') {
      m.horizonBounded = true;
      break;
    }
  }
  file.symmetry = CSymmetry::None;
  file.storedCCount = m.cCount();
  file.storedGammaCount = m.gammaCount();
  file.storedCFirst = m.cAngles.front();
  file.storedCLast = m.cAngles.back();
  file.storedGammaFirst = m.gammaAngles.front();
  file.storedGammaLast = m.gammaAngles.back();
  return file;
}

std::string formatCGamma(const CGammaMatrix& m, std::string_view comment) {
  std::ostringstream out;
  out << "# C-gamma intensity matrix (reflector .cgamma): s t, C angles, gamma angles, then s x t\n"
      << "# intensities in " << (m.unit == IntensityUnit::Candela ? "cd" : "cd/klm")
      << ", C-major (all gamma values of the first C, then the next C).\n";
  if (m.horizonBounded && (m.gammaAngles.front() == 90.0 || m.gammaAngles.back() == 90.0)) {
    out << "# hemisphere: the gamma cells end at 90 degrees (one hemisphere, as the IES or EULUMDAT source)\n";
  }
  if (!comment.empty()) {
    std::istringstream lines{std::string(comment)};
    for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  }
  char buffer[32];
  auto number = [&](double v) {
    std::snprintf(buffer, sizeof buffer, "%.9g", v);
    return std::string(buffer);
  };
  out << m.cCount() << " " << m.gammaCount() << "\n";
  auto writeList = [&](const std::vector<double>& list) {
    for (std::size_t k = 0; k < list.size(); ++k) out << number(list[k]) << ((k + 1) % 10 == 0 || k + 1 == list.size() ? "\n" : " ");
  };
  writeList(m.cAngles);
  writeList(m.gammaAngles);
  for (std::size_t i = 0; i < m.cCount(); ++i) {
    for (std::size_t j = 0; j < m.gammaCount(); ++j)
      out << number(m.at(i, j)) << ((j + 1) % 10 == 0 || j + 1 == m.gammaCount() ? "\n" : " ");
  }
  return out.str();
}

bool looksLikeCGamma(std::string_view text) {
  if (looksBinary(text)) return false;
  text = skipByteOrderMark(text);
  TextScanner scanner(text.substr(0, 4096), "", 1, {.commaIsSpace = false, .commentChar = '#'});
  for (int k = 0; k < 2; ++k) {
    if (scanner.atEnd()) return false;
    std::optional<double> v = parseFiniteDouble(scanner.next(""));
    if (!v || *v < 1 || *v != static_cast<double>(static_cast<long>(*v))) return false;
  }
  return true;
}

}  // namespace reflector
