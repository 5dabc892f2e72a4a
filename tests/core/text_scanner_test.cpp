#include "core/text_scanner.h"

#include <doctest/doctest.h>

#include <string>

#include "core/error.h"

using namespace reflector;

TEST_CASE("parseFiniteDouble accepts decimal numbers and nothing else") {
  CHECK(parseFiniteDouble("12.5").value() == 12.5);
  CHECK(parseFiniteDouble("+3").value() == 3.0);
  CHECK(parseFiniteDouble("-0.25e2").value() == -25.0);
  CHECK(parseFiniteDouble(".5").value() == 0.5);
  for (const char* bad : {"", "+", "-", "nan", "NaN", "inf", "-inf", "infinity", "1e999", "12a", "0x10", "1,5", " 1"}) {
    INFO(bad);
    CHECK_FALSE(parseFiniteDouble(bad).has_value());
  }
}

TEST_CASE("splitLines accepts LF, CRLF and CR endings") {
  auto lines = splitLines("a\r\nb\nc\rd");
  REQUIRE(lines.size() == 4);
  CHECK(lines[0] == "a");
  CHECK(lines[1] == "b");
  CHECK(lines[2] == "c");
  CHECK(lines[3] == "d");
  CHECK(splitLines("x\n").size() == 1);
  CHECK(splitLines("").empty());
}

TEST_CASE("looksBinary spots NUL bytes and control-character soup") {
  CHECK_FALSE(looksBinary("IESNA:LM-63-2002\r\n[TEST] x\tTAB\r\n"));
  CHECK(looksBinary(std::string("abc\0def", 7)));
  CHECK(looksBinary(std::string(100, '\x01')));
}

TEST_CASE("TextScanner tracks lines, commas and comments") {
  TextScanner scanner("# header\n1 2,3\n\n  4.5 # trailing\r\nx", "f.txt", 1, {.commaIsSpace = true, .commentChar = '#'});
  CHECK(scanner.nextInteger("a", 0, 10) == 1);
  CHECK(scanner.line() == 2);
  CHECK(scanner.nextInteger("b", 0, 10) == 2);
  CHECK(scanner.nextDouble("c") == 3.0);
  CHECK(scanner.nextDouble("d") == 4.5);
  CHECK(scanner.line() == 4);
  CHECK_THROWS_WITH(scanner.nextDouble("the value"), "f.txt:5: expected the value (a finite number), found 'x'");
  CHECK(scanner.atEnd());
  CHECK_THROWS_WITH(scanner.next("more"), "f.txt:5: expected more, found end of file");
}

TEST_CASE("TextScanner integer ranges are enforced before anything is allocated") {
  TextScanner scanner("1000000000 2.5 -1", "n.txt");
  CHECK_THROWS_WITH(scanner.nextInteger("the count", 1, 1000), doctest::Contains("outside [1, 1000]"));
  CHECK_THROWS_WITH(scanner.nextInteger("the count", 1, 1000), doctest::Contains("(an integer)"));
  CHECK_THROWS_AS(scanner.nextInteger("the count", 0, 10), InputError);
}

TEST_CASE("looksBinary needs more than 8 control characters and more than 1 % of the text") {
  // The documented threshold: 2 % is binary; 0.75 %, or only 8 of them, is not; 0x1a (DOS EOF) is text.
  std::string text(1000, 'a');
  for (int k = 0; k < 20; ++k) text[static_cast<std::size_t>(50 * k)] = '\x01';
  CHECK(looksBinary(text));
  std::string sparse(2000, 'a');
  for (int k = 0; k < 15; ++k) sparse[static_cast<std::size_t>(100 * k)] = '\x02';
  CHECK_FALSE(looksBinary(sparse));
  std::string few(50, 'a');
  for (int k = 0; k < 8; ++k) few[static_cast<std::size_t>(k)] = '\x03';
  CHECK_FALSE(looksBinary(few));
  CHECK_FALSE(looksBinary(std::string(100, '\x1a')));
}

TEST_CASE("TextScanner counts a lone CR as a line end") {
  // "1\r2\r\r3": the values are on lines 1, 2 and 4, counted by hand.
  TextScanner scanner("1\r2\r\r3", "cr.txt");
  CHECK(scanner.nextInteger("a", 0, 9) == 1);
  CHECK(scanner.line() == 1);
  CHECK(scanner.nextInteger("b", 0, 9) == 2);
  CHECK(scanner.line() == 2);
  CHECK(scanner.nextInteger("c", 0, 9) == 3);
  CHECK(scanner.line() == 4);
}

TEST_CASE("parseHeaderNumbers reads name=number words in any order and names what is wrong") {
  const std::vector<std::string_view> names{"nx", "ny", "xmin"};
  CHECK(parseHeaderNumbers(" ny=8\txmin=-100  nx=4 ", names, "h.csv") == std::vector<double>{4.0, 8.0, -100.0});
  auto message = [&](std::string_view words) {
    try {
      parseHeaderNumbers(words, names, "h.csv", 3);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("(accepted)");
  };
  CHECK(message("nx=4 ny=8") == "h.csv:3: header misses xmin=");
  CHECK(message("nx=4 ny=8 xmin=1e999") == "h.csv:3: header field xmin is not a number");
  CHECK(message("nx=4 ny=8 xmin=0 zmax=3") == "h.csv:3: unknown header field 'zmax=3'");
  CHECK(message("nx=4 ny=8 xmin") == "h.csv:3: unknown header field 'xmin'");
  CHECK(message("nx=4 ny=8 xmin=0 nx=5") == "h.csv:3: header field nx is given twice");
}

TEST_CASE("skipByteOrderMark drops a leading UTF-8 byte-order mark and nothing else") {
  CHECK(skipByteOrderMark("\xEF\xBB\xBF# x") == "# x");
  CHECK(skipByteOrderMark("# x") == "# x");
  CHECK(skipByteOrderMark("\xEF\xBB") == "\xEF\xBB");
  CHECK(skipByteOrderMark("a\xEF\xBB\xBF") == "a\xEF\xBB\xBF");
}

TEST_CASE("formatShortest gives the fewest digits that read back as the value") {
  CHECK(formatShortest(10.1) == "10.1");
  CHECK(formatShortest(89.0000001) == "89.0000001");
  CHECK(formatShortest(1e300) == "1e+300");
  CHECK(formatShortest(0.1 + 0.2) == "0.30000000000000004");
  CHECK(std::stod(formatShortest(2.0 / 3.0)) == 2.0 / 3.0);
}
