#include "peptflow/core/atomic_file.hpp"

#include <catch2/catch.hpp>
#include <fstream>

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
