// Option tables: strict value syntax, range checks and messages naming the option.
#include "peptflow/core/options.hpp"

#include <catch2/catch.hpp>
#include <string>

#include "peptflow/core/error.hpp"

namespace op = peptflow::options;
using peptflow::OptionError;

namespace {

struct Toy {
  std::size_t count = 7;
  double ratio = 0.5;
  bool on = true;
  std::vector<double> levels{0.1, 0.2};
};

const op::Table<Toy>& toy_table() {
  static const op::Table<Toy> t({
      op::count<Toy>(
          "count", "LoRs", "a count", [](auto& o) -> auto& { return o.count; }, op::at_least(2)),
      op::with_flag(op::real<Toy>(
                        "ratio", "", "a fraction", [](auto& o) -> auto& { return o.ratio; },
                        op::between(0, 1, true)),
                    "old-ratio"),
      op::boolean<Toy>(
          "on", "a switch", [](auto& o) -> auto& { return o.on; }),
      op::real_list<Toy>(
          "levels", "", "increasing", [](auto& o) -> auto& { return o.levels; },
          op::between(0, 1, true)),
  });
  return t;
}

/// The message of the OptionError that `f` throws ("" if none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const OptionError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("strict number syntax: the whole text is the number", "[core][options]") {
  CHECK(op::parse_real("0.25", "x") == 0.25);
  CHECK(op::parse_real(" -3e2 ", "x") == -300.0);
  CHECK(op::parse_count("200", "n") == 200);
  CHECK(op::parse_count("1e3", "n") == 1000);  // a whole number written as a real
  CHECK(op::parse_count("200.0", "n") == 200);
  CHECK(op::parse_bool("yes", "b"));
  CHECK_FALSE(op::parse_bool("off", "b"));
  CHECK(op::parse_real_list("0.1, 0.4", "l") == std::vector<double>{0.1, 0.4});
  CHECK(op::parse_real_list("none", "l").empty());

  struct Bad {
    std::string text, expect;
  };
  const Bad reals[] = {{"", "expected a number, got ''"},
                       {"12abc", "expected a number, got '12abc'"},
                       {"0x10", "expected a number, got '0x10'"},
                       {"1,5", "expected a number"},
                       {"nan", "expected a finite number, got 'nan'"},
                       {"inf", "expected a finite number"},
                       {"-infinity", "expected a finite number"},
                       {"1e999", "expected a number"}};
  for (const auto& b : reals) {
    INFO(b.text);
    CHECK_THAT(error_of([&] { op::parse_real(b.text, "fopt"); }),
               Catch::StartsWith("option 'fopt': ") && Catch::Contains(b.expect));
  }
  for (const char* t : {"-1", "1.5", "12abc", "", "nan", "1e300", "+-2"}) {
    INFO(t);
    CHECK_THAT(error_of([&] { op::parse_count(t, "sample_size"); }),
               Catch::StartsWith("option 'sample_size': expected a whole number >= 0, got '"));
  }
  CHECK_THAT(error_of([] { op::parse_bool("maybe", "on"); }),
             Catch::Equals("option 'on': expected true or false, got 'maybe'"));
  CHECK_THAT(error_of([] { op::parse_real_list("0.1,,0.2", "levels"); }),
             Catch::Contains("comma-separated numbers"));
}

TEST_CASE("bounds describe themselves in the message", "[core][options]") {
  CHECK(op::between(0, 1, true).describe() == "must be in (0, 1]");
  CHECK(op::between(0, 90, false, true).describe() == "must be in [0, 90)");
  CHECK(op::positive().describe() == "must be > 0");
  CHECK(op::at_least(2).describe() == "must be >= 2");
  CHECK(op::positive().contains(1e-300));
  CHECK_FALSE(op::positive().contains(0.0));
  CHECK_FALSE(op::between(0, 1).contains(std::nan("")));
}

TEST_CASE("a table sets, checks and names its options", "[core][options]") {
  const auto& t = toy_table();
  Toy o;
  t.set(o, "count", "12");
  t.set(o, "ratio", "1");
  t.set(o, "on", "false");
  t.set(o, "levels", "0.3,0.6");
  CHECK(o.count == 12);
  CHECK(o.ratio == 1.0);
  CHECK_FALSE(o.on);
  CHECK(o.levels == std::vector<double>{0.3, 0.6});
  // Flags: the dashed name, or the flag older than the table.
  CHECK(t.find("count")->flag() == "--count");
  CHECK(t.find("ratio")->flag() == "--old-ratio");
  CHECK(t.find("old-ratio") == t.find("ratio"));
  CHECK(t.find("--old-ratio") == t.find("ratio"));
  CHECK(t.find("nothing") == nullptr);

  struct Bad {
    std::string key, value, expect;
  };
  const Bad cases[] = {
      {"count", "1", "option 'count': must be >= 2, got '1'"},
      {"count", "3x", "option 'count': expected a whole number >= 0, got '3x'"},
      {"ratio", "0", "option 'ratio': must be in (0, 1], got '0'"},
      {"ratio", "NaN", "option 'ratio': expected a finite number, got 'NaN'"},
      {"levels", "0.5,2", "option 'levels': must be in (0, 1], got '0.5,2'"},
      {"colour", "red", "option 'colour': unknown option (known: count, ratio, on, levels)"},
  };
  for (const auto& c : cases) {
    INFO(c.key << " = " << c.value);
    Toy x;
    CHECK(error_of([&] { t.set(x, c.key, c.value); }) == c.expect);
    CHECK(x.count == 7);  // a refused value changes nothing
    CHECK(x.ratio == 0.5);
  }
}

TEST_CASE("the provenance string lists every entry with its value", "[core][options]") {
  const auto& t = toy_table();
  Toy o;
  CHECK(t.provenance(o) == "count=7 ratio=0.5 on=true levels=0.1,0.2");
  // Every value printed parses back to the same options.
  o.ratio = 1.0 / 3.0;
  Toy back;
  back.ratio = 0.9;
  for (const auto& e : t.entries()) e.set(back, e.get(o));
  CHECK(back.ratio == o.ratio);
  CHECK(t.provenance(back) == t.provenance(o));
}
