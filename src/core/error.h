#pragma once
// Errors and exit codes shared by every module.
//
// A user can cause an InputError (a bad file, a bad key, a bad option): the command line
// prints its message once and exits with ExitCode::BadInput. Anything else that escapes is
// a bug and exits with ExitCode::Internal.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace reflector {

enum class ExitCode : int { Success = 0, Internal = 1, BadInput = 2 };

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

// A stop the user asked for (Ctrl-C, SIGTERM) that came before there was anything to write: the
// command line prints its message once and exits as an interrupted program (128 + the signal).
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& message) : std::runtime_error(message) {}
};

// "FILE:LINE: what" — the form compilers use, so editors can jump to it.
[[nodiscard]] InputError errorAtLine(std::string_view source, int line, std::string_view what);
// "FILE: key 'KEY': what" — for JSON problem files and options.
[[nodiscard]] InputError errorAtKey(std::string_view source, std::string_view key, std::string_view what);
// "FILE: what" — when there is no line or key to name.
[[nodiscard]] InputError errorInFile(std::string_view source, std::string_view what);

// Shows a string from an untrusted file safely inside a message: printable ASCII is kept,
// anything else is escaped as \xNN, and the result is cut at maxLength characters.
std::string quoteForMessage(std::string_view text, std::size_t maxLength = 40);

}  // namespace reflector
