// TextSource: a small file gets a buffer of its own size (its size when opened), and still
// reads every line if it has grown by the time it is read (a recording still being
// written): the buffer grows to the full block size.
#include "io/text_source.hpp"

#include <catch2/catch.hpp>

#include "test_util.hpp"

using peptflow::io::detail::TextSource;

TEST_CASE("TextSource reads a file that grew past its size at open", "[io][text]") {
  const auto dir = peptflow::test::fresh_dir("text_source_grow");
  const auto path = dir / "growing.txt";
  peptflow::test::write_file(path, "first\nsecond\n");
  TextSource src(path, 1 << 16);
  std::string_view line;
  // Append 3000 lines of 100 bytes (300 kB, far beyond the 14-byte buffer it started with).
  {
    std::string more;
    for (int k = 0; k < 3000; ++k) more += std::string(99, static_cast<char>('a' + k % 26)) + "\n";
    std::FILE* f = std::fopen(path.c_str(), "ab");
    REQUIRE(f);
    std::fwrite(more.data(), 1, more.size(), f);
    std::fclose(f);
  }
  REQUIRE(src.next_line(line));
  CHECK(line == "first");
  REQUIRE(src.next_line(line));
  CHECK(line == "second");
  int n = 0;
  while (src.next_line(line)) {
    REQUIRE(line.size() == 99);
    CHECK(line.front() == static_cast<char>('a' + n % 26));
    ++n;
  }
  CHECK(n == 3000);
  CHECK(src.line_number() == 3002);
}
