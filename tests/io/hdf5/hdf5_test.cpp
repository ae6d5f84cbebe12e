// Tests of the peptflow-1 HDF5 schema: exact round trips, streaming, attributes, files
// written by other tools (raw HDF5 C API), and every error the reader promises.
#include "peptflow/io/hdf5.hpp"

#include <hdf5.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/io/reader.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using namespace peptflow::io;
using Catch::Matchers::Contains;

namespace {

/// Doubles that exercise every bit: random mantissas over many magnitudes, negative zero,
/// subnormals, the extremes. Times are sorted (the schema requires non-decreasing times).
LorBatch random_lors(std::size_t rows, std::uint64_t seed, bool with_extras) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coord(-400.0, 400.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  LorBatch b;
  if (with_extras) {
    b.add_extra("energy_keV");
    b.add_extra("detector");
  }
  double t = 0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (i % 97 != 0) t += std::ldexp(static_cast<double>(rng() >> 11), -60);  // else equal times
    std::array<double, 7> row{t, coord(rng), coord(rng), coord(rng), coord(rng), coord(rng), 600.0};
    row[6] = coord(rng) * std::pow(10.0, exponent(rng));
    b.push_back(row);
  }
  if (rows > 3) {
    b(1, LorBatch::x1) = -0.0;
    b(2, LorBatch::y1) = std::numeric_limits<double>::denorm_min();
    b(3, LorBatch::z2) = std::numeric_limits<double>::max();
  }
  if (with_extras) {
    for (std::size_t i = 0; i < rows; ++i) {
      b.extras()[0].values[i] = 511.0 + coord(rng) / 7.0;
      b.extras()[1].values[i] = static_cast<double>(rng() % 4);
    }
  }
  return b;
}

bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void require_identical(const LorBatch& a, const LorBatch& b) {
  REQUIRE(a.size() == b.size());
  REQUIRE(bitwise_equal(a.storage(), b.storage()));
  REQUIRE(a.extra_names() == b.extra_names());
  for (std::size_t e = 0; e < a.extras().size(); ++e)
    REQUIRE(bitwise_equal(a.extras()[e].values, b.extras()[e].values));
}

template <class Batch>
void write_file(const fs::path& path, const Batch& batch, const WriteOptions& options = {},
                const Hdf5WriteOptions& layout = {}, std::size_t write_rows = 0) {
  std::unique_ptr<BatchWriter<Batch>> w;
  if constexpr (std::is_same_v<Batch, LorBatch>)
    w = create_hdf5_lor_writer(path, options, layout);
  else
    w = create_hdf5_location_writer(path, options, layout);
  if (write_rows == 0) {
    w->write(batch);
  } else {  // several writes of `write_rows` rows
    for (std::size_t at = 0; at < batch.size(); at += write_rows) {
      Batch part;
      for (const auto& e : batch.extras()) part.add_extra(e.name);
      part.append(batch, at, std::min(write_rows, batch.size() - at));
      w->write(part);
    }
  }
  w->commit();
}

template <class Reader, class Batch>
Batch read_in_chunks(Reader& reader, std::size_t max_rows) {
  Batch all, chunk;
  while (reader.next(chunk, max_rows)) {
    REQUIRE(chunk.size() >= 1);
    REQUIRE(chunk.size() <= max_rows);
    all.append(chunk);
  }
  REQUIRE(chunk.empty());
  return all;
}

LorBatch read_lors(const fs::path& path, std::size_t max_rows = 1 << 16) {
  auto r = open_hdf5_lors(path);
  return read_in_chunks<LorReader, LorBatch>(*r, max_rows);
}

LocationBatch read_locations(const fs::path& path, std::size_t max_rows = 1 << 16) {
  auto r = open_hdf5_locations(path);
  return read_in_chunks<LocationReader, LocationBatch>(*r, max_rows);
}

// ---- raw HDF5, as another tool would write it ------------------------------------------

struct RawTable {
  std::string dataset = "lors";
  std::size_t rows = 0, cols = 0;
  std::vector<double> values;     // row-major rows x cols
  std::string columns;            // "" : no attribute
  std::string units;              // "" : no attribute
  long long rows_attribute = -1;  // < 0: no attribute
  bool chunked = true;
  hid_t file_type = H5T_IEEE_F64LE;
};

void set_string(hid_t obj, const char* name, const std::string& value) {
  // Fixed-length ASCII, as h5py writes numpy byte strings: the reader must take both kinds.
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, type, value.c_str());
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

void write_raw(const fs::path& path, const RawTable& t) {
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(file >= 0);
  const hsize_t dims[2] = {t.rows, t.cols};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (t.chunked && t.rows > 0) {
    const hsize_t chunk[2] = {std::min<hsize_t>(t.rows, 10), t.cols};
    H5Pset_chunk(dcpl, 2, chunk);
  }
  hid_t ds =
      H5Dcreate2(file, t.dataset.c_str(), t.file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  REQUIRE(ds >= 0);
  if (!t.values.empty())
    REQUIRE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.values.data()) >= 0);
  if (!t.columns.empty()) set_string(ds, "columns", t.columns);
  if (!t.units.empty()) set_string(ds, "units", t.units);
  if (t.rows_attribute >= 0) {
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(ds, "rows", H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_LLONG, &t.rows_attribute);
    H5Aclose(a);
    H5Sclose(s);
  }
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(file);
}

/// A valid raw LoR table of `rows` rows in pept order (t = row index).
RawTable raw_lors(std::size_t rows) {
  RawTable t;
  t.rows = rows;
  t.cols = 7;
  t.columns = "t,x1,y1,z1,x2,y2,z2";
  for (std::size_t i = 0; i < rows; ++i)
    for (std::size_t c = 0; c < 7; ++c)
      t.values.push_back(c == 0 ? static_cast<double>(i) : static_cast<double>(10 * i + c));
  return t;
}

template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("expected an InputError");
  return {};
}

}  // namespace

TEST_CASE("hdf5: LoRs with extras round-trip exactly", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_roundtrip");
  const LorBatch lors = random_lors(1000, 1, true);
  write_file(dir / "a.h5", lors);
  REQUIRE(is_hdf5_file(dir / "a.h5"));
  const LorBatch back = read_lors(dir / "a.h5");
  require_identical(lors, back);
  REQUIRE(back.extra_names() == std::vector<std::string>{"energy_keV", "detector"});
  REQUIRE(std::signbit(back(1, LorBatch::x1)));  // -0.0 kept
  // Through the generic entry points (format detected from the signature).
  require_identical(lors, read_all_lors({dir / "a.h5"}));
}

TEST_CASE("hdf5: locations with tracer and velocities round-trip exactly", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_locations");
  LocationBatch loc;
  loc.add_extra("tracer");
  loc.add_extra("vx");
  loc.add_extra("vy");
  loc.add_extra("vz");
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 100.0);
  for (int i = 0; i < 5000; ++i) {
    loc.push_back({0.5 * i, g(rng), g(rng), g(rng), std::abs(g(rng)) / 50.0, 150.0});
    for (std::size_t e = 0; e < 4; ++e)
      loc.extras()[e].values.back() = e == 0 ? i % 3 : g(rng) / 1e3;
  }
  write_file(dir / "loc.h5", loc, {}, {}, 777);  // several writes
  const LocationBatch back = read_locations(dir / "loc.h5", 1000);
  REQUIRE(back.size() == loc.size());
  REQUIRE(bitwise_equal(back.storage(), loc.storage()));
  REQUIRE(back.extra_names() == std::vector<std::string>{"tracer", "vx", "vy", "vz"});
  for (std::size_t e = 0; e < 4; ++e)
    REQUIRE(bitwise_equal(back.extras()[e].values, loc.extras()[e].values));
  const SourceInfo info = probe_hdf5(dir / "loc.h5");
  REQUIRE(info.kind == DataKind::locations);
  REQUIRE(info.columns == std::vector<std::string>{"t", "x", "y", "z", "error", "n_used", "tracer",
                                                   "vx", "vy", "vz"});
  // A location file is not a LoR file.
  REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(dir / "loc.h5"); }),
               Contains("holds locations, not LoRs"));
}

TEST_CASE("hdf5: every chunk size gives the same rows", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_chunks");
  // Dataset chunks of 1000 rows, written in uneven pieces: reads cross chunk boundaries.
  // 70001 rows > the reader's 16384-row scratch block, so the scatter path loops too.
  for (bool extras : {false, true}) {
    CAPTURE(extras);
    const LorBatch lors = random_lors(70001, 3, extras);
    Hdf5WriteOptions layout;
    layout.chunk_rows = 1000;
    write_file(dir / "c.h5", lors, {}, layout, 12345);
    REQUIRE(probe_hdf5(dir / "c.h5").declared_rows == 70001u);
    for (std::size_t max_rows :
         {std::size_t{1}, std::size_t{7}, std::size_t{65536}, lors.size(), std::size_t{1} << 20}) {
      CAPTURE(max_rows);
      require_identical(lors, read_lors(dir / "c.h5", max_rows));
    }
  }
}

TEST_CASE("hdf5: default layout, big writes and deflate round-trip", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_layout");
  const LorBatch lors = random_lors(200000, 5, false);
  write_file(dir / "plain.h5", lors);  // 65536-row chunks; whole chunks written directly
  require_identical(lors, read_lors(dir / "plain.h5", 50000));
  // The chunk shape and the file size: a table of at least one chunk has 65536-row chunks
  // (3.5 MiB for 7 columns), a small one a single chunk of exactly its rows, so that 500
  // rows take 28 kB and not a whole zero-filled 3.5 MiB chunk.
  const auto chunk_rows = [](const fs::path& path) {
    hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = H5Dopen2(file, "lors", H5P_DEFAULT);
    hid_t plist = H5Dget_create_plist(ds);
    hsize_t chunk[2] = {0, 0};
    H5Pget_chunk(plist, 2, chunk);
    H5Pclose(plist);
    H5Dclose(ds);
    H5Fclose(file);
    return chunk[0];
  };
  REQUIRE(chunk_rows(dir / "plain.h5") == 65536);
  const LorBatch few = random_lors(500, 6, false);
  write_file(dir / "few.h5", few);
  REQUIRE(chunk_rows(dir / "few.h5") == 500);
  REQUIRE(fs::file_size(dir / "few.h5") < 40000);
  require_identical(few, read_lors(dir / "few.h5", 64));
  write_file(dir / "none.h5", LorBatch{});
  REQUIRE(chunk_rows(dir / "none.h5") == 1);
  REQUIRE(read_lors(dir / "none.h5", 64).empty());
  Hdf5WriteOptions deflate;
  deflate.deflate_level = 4;
  deflate.chunk_rows = 4096;
  write_file(dir / "z.h5", lors, {}, deflate, 10000);
  require_identical(lors, read_lors(dir / "z.h5", 3000));

  Hdf5WriteOptions bad;
  bad.chunk_rows = 0;
  REQUIRE_THROWS_AS(create_hdf5_lor_writer(dir / "x.h5", {}, bad), OptionError);
  bad.chunk_rows = 10;
  bad.deflate_level = 10;
  REQUIRE_THROWS_AS(create_hdf5_lor_writer(dir / "x.h5", {}, bad), OptionError);
}

TEST_CASE("hdf5: provenance, separation and custom attributes round-trip", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_attributes");
  WriteOptions options;
  options.provenance.sources = {"/data/run,1.da01", "/data/run,1.da02"};
  options.provenance.command = "peptflow convert run.da01 -o out.h5";
  options.provenance.options = "--format=adac";
  options.separation_mm = 712.5;
  auto w = create_hdf5_lor_writer(dir / "p.h5", options);
  w->write(random_lors(10, 9, false));
  w->set_attribute("locations_found", "1234");
  w->set_attribute("note", "µ-PEPT, ünïcode");
  w->set_attribute("note", "replaced");
  REQUIRE_THROWS_AS(w->set_attribute("schema", "x"), OptionError);
  REQUIRE_THROWS_AS(w->set_attribute("", "x"), OptionError);
  w->commit();
  REQUIRE_THROWS(w->write(random_lors(1, 1, false)));  // after commit

  const SourceInfo info = probe_hdf5(dir / "p.h5");
  REQUIRE(info.format == Format::hdf5);
  REQUIRE(info.kind == DataKind::lors);
  REQUIRE(info.columns == std::vector<std::string>{"t", "x1", "y1", "z1", "x2", "y2", "z2"});
  REQUIRE(info.declared_rows == 10u);
  REQUIRE(info.separation_mm == 712.5);
  REQUIRE(info.paths == std::vector<fs::path>{dir / "p.h5"});
  const auto& a = info.attributes;
  REQUIRE(a.at("peptflow_version") == std::string(peptflow::version()));
  REQUIRE(a.at("schema") == "peptflow-1");
  REQUIRE(a.at("kind") == "lors");
  REQUIRE(a.at("source_files") == "/data/run,1.da01\n/data/run,1.da02");
  REQUIRE(a.at("command") == "peptflow convert run.da01 -o out.h5");
  REQUIRE(a.at("options") == "--format=adac");
  REQUIRE(a.at("separation_mm") == "712.5");
  REQUIRE(a.at("locations_found") == "1234");
  REQUIRE(a.at("note") == "replaced");
  // Through the dispatcher too.
  REQUIRE(probe(dir / "p.h5").attributes == a);

  // The dataset attributes are in the file as documented (read with the raw C API).
  hid_t file = H5Fopen((dir / "p.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(file, "lors", H5P_DEFAULT);
  hid_t rows = H5Aopen(ds, "rows", H5P_DEFAULT);
  unsigned long long n = 0;
  H5Aread(rows, H5T_NATIVE_ULLONG, &n);
  REQUIRE(n == 10);
  hid_t type = H5Aget_type(rows);
  REQUIRE(H5Tget_class(type) == H5T_INTEGER);
  REQUIRE(H5Tget_size(type) == 8);
  REQUIRE(H5Tget_sign(type) == H5T_SGN_NONE);
  H5Tclose(type);
  H5Aclose(rows);
  hid_t plist = H5Dget_create_plist(ds);
  hsize_t chunk[2];
  REQUIRE(H5Pget_chunk(plist, 2, chunk) == 2);
  REQUIRE(chunk[0] == 10);  // a table smaller than one 65536-row chunk: one chunk of its rows
  REQUIRE(chunk[1] == 7);
  H5Pclose(plist);
  hid_t space = H5Dget_space(ds);
  hsize_t dims[2], max_dims[2];
  H5Sget_simple_extent_dims(space, dims, max_dims);
  REQUIRE(max_dims[0] == H5S_UNLIMITED);
  H5Sclose(space);
  H5Dclose(ds);
  H5Fclose(file);
}

TEST_CASE("hdf5: units attribute lists core and extra units", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_units");
  LocationBatch loc;
  loc.add_extra("tracer");
  loc.add_extra("vx");
  loc.add_extra("custom");
  loc.push_back({1, 2, 3, 4, 0.5, 100});
  write_file(dir / "u.h5", loc);
  hid_t file = H5Fopen((dir / "u.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t ds = H5Dopen2(file, "locations", H5P_DEFAULT);
  for (auto [name, expected] :
       {std::pair<const char*, const char*>{"units", "ms,mm,mm,mm,mm,1,1,mm/ms,"},
        {"columns", "t,x,y,z,error,n_used,tracer,vx,custom"}}) {
    hid_t attr = H5Aopen(ds, name, H5P_DEFAULT);
    hid_t type = H5Aget_type(attr);
    REQUIRE(H5Tis_variable_str(type) > 0);
    char* text = nullptr;
    REQUIRE(H5Aread(attr, type, &text) >= 0);
    REQUIRE(std::string(text) == expected);
    H5free_memory(text);
    H5Tclose(type);
    H5Aclose(attr);
  }
  H5Dclose(ds);
  H5Fclose(file);
}

TEST_CASE("hdf5: a file from another tool with columns in another order", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_foreign");
  // Columns z2,t,extra,x1,... ; rows attribute absent; chunks of 10 rows; 25 rows.
  const std::vector<std::string> order{"z2", "t", "weight", "x1", "y2", "y1", "z1", "x2"};
  RawTable t;
  t.rows = 25;
  t.cols = order.size();
  t.columns = "z2, t ,weight,x1,y2,y1,z1,x2";  // blanks around names are allowed
  t.units = "mm,ms,,mm,mm,mm,mm,mm";
  auto value = [](std::size_t row, const std::string& col) {
    if (col == "t") return 2.5 * static_cast<double>(row);
    return static_cast<double>(row) * 1000.0 + static_cast<double>(col[0]) +
           (col.size() > 1 ? col[1] : 0) / 10.0;
  };
  for (std::size_t i = 0; i < t.rows; ++i)
    for (const auto& c : order) t.values.push_back(value(i, c));
  write_raw(dir / "f.h5", t);

  const SourceInfo info = probe_hdf5(dir / "f.h5");
  REQUIRE(info.kind == DataKind::lors);
  REQUIRE(info.declared_rows == 25u);
  REQUIRE(info.columns ==
          std::vector<std::string>{"t", "x1", "y1", "z1", "x2", "y2", "z2", "weight"});
  for (std::size_t max_rows : {1, 4, 25, 100}) {
    const LorBatch b = read_lors(dir / "f.h5", max_rows);
    REQUIRE(b.size() == 25);
    for (std::size_t i = 0; i < b.size(); ++i) {
      for (std::size_t c = 0; c < 7; ++c)
        REQUIRE(b(i, c) == value(i, std::string(LorBatch::column_names[c])));
      REQUIRE(b.find_extra("weight")->values[i] == value(i, "weight"));
    }
  }

  // A plain 7-column array without attributes is read in pept's order.
  RawTable plain = raw_lors(12);
  plain.columns.clear();
  plain.chunked = false;
  write_raw(dir / "plain.h5", plain);
  const LorBatch p = read_lors(dir / "plain.h5", 5);
  REQUIRE(p.size() == 12);
  REQUIRE(p(11, 0) == 11.0);
  REQUIRE(p(11, 6) == 116.0);

  // float32 data are converted exactly to double.
  RawTable f32 = raw_lors(30);
  f32.file_type = H5T_IEEE_F32LE;
  write_raw(dir / "f32.h5", f32);
  const LorBatch q = read_lors(dir / "f32.h5");
  REQUIRE(q.size() == 30);
  REQUIRE(q(29, 3) == 293.0);

  // Locations without error and n_used: they come as 0 (unknown).
  RawTable loc;
  loc.dataset = "locations";
  loc.rows = 3;
  loc.cols = 4;
  loc.columns = "x,y,z,t";
  loc.values = {1, 2, 3, 10, 4, 5, 6, 20, 7, 8, 9, 30};
  write_raw(dir / "loc.h5", loc);
  const LocationBatch l = read_locations(dir / "loc.h5");
  REQUIRE(l.size() == 3);
  REQUIRE(l(2, LocationBatch::t) == 30);
  REQUIRE(l(2, LocationBatch::x) == 7);
  REQUIRE(l(2, LocationBatch::z) == 9);
  REQUIRE(l(2, LocationBatch::error) == 0);
  REQUIRE(l(2, LocationBatch::n_used) == 0);

  // A `rows` attribute smaller than the dataset: only the valid rows are read.
  RawTable part = raw_lors(20);
  part.rows_attribute = 15;
  write_raw(dir / "part.h5", part);
  REQUIRE(read_lors(dir / "part.h5").size() == 15);
  REQUIRE(probe_hdf5(dir / "part.h5").declared_rows == 15u);
}

TEST_CASE("hdf5: bad files give clear errors naming the file", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_errors");
  const auto p = [&](const char* name) { return dir / name; };

  SECTION("not HDF5") {
    test::write_file(p("text.h5"), "t,x1,y1,z1,x2,y2,z2\n1,2,3,4,5,6,7\n");
    REQUIRE_FALSE(is_hdf5_file(p("text.h5")));
    const std::string m = input_error_of([&] { open_hdf5_lors(p("text.h5")); });
    REQUIRE_THAT(m, Contains(p("text.h5").string()) && Contains("not an HDF5 file"));
    REQUIRE_THROWS_AS(open_hdf5_lors(p("missing.h5")), IoError);
  }
  SECTION("no dataset") {
    hid_t f = H5Fcreate(p("empty.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
    const std::string m = input_error_of([&] { probe_hdf5(p("empty.h5")); });
    REQUIRE_THAT(m,
                 Contains(p("empty.h5").string()) && Contains("neither a /lors nor a /locations"));
    REQUIRE_THAT(input_error_of([&] { open_hdf5_locations(p("empty.h5")); }),
                 Contains("neither a /lors nor a /locations"));
  }
  SECTION("NaN and Inf name the row and column") {
    RawTable t = raw_lors(100);
    t.values[57 * 7 + 4] = std::nan("");
    write_raw(p("nan.h5"), t);
    for (std::size_t max_rows : {1, 10, 1000}) {
      const std::string m = input_error_of([&] { read_lors(p("nan.h5"), max_rows); });
      REQUIRE_THAT(
          m, Contains(p("nan.h5").string()) && Contains("row 57, column x2") && Contains("NaN"));
    }
    t.values[57 * 7 + 4] = 1.0;
    t.values[3 * 7 + 0] = -std::numeric_limits<double>::infinity();
    write_raw(p("inf.h5"), t);
    REQUIRE_THAT(input_error_of([&] { read_lors(p("inf.h5")); }),
                 Contains("row 3, column t") && Contains("-Inf"));
    // ... also through the scatter path (reordered columns).
    t.values[3 * 7 + 0] = 3.0;
    t.values[88 * 7 + 1] = std::numeric_limits<double>::infinity();
    t.columns = "t,y1,x1,z1,x2,y2,z2";
    write_raw(p("inf2.h5"), t);
    REQUIRE_THAT(input_error_of([&] { read_lors(p("inf2.h5")); }), Contains("row 88, column y1"));
  }
  SECTION("time going backwards names the row, also across reads") {
    RawTable t = raw_lors(100);
    t.values[40 * 7] = 38.5;  // row 39 has t = 39
    write_raw(p("back.h5"), t);
    for (std::size_t max_rows : {1, 40, 1000}) {
      const std::string m = input_error_of([&] { read_lors(p("back.h5"), max_rows); });
      REQUIRE_THAT(m, Contains(p("back.h5").string()) && Contains("row 40") && Contains("38.5"));
    }
  }
  SECTION("rows attribute larger than the dataset") {
    RawTable t = raw_lors(10);
    t.rows_attribute = 11;
    write_raw(p("rows.h5"), t);
    const std::string m = input_error_of([&] { open_hdf5_lors(p("rows.h5")); });
    REQUIRE_THAT(
        m, Contains(p("rows.h5").string()) && Contains("promises 11 rows") && Contains("only 10"));
    REQUIRE_THROWS_AS(probe_hdf5(p("rows.h5")), InputError);
  }
  SECTION("missing column") {
    RawTable t = raw_lors(5);
    t.columns = "t,x1,y1,z1,x2,y2,w";
    write_raw(p("col.h5"), t);
    const std::string m = input_error_of([&] { open_hdf5_lors(p("col.h5")); });
    REQUIRE_THAT(m, Contains(p("col.h5").string()) && Contains("no column 'z2'"));
    t.columns = "t,x1,y1,z1,x2,y2";  // names fewer columns than there are
    write_raw(p("count.h5"), t);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("count.h5")); }),
                 Contains("names 6 columns but the dataset has 7"));
    t.columns = "t,x1,y1,z1,x2,y2,t";
    write_raw(p("dup.h5"), t);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("dup.h5")); }),
                 Contains("'t' appears twice"));
    RawTable wide = raw_lors(0);
    wide.cols = 8;
    wide.columns.clear();
    write_raw(p("wide.h5"), wide);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("wide.h5")); }),
                 Contains("no 'columns' attribute"));
  }
  SECTION("wrong rank, type or units") {
    hid_t f = H5Fcreate(p("rank.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t n[1] = {7};
    hid_t s = H5Screate_simple(1, n, nullptr);
    hid_t d = H5Dcreate2(f, "lors", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("rank.h5")); }),
                 Contains(p("rank.h5").string()) && Contains("rank 1"));

    f = H5Fcreate(p("type.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    const hsize_t dims[2] = {3, 7};
    s = H5Screate_simple(2, dims, nullptr);
    hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, 8);
    d = H5Dcreate2(f, "lors", str, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Tclose(str);
    H5Sclose(s);
    H5Fclose(f);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("type.h5")); }),
                 Contains("holds string values"));

    RawTable t = raw_lors(3);
    t.units = "s,mm,mm,mm,mm,mm,mm";
    write_raw(p("units.h5"), t);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("units.h5")); }),
                 Contains("column 't' is in 's'; peptflow needs 'ms'"));
  }
  SECTION("a group where the dataset should be") {
    hid_t f = H5Fcreate(p("group.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    hid_t g = H5Gcreate2(f, "lors", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    H5Fclose(f);
    REQUIRE_THAT(input_error_of([&] { open_hdf5_lors(p("group.h5")); }),
                 Contains("/lors is not a dataset"));
  }
  SECTION("a truncated file") {
    write_file(p("whole.h5"), random_lors(50000, 2, false));
    std::string bytes = test::read_file(p("whole.h5"));
    bytes.resize(bytes.size() / 2);
    test::write_file(p("half.h5"), bytes);
    REQUIRE_THROWS_AS(read_lors(p("half.h5")), InputError);
  }
}

TEST_CASE("hdf5: writer is atomic and checks its batches", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_atomic");
  const LorBatch lors = random_lors(100, 4, true);
  {
    auto w = create_hdf5_lor_writer(dir / "new.h5", {});
    w->write(lors);
  }  // no commit
  REQUIRE_FALSE(fs::exists(dir / "new.h5"));
  REQUIRE(fs::is_empty(dir));  // no temporary left behind

  write_file(dir / "old.h5", lors);
  const std::string before = test::read_file(dir / "old.h5");
  {
    auto w = create_hdf5_lor_writer(dir / "old.h5", {});
    w->write(random_lors(5000, 8, false));
  }
  REQUIRE(test::read_file(dir / "old.h5") == before);
  require_identical(lors, read_lors(dir / "old.h5"));

  // Later batches must carry the same extras (by name; their order may differ).
  auto w = create_hdf5_lor_writer(dir / "x.h5", {});
  w->write(lors);
  LorBatch swapped;
  swapped.add_extra("detector");
  swapped.add_extra("energy_keV");
  swapped.push_back({1e9, 1, 2, 3, 4, 5, 6});
  swapped.extras()[0].values[0] = 2;
  swapped.extras()[1].values[0] = 500;
  w->write(swapped);
  LorBatch other = random_lors(3, 1, false);
  other.add_extra("energy_keV");
  REQUIRE_THROWS_AS(w->write(other), OptionError);
  // Values the reader would refuse are refused when writing.
  LorBatch nan = swapped;
  nan(0, LorBatch::t) = 2e9;
  nan(0, LorBatch::y2) = std::nan("");
  REQUIRE_THROWS_WITH(w->write(nan), Contains("y2"));
  LorBatch inf_extra = swapped;  // an extra column's value, not only a core column's
  inf_extra(0, LorBatch::t) = 2e9;
  inf_extra.extras()[1].values[0] = -std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_WITH(w->write(inf_extra), Contains("row 0, column energy_keV is -inf"));
  LorBatch early = swapped;
  early(0, LorBatch::t) = 0.0;
  REQUIRE_THROWS_WITH(w->write(early), Contains("before the previous"));
  w->commit();
  const LorBatch back = read_lors(dir / "x.h5");
  REQUIRE(back.size() == 101);
  REQUIRE(back.find_extra("energy_keV")->values[100] == 500);
  REQUIRE(back.find_extra("detector")->values[100] == 2);

  // An empty file (no write) is a valid empty table.
  auto e = create_hdf5_location_writer(dir / "empty.h5", {});
  e->commit();
  REQUIRE(probe_hdf5(dir / "empty.h5").declared_rows == 0u);
  REQUIRE(read_locations(dir / "empty.h5").empty());

  // The target directory must exist.
  REQUIRE_THROWS_AS(create_hdf5_lor_writer(dir / "no" / "such.h5", {}), IoError);
}

TEST_CASE("hdf5: schema corners: user block, string arrays, versions, bad names", "[hdf5]") {
  const fs::path dir = test::fresh_dir("hdf5_corners");

  // A file with a 512-byte user block: the signature is at byte 512.
  {
    hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
    H5Pset_userblock(fcpl, 512);
    hid_t file = H5Fcreate((dir / "ub.h5").c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
    const hsize_t dims[2] = {2, 7};
    hid_t space = H5Screate_simple(2, dims, nullptr);
    hid_t ds =
        H5Dcreate2(file, "lors", H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const double v[14] = {1, 2, 3, 4, 5, 6, 7, 2, 3, 4, 5, 6, 7, 8};
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    // `columns` as a 1-D array of variable-length strings, as h5py writes a list of str.
    const char* names[7] = {"t", "x1", "y1", "z1", "x2", "y2", "z2"};
    hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, H5T_VARIABLE);
    const hsize_t n[1] = {7};
    hid_t aspace = H5Screate_simple(1, n, nullptr);
    hid_t attr = H5Acreate2(ds, "columns", str, aspace, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, str, names);
    H5Aclose(attr);
    H5Sclose(aspace);
    H5Tclose(str);
    H5Dclose(ds);
    H5Sclose(space);
    H5Fclose(file);
    H5Pclose(fcpl);
  }
  REQUIRE(is_hdf5_file(dir / "ub.h5"));
  const LorBatch ub = read_lors(dir / "ub.h5");
  REQUIRE(ub.size() == 2);
  REQUIRE(ub(1, LorBatch::z2) == 8.0);

  // A newer peptflow schema is refused rather than half-understood.
  {
    RawTable t = raw_lors(2);
    write_raw(dir / "v2.h5", t);
    hid_t file = H5Fopen((dir / "v2.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    set_string(file, "schema", "peptflow-2");
    H5Fclose(file);
  }
  REQUIRE_THAT(input_error_of([&] { probe_hdf5(dir / "v2.h5"); }), Contains("peptflow-2"));

  // Writer options and names that cannot make a valid file.
  LorBatch comma;
  comma.add_extra("a,b");
  comma.push_back({0, 1, 2, 3, 4, 5, 6});
  REQUIRE_THROWS_AS(create_hdf5_lor_writer(dir / "w.h5", {})->write(comma), OptionError);
  LocationBatch core_named;
  core_named.push_back({0, 1, 2, 3, 4, 5});
  core_named.extras().push_back(ExtraColumn{"t", {1.0}});
  REQUIRE_THROWS_AS(create_hdf5_location_writer(dir / "w.h5", {})->write(core_named), OptionError);
  WriteOptions bad_separation;
  bad_separation.separation_mm = -1.0;
  REQUIRE_THROWS_AS(create_hdf5_lor_writer(dir / "w.h5", bad_separation), OptionError);
  REQUIRE_FALSE(fs::exists(dir / "w.h5"));
  std::size_t files = 0;  // and no temporary files left behind by the failed writers
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
  REQUIRE(files == 2);
}
