#include "core/csv.h"

#include <doctest/doctest.h>

using namespace reflector;

TEST_CASE("csvField quotes what would split or end a field, and only that") {
  CHECK(csvField("scan next") == "scan next");
  CHECK(csvField("") == "");
  CHECK(csvField("1.5e-06") == "1.5e-06");
  CHECK(csvField("scan: vertices 13, 14 +5.0, +5.0 mm") == "\"scan: vertices 13, 14 +5.0, +5.0 mm\"");
  CHECK(csvField("a \"b\"") == "\"a \"\"b\"\"\"");
  CHECK(csvField("two\nlines") == "\"two\nlines\"");
  CHECK(csvField("cr\r") == "\"cr\r\"");
}

TEST_CASE("csvLine joins fields with commas and ends the record") {
  CHECK(csvLine({}) == "\n");
  CHECK(csvLine({"pass", "event"}) == "pass,event\n");
  CHECK(csvLine({"3", "scan: vertices 1, 2"}) == "3,\"scan: vertices 1, 2\"\n");
}
