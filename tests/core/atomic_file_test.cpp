#include "peptflow/core/atomic_file.hpp"

#include <sys/stat.h>

#include <catch2/catch.hpp>
#include <fstream>
#include <functional>

#include "peptflow/core/error.hpp"
#include "test_util.hpp"

using namespace peptflow;

TEST_CASE("an uncommitted output leaves the previous file untouched", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_uncommitted");
  const auto target = dir / "out.csv";
  test::write_file(target, "previous complete output\n");
  std::filesystem::path temp;
  {
    AtomicOutput out(target);
    temp = out.temp_path();
    test::write_file(temp, "half-writ");
    CHECK(std::filesystem::exists(temp));
  }  // destroyed without commit: as if the run failed
  CHECK_FALSE(std::filesystem::exists(temp));
  CHECK(test::read_file(target) == "previous complete output\n");
}

TEST_CASE("commit replaces the target in one rename", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_commit");
  const auto target = dir / "out.csv";
  test::write_file(target, "old\n");
  AtomicOutput out(target);
  test::write_file(out.temp_path(), "new\n");
  out.commit();
  CHECK(out.committed());
  CHECK(test::read_file(target) == "new\n");
  CHECK_FALSE(std::filesystem::exists(out.temp_path()));
}

TEST_CASE("an output in a missing directory is refused up front", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_missing");
  CHECK_THROWS_AS(AtomicOutput(dir / "no" / "such" / "out.csv"), IoError);
}

TEST_CASE("write_file_atomic writes the exact bytes and refuses a missing folder",
          "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_write_file");
  const std::string text("a,b\n1,2\n\0binary", 16);
  write_file_atomic(dir / "t.csv", text);
  CHECK(test::read_file(dir / "t.csv") == text);
  CHECK_THROWS_WITH(write_file_atomic(dir / "missing" / "t.csv", text), Catch::Contains("missing"));
}

// ---- what an output may replace (issue 19: no damage) ---------------------------------

namespace {
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("a read-only output is refused, not replaced", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_readonly");
  const auto target = dir / "out.csv";
  test::write_file(target, "protected\n");
  std::filesystem::permissions(
      target, std::filesystem::perms::owner_read | std::filesystem::perms::group_read);
  CHECK_THAT(message_of([&] { write_file_atomic(target, "new\n"); }),
             Catch::Contains("it is read-only: refusing to replace it"));
  CHECK(test::read_file(target) == "protected\n");
  std::filesystem::permissions(target, std::filesystem::perms::owner_all);
}

TEST_CASE("an output that is a symlink replaces the file it points to and keeps the link",
          "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_symlink");
  std::filesystem::create_directories(dir / "real");
  test::write_file(dir / "real" / "out.csv", "old\n");
  std::filesystem::create_symlink("real/out.csv", dir / "link.csv");
  write_file_atomic(dir / "link.csv", "new\n");
  CHECK(std::filesystem::is_symlink(dir / "link.csv"));
  CHECK(test::read_file(dir / "real" / "out.csv") == "new\n");
  // No temporary left in either folder.
  std::size_t files = 0;
  for (auto it = std::filesystem::recursive_directory_iterator(dir);
       it != std::filesystem::recursive_directory_iterator(); ++it)
    ++files;
  CHECK(files == 3);  // real/, real/out.csv, link.csv
  std::filesystem::create_symlink("nowhere/x.csv", dir / "dangling.csv");
  CHECK_THAT(message_of([&] { write_file_atomic(dir / "dangling.csv", "x"); }),
             Catch::Contains("which does not exist (a dangling link is not followed"));
}

TEST_CASE("an output never replaces a device, a FIFO or an input of the run", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_special");
  CHECK_THAT(message_of([&] { AtomicOutput out("/dev/null"); }),
             Catch::Contains("it is not a regular file"));
  const auto fifo = dir / "pipe";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THAT(message_of([&] { AtomicOutput out(fifo); }),
             Catch::Contains("it is not a regular file"));
  test::write_file(dir / "in.csv", "input\n");
  std::filesystem::create_hard_link(dir / "in.csv", dir / "hard.csv");
  CHECK_THAT(message_of([&] { refuse_overwriting_input(dir / "in.csv", {dir / "in.csv"}); }),
             Catch::Contains("it is also an input of this run"));
  CHECK_THAT(message_of([&] { refuse_overwriting_input(dir / "hard.csv", {dir / "in.csv"}); }),
             Catch::Contains("is the same file as the input"));
  CHECK(message_of([&] { refuse_overwriting_input(dir / "new.csv", {dir / "in.csv"}); }).empty());
}

TEST_CASE("write_files_atomic writes a whole set or none of it", "[core][atomic]") {
  const auto dir = test::fresh_dir("atomic_set");
  test::write_file(dir / "a.txt", "old a\n");
  CHECK_THROWS_AS(write_files_atomic({{dir / "a.txt", "new a\n"}, {dir / "no" / "b.txt", "b\n"}}),
                  IoError);
  CHECK(test::read_file(dir / "a.txt") == "old a\n");
  write_files_atomic({{dir / "a.txt", "new a\n"}, {dir / "b.txt", "b\n"}});
  CHECK(test::read_file(dir / "a.txt") == "new a\n");
  CHECK(test::read_file(dir / "b.txt") == "b\n");
}
