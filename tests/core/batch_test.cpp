#include "peptflow/core/batch.hpp"

#include <catch2/catch.hpp>

using peptflow::LocationBatch;
using peptflow::LorBatch;

TEST_CASE("LorBatch stores rows row-major and views them as an Eigen matrix", "[core][batch]") {
  LorBatch b;
  b.push_back({1, 2, 3, 4, 5, 6, 7});
  b.push_back({8, 9, 10, 11, 12, 13, 14});
  REQUIRE(b.size() == 2);
  CHECK(b(1, LorBatch::t) == 8);
  CHECK(b.data()[7 + LorBatch::z2] == 14);
  CHECK(b.matrix()(0, 6) == 7);
  CHECK(b.matrix().rows() == 2);
  CHECK(b.row(1)[LorBatch::x1] == 9);
}

TEST_CASE("extra columns follow their rows through append and erase_front", "[core][batch]") {
  LocationBatch a;
  a.add_extra("tracer");
  a.push_back({0, 1, 2, 3, 0.5, 100}, 1.0);
  a.push_back({1, 1, 2, 3, 0.5, 100}, 2.0);

  LocationBatch b;  // carries a different extra column
  b.add_extra("vx");
  b.push_back({2, 0, 0, 0, 0, 0}, 7.0);

  LocationBatch all;
  all.append(a);
  all.append(b);
  REQUIRE(all.size() == 3);
  const auto* tracer = all.find_extra("tracer");
  const auto* vx = all.find_extra("vx");
  REQUIRE(tracer);
  REQUIRE(vx);
  // Missing values are filled with zero, present ones keep their row.
  CHECK(tracer->values == std::vector<double>{1, 2, 0});
  CHECK(vx->values == std::vector<double>{0, 0, 7});

  all.erase_front(2);
  REQUIRE(all.size() == 1);
  CHECK(all(0, LocationBatch::t) == 2);
  CHECK(all.find_extra("vx")->values == std::vector<double>{7});
  CHECK(all.find_extra("tracer")->values == std::vector<double>{0});
}

TEST_CASE("append of a row range and equality", "[core][batch]") {
  LorBatch a;
  for (int i = 0; i < 10; ++i) a.push_back({double(i), 1, 1, 0, 2, 2, 600});
  LorBatch part;
  part.append(a, 3, 4);
  REQUIRE(part.size() == 4);
  CHECK(part(0, 0) == 3);
  CHECK(part(3, 0) == 6);
  CHECK_THROWS_AS(part.append(a, 8, 4), std::out_of_range);
  LorBatch copy = a;
  CHECK(copy == a);
  copy(9, LorBatch::z2) = 601;
  CHECK_FALSE(copy == a);
}
