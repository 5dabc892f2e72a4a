#pragma once
// Reading input files with a size limit, and writing output files atomically: the content
// goes to a temporary file beside the target, which is then renamed over it, so a failure
// never leaves a half-written file or spoils an existing one.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.h"

namespace reflector {

// Largest input file accepted (bytes). Photometric files are a few hundred kB at most.
inline constexpr std::size_t kMaxInputFileBytes = 64u << 20;

// Reads the whole file; throws InputError naming the path when it is missing, unreadable,
// neither a regular file nor a pipe (a directory, a socket, a device: refused before any read),
// a pipe that gave nothing (a FIFO with no writer: opened without blocking), or larger than
// maxBytes. A pipe with a writer (`<(command)`, a piped /dev/stdin) is read to its end.
std::string readFile(const std::filesystem::path& path, std::size_t maxBytes = kMaxInputFileBytes);

// Throws InputError naming the path when a file could not be written there: its directory is
// missing or no directory, the path itself is a directory or some other non-file, or a file
// cannot be made beside it (no write permission, a read-only file system, /proc: tried by
// making one and removing it). Commands call it on their outputs before the work (a trace of
// minutes); writeFileAtomic checks the same but the last, which its own write finds.
void checkWritable(const std::filesystem::path& path);

// Where a write to path lands: path, or the file its symbolic link (chain) names, so a link an
// output replaced stays a link (and its file gets the content). A dangling link's target too.
std::filesystem::path writeTarget(const std::filesystem::path& path);

// Writes content to path atomically. Throws InputError naming the path when the directory
// does not exist or cannot be written; the target is then untouched.
void writeFileAtomic(const std::filesystem::path& path, std::string_view content);
// Removes the temporary files writeFileAtomic(path, …) calls of processes that no longer run left
// beside path (regular files named PATH.tmpPID-N, N digits: a kill between the write and the
// rename); the file itself stays, and so does anything else.
void removeStaleTemporaries(const std::filesystem::path& path);

// An output directory made for one command: the constructor creates it with its missing
// ancestors (throws InputError naming `what` and `key`, e.g. "experiment" and "--out", when it
// cannot); the destructor removes again, deepest first, those it created that are still empty,
// so a command that fails before writing anything leaves no trace behind.
class OutputDirectory {
 public:
  OutputDirectory(const std::filesystem::path& path, const std::string& what, const std::string& key);
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::vector<std::filesystem::path> created_;  // outermost first
};

// An exclusive lock on a directory for as long as the object lives (flock on the directory: two
// designs into one --out mixed their checkpoints and left one's results). Throws InputError
// naming the directory and key when another process holds it.
class DirectoryLock {
 public:
  DirectoryLock(const std::filesystem::path& directory, const std::string& command, const std::string& key);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// Outputs that appear together or not at all. Each is written (writeFileAtomic or any writer
// built on it) at stagedPath(name), in a staging directory made inside directory; commit()
// then moves them in, one rename each, in the order they were named. Destroyed uncommitted (a
// write failed: a full disk), it removes the staging directory with whatever it holds, and
// directory's files are as they were. A process killed between can leave the staging
// directory (".reflector-staging-PID-…") behind, never a half-written output; the next
// StagedOutputs made in that directory removes it once no process PID runs (on this machine).
class StagedOutputs {
 public:
  // Throws InputError naming directory when the staging directory cannot be made there.
  explicit StagedOutputs(const std::filesystem::path& directory);
  ~StagedOutputs();
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;
  // Where to write the output called name (a plain file name) before commit().
  std::filesystem::path stagedPath(const std::string& name);
  // Moves every named output that was written into directory (one that is a symbolic link
  // there: into the file it names, so the link stays); throws InputError naming the
  // one that could not be moved (those before it are in place). Named outputs not written
  // are skipped.
  void commit();
  // message with the staging directory's path replaced by directory's (a failed write's
  // message then names the output, not a path that is gone).
  std::string unstaged(const std::string& message) const;
  // Runs writeOutputs (writes at stagedPath names, perhaps commit()); an InputError it throws
  // is thrown again with its message unstaged.
  template <class Write>
  void write(Write&& writeOutputs) const {
    try {
      writeOutputs();
    } catch (const InputError& e) {
      throw InputError(unstaged(e.what()));
    }
  }

 private:
  std::filesystem::path directory_, staging_;
  std::vector<std::string> names_;
  bool committed_ = false;
};

// Lower-cased extension including the dot (".ies"), or "" when there is none.
std::string lowerExtension(const std::filesystem::path& path);

}  // namespace reflector
