#include "core/file_io.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <random>

#include "core/error.h"

namespace reflector {

namespace {
// What a path that is no regular file is, for the refusal ("a named pipe (FIFO)").
std::string kindOfNonFile(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory, not a file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  if (S_ISCHR(mode)) return "is a character device, not a regular file";
  if (S_ISBLK(mode)) return "is a block device, not a regular file";
  return "is not a regular file";
}
}  // namespace

std::string readFile(const std::filesystem::path& path, std::size_t maxBytes) {
  // Regular files and pipes only, checked before the path is opened (a socket cannot be opened,
  // a device may never end); a pipe is opened without blocking (a FIFO with no writer blocked
  // open() for good), then read as any file: a pipe with a writer (`<(command)`, a piped
  // /dev/stdin) is read to its end, one without has nothing to read. What was opened is
  // checked again (the path may have been replaced between).
  auto readable = [](mode_t mode) { return S_ISREG(mode) || S_ISFIFO(mode); };
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw errorInFile(path.string(), "no such file");
    throw errorInFile(path.string(), std::string("cannot open: ") + std::strerror(errno));
  }
  if (!readable(status.st_mode)) throw errorInFile(path.string(), kindOfNonFile(status.st_mode));
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw errorInFile(path.string(), std::string("cannot open: ") + std::strerror(errno));
  if (::fstat(fd, &status) != 0) {
    const int saved = errno;
    ::close(fd);
    throw errorInFile(path.string(), std::string("cannot open: ") + std::strerror(saved));
  }
  if (!readable(status.st_mode)) {
    ::close(fd);
    throw errorInFile(path.string(), kindOfNonFile(status.st_mode));
  }
  const bool pipe = S_ISFIFO(status.st_mode);
  if (pipe) {
    // Blocking reads from here: a writer's data as it comes; with no writer, end of file at once.
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK) < 0) {
      const int saved = errno;
      ::close(fd);
      throw errorInFile(path.string(), std::string("cannot read: ") + std::strerror(saved));
    }
  }
  std::string content;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t got = ::read(fd, buffer, sizeof buffer);
    if (got < 0) {
      if (errno == EINTR) continue;
      const int saved = errno;
      ::close(fd);
      throw errorInFile(path.string(), std::string("read error: ") + std::strerror(saved));
    }
    if (got == 0) break;
    content.append(buffer, static_cast<std::size_t>(got));
    if (content.size() > maxBytes) {
      ::close(fd);
      throw errorInFile(path.string(), "larger than the " + std::to_string(maxBytes >> 20) + " MiB limit");
    }
  }
  ::close(fd);
  if (pipe && content.empty()) {
    throw errorInFile(path.string(), "is a pipe that gave nothing to read (no writer, or one that wrote nothing)");
  }
  return content;
}

std::filesystem::path writeTarget(const std::filesystem::path& path) {
  std::filesystem::path target = path;
  std::error_code error;
  for (int hops = 0; hops < 40 && std::filesystem::is_symlink(target, error); ++hops) {
    const std::filesystem::path link = std::filesystem::read_symlink(target, error);
    if (error) break;
    target = link.is_absolute() ? link : target.parent_path() / link;
  }
  return target;
}

namespace {

// The permission bits of an existing file at path (nullopt when there is none), and a refusal
// when this process may not write it: a read-only file in a writable directory was replaced
// (as mv would; cp refuses), and a mode-600 one became 644.
std::optional<mode_t> existingMode(const std::filesystem::path& path) {
  struct stat status {};
  if (::stat(path.c_str(), &status) != 0 || !S_ISREG(status.st_mode)) return std::nullopt;
  if (::access(path.c_str(), W_OK) != 0) {
    throw errorInFile(path.string(), std::string("cannot write: the existing file is read-only (") + std::strerror(errno) + ")");
  }
  return status.st_mode & 07777;
}

// What can be told without writing: the directory exists, nothing but a file is in the way.
void checkPlace(const std::filesystem::path& path) {
  std::filesystem::path directory = path.parent_path();
  if (directory.empty()) directory = ".";
  std::error_code ec;
  const std::filesystem::file_status directoryStatus = std::filesystem::status(directory, ec);
  if (!std::filesystem::exists(directoryStatus)) {
    throw errorInFile(path.string(), "cannot write: directory " + directory.string() + " does not exist");
  }
  if (!std::filesystem::is_directory(directoryStatus)) {
    throw errorInFile(path.string(), "cannot write: " + directory.string() + " is not a directory");
  }
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status)) throw errorInFile(path.string(), "cannot write: is a directory");
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    throw errorInFile(path.string(), "cannot write: is not a regular file");
  }
}
}  // namespace

void checkWritable(const std::filesystem::path& given) {
  const std::filesystem::path path = writeTarget(given);
  checkPlace(path);
  (void)existingMode(path);
  // Then a file made and removed where the write will make its temporary one: a directory
  // without write permission, a read-only file system or one that makes no files (/proc).
  std::random_device entropy;
  const std::string probe = path.string() + ".probe" + std::to_string(::getpid()) + "-" + std::to_string(entropy());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw errorInFile(path.string(), std::string("cannot write: ") + std::strerror(errno));
  ::close(fd);
  ::unlink(probe.c_str());
}

void writeFileAtomic(const std::filesystem::path& given, std::string_view content) {
  const std::filesystem::path path = writeTarget(given);
  checkPlace(path);
  const std::optional<mode_t> mode = existingMode(path);

  // Write everything to a temporary file in the same directory, flush it to disk, then rename.
  std::random_device entropy;
  std::string temporary = path.string() + ".tmp" + std::to_string(::getpid()) + "-" + std::to_string(entropy());
  int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw errorInFile(path.string(), std::string("cannot write: ") + std::strerror(errno));
  const char* data = content.data();
  std::size_t remaining = content.size();
  while (remaining > 0) {
    ssize_t written = ::write(fd, data, remaining);
    if (written < 0) {
      if (errno == EINTR) continue;
      int saved = errno;
      ::close(fd);
      ::unlink(temporary.c_str());
      throw errorInFile(path.string(), std::string("cannot write: ") + std::strerror(saved));
    }
    data += written;
    remaining -= static_cast<std::size_t>(written);
  }
  if (mode) (void)::fchmod(fd, *mode);  // (the file replaced keeps its permissions)
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    int saved = errno;
    ::unlink(temporary.c_str());
    throw errorInFile(path.string(), std::string("cannot write: ") + std::strerror(saved));
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    int saved = errno;
    ::unlink(temporary.c_str());
    throw errorInFile(path.string(), std::string("cannot write: ") + std::strerror(saved));
  }
}

OutputDirectory::OutputDirectory(const std::filesystem::path& path, const std::string& what, const std::string& key)
    : path_(path) {
  // The ancestors that do not exist yet, outermost first.
  std::error_code error;
  std::filesystem::path normal = path.lexically_normal();  // "a/b/" and "a/./b" name "a/b"
  if (!normal.has_filename() && normal.has_parent_path()) normal = normal.parent_path();
  for (std::filesystem::path missing = normal; !missing.empty() && !std::filesystem::exists(missing, error);
       missing = missing.parent_path()) {
    created_.insert(created_.begin(), missing);
    if (missing == missing.parent_path()) break;
  }
  // A file where the directory or one of its ancestors should be: named as such (the system's
  // "Not a directory" did not say which).
  for (std::filesystem::path at = normal; !at.empty(); at = at.parent_path()) {
    if (std::filesystem::exists(at, error)) {
      if (!std::filesystem::is_directory(at, error)) {
        throw errorAtKey(what, key, "cannot create directory '" + path.string() + "': '" + at.string() +
                                        "' is a file, not a directory");
      }
      break;
    }
    if (at == at.parent_path()) break;
  }
  // A symbolic link to nowhere where the directory should be: said (the system's "File exists"
  // did not say why; helper-83).
  for (std::filesystem::path at = normal; !at.empty(); at = at.parent_path()) {
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(at, error)) && !std::filesystem::exists(at, error)) {
      throw errorAtKey(what, key, "cannot create directory '" + path.string() + "': '" + at.string() +
                                      "' is a symbolic link to '" + std::filesystem::read_symlink(at, error).string() +
                                      "', which does not exist");
    }
    if (std::filesystem::exists(at, error) || at == at.parent_path()) break;
  }
  std::filesystem::create_directories(path, error);
  if (error || !std::filesystem::is_directory(path)) {
    throw errorAtKey(what, key, "cannot create directory '" + path.string() + "'" +
                                    (error ? ": " + error.message() : std::string(": a file is in the way")));
  }
}

OutputDirectory::~OutputDirectory() {
  std::error_code error;
  for (auto it = created_.rbegin(); it != created_.rend(); ++it) {
    if (!std::filesystem::exists(*it, error)) continue;
    if (!std::filesystem::is_empty(*it, error) || error) break;
    std::filesystem::remove(*it, error);
    if (error) break;
  }
}

DirectoryLock::DirectoryLock(const std::filesystem::path& directory, const std::string& command, const std::string& key) {
  fd_ = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd_ < 0) throw errorAtKey(command, key, "'" + directory.string() + "' cannot be opened: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int why = errno;
    ::close(fd_);
    fd_ = -1;
    if (why == EWOULDBLOCK) {
      throw errorAtKey(command, key, "'" + directory.string() + "' is being written by another reflector run: give each run its own directory");
    }
    throw errorAtKey(command, key, "'" + directory.string() + "' cannot be locked: " + std::strerror(why));
  }
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // (closing releases the lock)
}

namespace {
bool allDigits(const std::string& text, std::size_t most) {
  return !text.empty() && text.size() <= most && text.find_first_not_of("0123456789") == std::string::npos;
}

// Removes the entries of directory named prefix + PID + "-" + digits (as this file's writers
// name them) whose process PID no longer runs (on this machine): what a killed writer left
// behind. directories: whether they are directories (removed with what they hold) or regular
// files; an entry of the other kind is left alone.
void removeLeftByGoneProcesses(const std::filesystem::path& directory, const std::string& prefix, bool directories) {
  std::error_code error;
  for (std::filesystem::directory_iterator it(directory, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::size_t dash = name.find('-', prefix.size());
    if (dash == std::string::npos || !allDigits(name.substr(prefix.size(), dash - prefix.size()), 9) ||
        !allDigits(name.substr(dash + 1), 20)) {
      continue;
    }
    // (Not through a link: a link so named is not what a writer left.)
    std::error_code kind;
    const std::filesystem::file_type type = it->symlink_status(kind).type();
    if (kind || type != (directories ? std::filesystem::file_type::directory : std::filesystem::file_type::regular)) continue;
    const pid_t pid = static_cast<pid_t>(std::stol(name.substr(prefix.size(), dash - prefix.size())));
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) {
      std::error_code ignored;
      if (directories) {
        std::filesystem::remove_all(it->path(), ignored);
      } else {
        std::filesystem::remove(it->path(), ignored);
      }
    }
  }
}
}  // namespace

void removeStaleTemporaries(const std::filesystem::path& path) {
  removeLeftByGoneProcesses(path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path(),
                            path.filename().string() + ".tmp", false);
}

StagedOutputs::StagedOutputs(const std::filesystem::path& directory) : directory_(directory) {
  // Staging directories a killed run left behind (its process is gone) are removed first.
  removeLeftByGoneProcesses(directory, ".reflector-staging-", true);
  std::error_code error;
  std::random_device entropy;
  staging_ = directory / (".reflector-staging-" + std::to_string(::getpid()) + "-" + std::to_string(entropy()));
  error.clear();
  if (!std::filesystem::create_directory(staging_, error) || error) {
    throw errorInFile(directory.string(), "cannot write: cannot make a staging directory there (" + error.message() + ")");
  }
}

StagedOutputs::~StagedOutputs() {
  std::error_code error;
  std::filesystem::remove_all(staging_, error);
}

std::filesystem::path StagedOutputs::stagedPath(const std::string& name) {
  if (std::find(names_.begin(), names_.end(), name) == names_.end()) names_.push_back(name);
  return staging_ / name;
}

std::string StagedOutputs::unstaged(const std::string& message) const {
  std::string text = message;
  const std::string from = staging_.string(), to = directory_.string();
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

void StagedOutputs::commit() {
  if (committed_) return;
  committed_ = true;
  std::error_code error;
  for (const std::string& name : names_) {
    const std::filesystem::path from = staging_ / name;
    if (!std::filesystem::is_regular_file(from, error)) continue;
    // An output that is a symbolic link stays one: its file gets the content (as writeFileAtomic).
    const std::filesystem::path to = writeTarget(directory_ / name);
    struct stat existing {};
    if (::stat(to.c_str(), &existing) == 0 && S_ISREG(existing.st_mode)) (void)::chmod(from.c_str(), existing.st_mode & 07777);
    if (std::rename(from.c_str(), to.c_str()) != 0) {
      if (errno != EXDEV) throw errorInFile(to.string(), std::string("cannot write: ") + std::strerror(errno));
      // The link leads to another file system: copied beside its file, then renamed there.
      const std::filesystem::path beside =
          to.parent_path() / ("." + to.filename().string() + ".reflector-" + std::to_string(::getpid()));
      std::filesystem::copy_file(from, beside, std::filesystem::copy_options::overwrite_existing, error);
      if (!error) {
        // On disk before the rename, as writeFileAtomic's temporary file.
        const int fd = ::open(beside.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd >= 0) {
          (void)::fsync(fd);
          ::close(fd);
        }
      }
      if (error || std::rename(beside.c_str(), to.c_str()) != 0) {
        const std::string why = error ? error.message() : std::strerror(errno);
        std::filesystem::remove(beside, error);
        throw errorInFile(to.string(), "cannot write: " + why);
      }
    }
  }
  std::filesystem::remove_all(staging_, error);
}

std::string lowerExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  // A name that is only a dot and an extension (".obj"), which std::filesystem takes for a stem:
  // its extension as typed ("must end in .obj, got '.obj'" said otherwise).
  const std::string name = path.filename().string();
  if (extension.empty() && name.size() > 1 && name[0] == '.' && name.find('.', 1) == std::string::npos) extension = name;
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  return extension;
}

}  // namespace reflector
