#include "core/file_io.h"

#include <doctest/doctest.h>
#include <thread>
#include <fcntl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <fstream>
#include <future>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "test_support.h"

using namespace reflector;

TEST_CASE("readFile names missing files and directories") {
  auto dir = test::freshTempDir("file-io");
  CHECK_THROWS_WITH(readFile(dir / "missing.ies"), doctest::Contains("missing.ies: no such file"));
  CHECK_THROWS_WITH(readFile(dir), doctest::Contains("is a directory"));
  {
    std::ofstream(dir / "big.bin") << std::string(2000, 'x');
  }
  CHECK_THROWS_WITH(readFile(dir / "big.bin", 1000), doctest::Contains("limit"));
  CHECK(readFile(dir / "big.bin").size() == 2000);
  std::filesystem::remove_all(dir);
}

TEST_CASE("readFile reads a pipe to its end, refuses one nothing writes to at once, and refuses a socket and a device") {
  auto dir = test::freshTempDir("file-io");
  const std::filesystem::path fifo = dir / "lamp.ies";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Read on another thread: should it regress to blocking (a FIFO with no writer blocked open()
  // for good), the read is let go after 10 s by opening and closing a writer, and the test fails.
  auto readOnce = [&] {
    return std::async(std::launch::async, [&] {
      try {
        return "read: " + readFile(fifo);
      } catch (const InputError& e) {
        return std::string(e.what());
      }
    });
  };
  auto reading = readOnce();
  if (reading.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (writer >= 0) ::close(writer);
    FAIL_CHECK("readFile blocked on a FIFO with no writer");
  }
  CHECK(reading.get() == fifo.string() + ": is a pipe that gave nothing to read (no writer, or one that wrote nothing)");
  // With a writer (as `<(command)` gives one) the pipe is read to its end, in pieces as they come.
  // (A reader of the test's own holds the pipe open first, so the writer connects before readFile
  // opens and no write ever meets a pipe without readers.)
  const int keeper = ::open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  REQUIRE(keeper >= 0);
  const int writer = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(writer >= 0);
  REQUIRE(::fcntl(writer, F_SETFL, ::fcntl(writer, F_GETFL) & ~O_NONBLOCK) == 0);
  auto content = readOnce();
  const std::string first = "IESNA:LM-63-2002\n", second = std::string(100000, 'x');  // (more than a pipe holds)
  bool wrote = ::write(writer, first.data(), first.size()) == static_cast<ssize_t>(first.size());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (std::size_t at = 0; wrote && at < second.size();) {
    const ssize_t n = ::write(writer, second.data() + at, second.size() - at);
    wrote = n > 0;
    if (wrote) at += static_cast<std::size_t>(n);
  }
  ::close(writer);
  CHECK(wrote);
  if (content.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
    FAIL_CHECK("readFile did not end on a FIFO whose writer closed");
  } else {
    CHECK(content.get() == "read: " + first + second);
  }
  ::close(keeper);

  // A socket and a character device get one message each too.
  const std::filesystem::path socketPath = dir / "lamp.sock";
  const int sock = ::socket(AF_UNIX, SOCK_STREAM, 0);
  REQUIRE(sock >= 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, socketPath.c_str(), sizeof address.sun_path - 1);
  if (socketPath.string().size() < sizeof address.sun_path &&
      ::bind(sock, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0) {
    CHECK_THROWS_WITH_AS(readFile(socketPath), doctest::Contains("lamp.sock: is a socket, not a regular file"), InputError);
  }
  ::close(sock);
  CHECK_THROWS_WITH_AS(readFile("/dev/zero"), "/dev/zero: is a character device, not a regular file", InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("writeFileAtomic replaces the file whole and leaves nothing behind on failure") {
  auto dir = test::freshTempDir("file-io");
  auto target = dir / "out.txt";
  writeFileAtomic(target, "first");
  writeFileAtomic(target, "second version");
  CHECK(readFile(target) == "second version");
  // A missing directory is reported and the old file is untouched.
  CHECK_THROWS_WITH(writeFileAtomic(dir / "no-such-dir" / "x.txt", "data"), doctest::Contains("does not exist"));
  CHECK_THROWS_WITH(writeFileAtomic(dir, "data"), doctest::Contains("is a directory"));
  CHECK(readFile(target) == "second version");
  // No temporary files remain.
  int entries = 0;
  for (auto& entry : std::filesystem::directory_iterator(dir)) {
    (void)entry;
    ++entries;
  }
  CHECK(entries == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("removeStaleTemporaries removes what a killed writeFileAtomic left beside a file, and nothing else") {
  // (A kill between a checkpoint's write and its rename left checkpoint.json.tmpPID-N for good.)
  auto dir = test::freshTempDir("file-io-stale");
  const auto target = dir / "checkpoint.json";
  writeFileAtomic(target, "{}");
  const std::string gone = "checkpoint.json.tmp999999999-12345";  // (no process has that PID)
  const std::string running = "checkpoint.json.tmp" + std::to_string(::getpid()) + "-7";
  // Not writeFileAtomic's names (helper-80: "checkpoint.json.tmp9" and a directory
  // "checkpoint.json.tmp3999999-backup" were removed, the latter with what it held).
  const std::vector<std::string> others = {"other.json.tmp999999999-1", "checkpoint.json.tmpx-1", "checkpoint.json.tmp9",
                                           "checkpoint.json.tmp999999999-backup", "checkpoint.json.tmp999999999-"};
  for (const std::string& name : others) writeFileAtomic(dir / name, "mine");
  std::filesystem::create_directories(dir / "checkpoint.json.tmp999999999-2" / "sub");
  // (A link so named is no writer's leftover either: it went, its file with it in reach.)
  std::filesystem::create_symlink(dir / "other.json.tmp999999999-1", dir / "checkpoint.json.tmp999999999-3");
  for (const std::string& name : {gone, running}) writeFileAtomic(dir / name, "partial");
  removeStaleTemporaries(target);
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  std::vector<std::string> expected = others;
  expected.insert(expected.end(), {"checkpoint.json", running, "checkpoint.json.tmp999999999-2", "checkpoint.json.tmp999999999-3"});
  std::sort(expected.begin(), expected.end());
  CHECK(names == expected);
  CHECK(readFile(target) == "{}");
  std::filesystem::remove_all(dir);
}

TEST_CASE("checkWritable names what stands in an output's way, and lets a file or a new name be") {
  auto dir = test::freshTempDir("file-io");
  writeFileAtomic(dir / "afile", "x");
  CHECK_NOTHROW(checkWritable(dir / "new.ies"));
  CHECK_NOTHROW(checkWritable(dir / "afile"));  // an existing file is replaced
  CHECK_THROWS_WITH(checkWritable(dir / "missing" / "x.ies"),
                    doctest::Contains(("x.ies: cannot write: directory " + (dir / "missing").string() + " does not exist").c_str()));
  CHECK_THROWS_WITH(checkWritable(dir / "afile" / "x.ies"),
                    doctest::Contains(("x.ies: cannot write: " + (dir / "afile").string() + " is not a directory").c_str()));
  CHECK_THROWS_WITH(checkWritable(dir), doctest::Contains("cannot write: is a directory"));
  CHECK_THROWS_WITH(checkWritable("/dev/null"), doctest::Contains("/dev/null: cannot write: is not a regular file"));
  CHECK_THROWS_AS(checkWritable(dir / "afile" / "x.ies"), InputError);
  // The probe file it makes beside the output is gone again.
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++entries;
  CHECK(entries == 1);
  // A directory where no file can be made, even by root (a simulate into it used to trace to
  // its end first).
  CHECK_THROWS_WITH(checkWritable("/proc/x.ies"), doctest::Contains("/proc/x.ies: cannot write: "));
  std::filesystem::remove_all(dir);
}

TEST_CASE("StagedOutputs: outputs appear together on commit, and not at all when a write fails") {
  auto dir = test::freshTempDir("file-io");
  writeFileAtomic(dir / "b.txt", "old b");
  auto entries = [&dir] {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  };
  {
    StagedOutputs staged(dir);
    writeFileAtomic(staged.stagedPath("a.txt"), "new a");
    writeFileAtomic(staged.stagedPath("b.txt"), "new b");
    CHECK_FALSE(std::filesystem::exists(dir / "a.txt"));  // nothing in place before commit
    CHECK(readFile(dir / "b.txt") == "old b");
    staged.commit();
  }
  CHECK(readFile(dir / "a.txt") == "new a");
  CHECK(readFile(dir / "b.txt") == "new b");
  CHECK(entries() == std::vector<std::string>{"a.txt", "b.txt"});  // the staging directory is gone
  {
    // A failed write (here a name that cannot be a file) before commit: nothing changes.
    StagedOutputs staged(dir);
    writeFileAtomic(staged.stagedPath("a.txt"), "newer a");
    CHECK_THROWS_AS(writeFileAtomic(staged.stagedPath("sub") / "c.txt", "c"), InputError);
  }
  CHECK(readFile(dir / "a.txt") == "new a");
  CHECK(entries() == std::vector<std::string>{"a.txt", "b.txt"});
  CHECK_THROWS_AS(StagedOutputs(dir / "missing"), InputError);
  {
    // One left by a killed run (no such process) goes; one of a running process (this one) stays.
    std::filesystem::create_directories(dir / ".reflector-staging-999999999-1" / "x");
    const std::string mine = ".reflector-staging-" + std::to_string(::getpid()) + "-1";
    std::filesystem::create_directories(dir / mine);
    StagedOutputs staged(dir);
    CHECK_FALSE(std::filesystem::exists(dir / ".reflector-staging-999999999-1"));
    CHECK(std::filesystem::exists(dir / mine));
    std::filesystem::remove(dir / mine);
  }
  {
    // A failed write's message can name the output instead of the staging path.
    StagedOutputs staged(dir);
    const std::string staging = staged.stagedPath("r.obj").string();
    CHECK(staged.unstaged(staging + ": cannot write: File too large") == (dir / "r.obj").string() + ": cannot write: File too large");
    // write() does that for what a writer throws; other exceptions pass as they are.
    std::string message;
    try {
      staged.write([&] { throw InputError(staging + ": cannot write: File too large"); });
    } catch (const InputError& e) {
      message = e.what();
    }
    CHECK(message == (dir / "r.obj").string() + ": cannot write: File too large");
    CHECK_THROWS_WITH_AS(staged.write([&] { throw std::runtime_error(staging); }), staging.c_str(), std::runtime_error);
    int calls = 0;
    staged.write([&] { ++calls; });
    CHECK(calls == 1);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("lowerExtension") {
  CHECK(lowerExtension("a/b/Lamp.IES") == ".ies");
  CHECK(lowerExtension("noext") == "");
  // A name that is only a dot and an extension: that extension, as typed.
  CHECK(lowerExtension("out/.OBJ") == ".obj");
  CHECK(lowerExtension(".hidden.ies") == ".ies");
  CHECK(lowerExtension("dir/") == "");
}

TEST_CASE("OutputDirectory creates the missing directories and removes those still empty") {
  auto dir = test::freshTempDir("file-io");
  {
    // Nothing written: the three levels it made go again, the existing parent stays.
    OutputDirectory out(dir / "a" / "b" / "c/", "test", "--out");
    CHECK(std::filesystem::is_directory(dir / "a" / "b" / "c"));
  }
  CHECK(std::filesystem::exists(dir));
  CHECK_FALSE(std::filesystem::exists(dir / "a"));
  {
    // A file in a/b keeps a and a/b; the empty c below it goes.
    OutputDirectory out(dir / "a" / "b" / "c", "test", "--out");
    writeFileAtomic(dir / "a" / "b" / "kept.txt", "x");
  }
  CHECK(std::filesystem::exists(dir / "a" / "b" / "kept.txt"));
  CHECK_FALSE(std::filesystem::exists(dir / "a" / "b" / "c"));
  {
    // A directory that existed before is never removed, empty or not.
    std::filesystem::create_directories(dir / "old");
    OutputDirectory out(dir / "old", "test", "--out");
  }
  CHECK(std::filesystem::is_directory(dir / "old"));
  // A path under a file cannot be a directory: one message naming the key.
  // A path under a file cannot be a directory: one message naming the key and the file in the way.
  const std::string kept = (dir / "a" / "b" / "kept.txt").string();
  const std::string under = "key '--out': cannot create directory '" + kept + "/sub': '" + kept + "' is a file, not a directory";
  CHECK_THROWS_WITH(OutputDirectory(dir / "a" / "b" / "kept.txt" / "sub", "test", "--out"), doctest::Contains(under.c_str()));
  const std::string itself = "'" + kept + "' is a file, not a directory";
  CHECK_THROWS_WITH(OutputDirectory(dir / "a" / "b" / "kept.txt", "test", "--out"), doctest::Contains(itself.c_str()));
  // A symbolic link to nowhere, itself or above it, is named with where it leads (the system said
  // "File exists"), and nothing is made.
  std::filesystem::create_symlink(dir / "nowhere" / "x", dir / "dangling");
  const std::string dangling = "'" + (dir / "dangling").string() + "' is a symbolic link to '" + (dir / "nowhere" / "x").string() +
                               "', which does not exist";
  CHECK_THROWS_WITH(OutputDirectory(dir / "dangling", "test", "--out"), doctest::Contains(dangling.c_str()));
  CHECK_THROWS_WITH(OutputDirectory(dir / "dangling" / "sub", "test", "--out"), doctest::Contains(dangling.c_str()));
  CHECK_FALSE(std::filesystem::exists(dir / "nowhere"));
  // A link to a directory is followed as before.
  std::filesystem::create_symlink(dir / "old", dir / "linked");
  CHECK_NOTHROW(OutputDirectory(dir / "linked", "test", "--out"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a file replaced keeps its permissions, and a symbolic link stays one with its file written") {
  // (convert made a mode-600 file world-readable, 644; a link was replaced by a plain file.)
  auto dir = test::freshTempDir("file-io-mode");
  const auto file = dir / "private.ies";
  writeFileAtomic(file, "old");
  std::filesystem::permissions(file, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  writeFileAtomic(file, "new");
  CHECK(readFile(file) == "new");
  CHECK(std::filesystem::status(file).permissions() ==
        (std::filesystem::perms::owner_read | std::filesystem::perms::owner_write));
  // Through StagedOutputs too.
  {
    StagedOutputs staged(dir);
    writeFileAtomic(staged.stagedPath("private.ies"), "staged");
    staged.commit();
  }
  CHECK(readFile(file) == "staged");
  CHECK(std::filesystem::status(file).permissions() ==
        (std::filesystem::perms::owner_read | std::filesystem::perms::owner_write));
  // A link (relative, into another directory) keeps pointing there, and its file has the content.
  std::filesystem::create_directory(dir / "shared");
  writeFileAtomic(dir / "shared" / "real.ldt", "before");
  std::filesystem::create_symlink("shared/real.ldt", dir / "link.ldt");
  checkWritable(dir / "link.ldt");
  writeFileAtomic(dir / "link.ldt", "after");
  CHECK(std::filesystem::is_symlink(dir / "link.ldt"));
  CHECK(readFile(dir / "shared" / "real.ldt") == "after");
  // Through StagedOutputs too (design's outputs: its rename replaced the link by a plain file and
  // left the link's file as it was).
  {
    StagedOutputs staged(dir);
    writeFileAtomic(staged.stagedPath("link.ldt"), "staged through the link");
    staged.commit();
  }
  CHECK(std::filesystem::is_symlink(dir / "link.ldt"));
  CHECK(readFile(dir / "shared" / "real.ldt") == "staged through the link");
  CHECK(std::distance(std::filesystem::directory_iterator(dir / "shared"), std::filesystem::directory_iterator()) == 1);
  // writeTarget follows a chain of links, and a dangling one to where its file would be.
  std::filesystem::create_symlink("link.ldt", dir / "chain.ldt");
  CHECK(writeTarget(dir / "chain.ldt") == dir / "shared/real.ldt");
  std::filesystem::create_symlink("nowhere/missing.ldt", dir / "dangling.ldt");
  CHECK(writeTarget(dir / "dangling.ldt") == dir / "nowhere/missing.ldt");
  CHECK(writeTarget(dir / "private.ies") == dir / "private.ies");
  std::filesystem::remove_all(dir);
}

TEST_CASE("DirectoryLock: a second lock on a directory is refused until the first is gone") {
  auto dir = test::freshTempDir("file-io-lock");
  {
    DirectoryLock first(dir, "design", "--out");
    try {
      DirectoryLock second(dir, "design", "--out");
      FAIL("a second lock was granted");
    } catch (const InputError& error) {
      CHECK(std::string(error.what()).find("is being written by another reflector run") != std::string::npos);
      CHECK(std::string(error.what()).find("key '--out'") != std::string::npos);
    }
  }
  CHECK_NOTHROW(DirectoryLock(dir, "design", "--out"));
  CHECK_THROWS_AS(DirectoryLock(dir / "missing", "design", "--out"), InputError);
  std::filesystem::remove_all(dir);
}
