#pragma once
// CSV output (RFC 4180): the tables and progress logs the tool writes, read by spreadsheets and
// scripts.

#include <string>
#include <string_view>
#include <vector>

namespace reflector {

// One field: as it is, or in double quotes with its quotes doubled when it holds a comma, a
// quote or a line break.
std::string csvField(std::string_view text);

// One record: the fields joined by commas, ended by "\n".
std::string csvLine(const std::vector<std::string>& fields);

}  // namespace reflector
