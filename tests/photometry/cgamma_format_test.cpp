#include "photometry/cgamma_format.h"

#include <doctest/doctest.h>

#include "core/error.h"
#include "core/file_io.h"
#include "test_support.h"

using namespace reflector;

TEST_CASE("the paper's format: counts, angles, then C-major values") {
  PhotometricFile file = parseCGamma("# comment\n2 3\n0 180\n0 45 90 # gamma\n1 2 3\n4 5 6\n", "t.cgamma");
  const CGammaMatrix& m = file.matrix;
  REQUIRE(m.cCount() == 2);
  REQUIRE(m.gammaCount() == 3);
  CHECK(m.at(0, 2) == 3);
  CHECK(m.at(1, 0) == 4);
  CHECK(file.version == "cgamma");
}

TEST_CASE("a UTF-8 byte order mark before the counts is skipped, as the other readers skip it") {
  const std::string body = "2 3\n0 180\n0 45 90\n1 2 3\n4 5 6\n";
  PhotometricFile file = parseCGamma("\xEF\xBB\xBF" + body, "bom.cgamma");
  CHECK(file.matrix.values == parseCGamma(body, "plain.cgamma").matrix.values);
  CHECK(looksLikeCGamma("\xEF\xBB\xBF" + body));
  // Line numbers count from the mark's line.
  CHECK_THROWS_WITH(parseCGamma("\xEF\xBB\xBF" "2 3\n0 180\n0 45 x\n1 2 3\n4 5 6\n", "bom.cgamma"), doctest::Contains("bom.cgamma:3:"));
}

TEST_CASE(".cgamma round trip keeps every value") {
  PhotometricFile file = parseCGamma(readFile(test::sourceDir() / "assets/samples/downlight.cgamma"), "downlight");
  PhotometricFile again = parseCGamma(formatCGamma(file.matrix, "round trip\nsecond line"), "again");
  REQUIRE(again.matrix.sameGrid(file.matrix));
  for (std::size_t k = 0; k < file.matrix.values.size(); ++k)
    CHECK(again.matrix.values[k] == doctest::Approx(file.matrix.values[k]).epsilon(1e-8));
}

TEST_CASE("malformed .cgamma files are refused with the line") {
  struct Bad {
    const char* text;
    const char* message;
  };
  for (const Bad& bad : std::initializer_list<Bad>{
           {"", "empty file"},
           {"-2 3", "t.cgamma:1: the number of C angles s '-2' is outside"},
           {"0 3", "outside [1,"},
           {"1000000000 1000000000\n0", "cannot fit"},
           {"2 2\n0 0\n0 90\n1 2 3 4", "t.cgamma:2: C angles must ascend strictly: 0 after 0"},
           {"1 2\n0\n90 0\n1 2", "t.cgamma:3: gamma angles must ascend strictly: 0 after 90"},
           {"1 2\n400\n0 90\n1 2", "t.cgamma:2: C angle 400"},
           {"1 2\n0\n0 190\n1 2", "gamma angle 190"},
           {"1 2\n0\n0 90\n1", "t.cgamma:4: expected the intensity at C 0"},
           {"1 2\n0\n0 90\n1 nan", "t.cgamma:4: expected the intensity"},
           {"1 2\n0\n0 90\n1 inf", "(a finite number), found 'inf'"},
           {"1 2\n0\n0 90\n1 -2", "negative intensity"},
           {"1 2\n0\n0 90\n1\n1.7e308", "t.cgamma:5: the intensity 1.7e+308 at C 0, gamma 90 is above 1e12"},
           {"1 2\n0\n0 90\n1 2\n3", "t.cgamma:5: unexpected '3'"},
           {"1 2\n0\nzero 90\n1 2", "found 'zero'"},
       }) {
    INFO(bad.text);
    CHECK_THROWS_WITH_AS(parseCGamma(bad.text, "t.cgamma"), doctest::Contains(bad.message), InputError);
  }
}

TEST_CASE("binary garbage is refused") {
  CHECK_THROWS_WITH(parseCGamma(std::string("\x7f" "ELF\x02\x01\x01\0\0\0", 10), "t.cgamma"),
                    doctest::Contains("binary data"));
  CHECK_THROWS_WITH(parseCGamma("2", "t.cgamma"),
                    "t.cgamma:1: expected the number of gamma angles t, found end of file");
}

TEST_CASE("looksLikeCGamma") {
  CHECK(looksLikeCGamma("# x\n24 37\n0 15"));
  CHECK_FALSE(looksLikeCGamma("IESNA:LM-63-2002"));
  CHECK_FALSE(looksLikeCGamma("ACME company\n1\n0\n"));
}

TEST_CASE("a hemisphere matrix keeps its horizon-bounded cells through .cgamma; other matrices write no such line") {
  CGammaMatrix m = makeGridMatrix(4, 4, 0.0, 90.0, 100.0);
  const std::string plain = formatCGamma(m);
  CHECK(plain.find("# hemisphere:") == std::string::npos);
  CHECK_FALSE(parseCGamma(plain, "plain.cgamma").matrix.horizonBounded);
  m.horizonBounded = true;
  const std::string text = formatCGamma(m);
  CHECK(text.find("\n# hemisphere:") != std::string::npos);
  const PhotometricFile read = parseCGamma(text, "hemisphere.cgamma");
  CHECK(read.matrix.horizonBounded);
  CHECK(luminousFlux(read.matrix) == doctest::Approx(2.0 * kPi * 100.0).epsilon(1e-9));
  CHECK(luminousFlux(parseCGamma(plain, "plain.cgamma").matrix) > 1.1 * 2.0 * kPi * 100.0);
  // Only at the start of a line: in another comment's text it is a word like any other.
  CHECK_FALSE(parseCGamma("# see # hemisphere: no\n" + plain, "x.cgamma").matrix.horizonBounded);
}
