#include "photometry/photometric_file.h"

#include <doctest/doctest.h>

#include <set>
#include <string>

using namespace reflector;

TEST_CASE("each photometric format has its own name, the one info and convert print") {
  CHECK(formatName(PhotometricFormat::CGamma) == "cgamma");
  CHECK(formatName(PhotometricFormat::Ies) == "ies");
  CHECK(formatName(PhotometricFormat::Eulumdat) == "eulumdat");
  const std::set<std::string> names{std::string(formatName(PhotometricFormat::CGamma)),
                                    std::string(formatName(PhotometricFormat::Ies)),
                                    std::string(formatName(PhotometricFormat::Eulumdat))};
  CHECK(names.size() == 3);
  // A value outside the enumeration (a corrupted byte) is named, not undefined behaviour.
  CHECK(formatName(static_cast<PhotometricFormat>(7)) == "?");
}
