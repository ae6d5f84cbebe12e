// tests/robustness/hostile_input_test.cpp - bad inputs of every reader, one table.
//
// Each case is a file (or configuration text) that a damaged recording, a wrong unit or
// a hostile header could produce, the reader that opens it, and the error it must get:
// the message must name the file, carry the expected text, and be thrown before any large
// allocation (the largest single operator-new request while the case runs is recorded by
// the replacement below and must stay under kMaxAllocation). docs/robustness.md lists the
// table with the exact messages; this test writes it to tests/tmp/hostile/table.md.
#include <fmt/format.h>
#include <hdf5.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <new>
#include <string>
#include <vector>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/adac.hpp"
#include "peptflow/io/hdf5.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/io/modular.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"
#include "peptflow/power/measured.hpp"
#include "robustness/hostile_rows.hpp"
#include "test_util.hpp"

// ---- largest allocation --------------------------------------------------------------
namespace {
std::atomic<std::size_t> g_largest{0};
[[maybe_unused]] void note(std::size_t n) {
  std::size_t cur = g_largest.load(std::memory_order_relaxed);
  while (n > cur && !g_largest.compare_exchange_weak(cur, n, std::memory_order_relaxed)) {
  }
}
}  // namespace

// Not under AddressSanitizer: it replaces operator new itself, and a second replacement
// mixes allocators (the sanitizer build checks memory errors; the normal build checks sizes).
#if defined(__SANITIZE_ADDRESS__)
#define PEPTFLOW_TRACK_ALLOCATIONS 0
#else
#define PEPTFLOW_TRACK_ALLOCATIONS 1
void* operator new(std::size_t n) {
  note(n);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif

using namespace peptflow;
namespace fs = std::filesystem;

namespace {

/// A reader's fixed buffers are a few MiB (TextSource: 4 MiB block + 1 MiB line); anything
/// near the sizes a hostile header promises (GBs) is a failure.
constexpr std::size_t kMaxAllocation = std::size_t{64} << 20;

enum class Reader {
  lors,
  locations,
  birmingham,
  csv_lors,
  adac,
  hdf5,
  dump,
  ligg_torque,
  torque_log,
  speed_log,
  measured,
  modular,
  config_file,
  config_text
};

struct Case {
  const char* id;
  const char* what;
  Reader reader;
  const char* file;
  std::function<std::string()> content;
  const char* expect;  ///< a part of the message (besides the file name)
};

using test::kBirminghamHeader;
using test::kCsvHeader;
using test::kCsvRow;
std::string rows(int n, double t0 = 0.0) { return test::birmingham_rows(n, t0); }

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k)
    s[static_cast<std::size_t>(k)] = static_cast<char>((v >> (8 * k)) & 0xFF);
  return s;
}
/// An ADAC header: separation, gantry angle, 1000 bytes of text, then the first marker.
std::string adac_header(std::int32_t separation, std::uint32_t marker = 0xFACEFACEu) {
  return le32(static_cast<std::uint32_t>(separation)) + le32(0) + std::string(1000, '\0') +
         le32(marker);
}

std::string be32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int k = 0; k < 4; ++k)
    s[static_cast<std::size_t>(k)] = static_cast<char>((v >> (8 * (3 - k))) & 0xFF);
  return s;
}
/// A track/ctrack location file: its header, then `lines`.
std::string track_text(std::initializer_list<const char*> lines) {
  std::string s = "Separation=\n\nf(opt) :  0.460\n\nFixed slices:    500 events/slice\n\n";
  for (const char* l : lines) s += std::string(l) + "\n";
  return s;
}
const char* kGateRow = "0.001 1 2 3 0.001 4 5 6\n";

const char* kDumpStep =
    "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff pp ff\n-0.06 0.06\n0 "
    "0.012\n"
    "-0.06 0.06\nITEM: ATOMS id type radius x y z vx vy vz\n1 1 0.003 0.01 0.005 -0.02 0 0 0\n"
    "2 1 0.003 0.02 0.006 -0.03 0 0 0\n";
std::string dump_step(const std::string& timestep, const std::string& atoms,
                      const std::string& columns, const std::string& body) {
  return "ITEM: TIMESTEP\n" + timestep + "\nITEM: NUMBER OF ATOMS\n" + atoms +
         "\nITEM: BOX BOUNDS ff pp ff\n-0.06 0.06\n0 0.012\n-0.06 0.06\nITEM: ATOMS " + columns +
         "\n" + body;
}
const char* kLiggTorque = "# Time-averaged data for fix tq\n# TimeStep f_shell[1] f_shell[5]\n";

std::string torque_rows(double dt, int n) {
  std::string s = "time_s,torque_Nm\n";
  for (int i = 0; i < n; ++i) s += std::to_string(dt * i) + ",10.5\n";
  return s;
}

const char* kConfig =
    "[mill]\ncentre = 0,0,0\naxis = 0,0,1\nup = 0,1,0\ndiameter = 300\nlength = 280\nspeed = 55\n"
    "rotation = cw\n[charge]\nbulk_density = 4650\n[class]\nname = a\ndiameter = 3\nmass = 12\n"
    "data = a.csv\n[measurement]\ntorque_log = torque.csv\nempty_torque = 0.35\n";
std::string config_with(const std::string& from, const std::string& to) {
  std::string s = kConfig;
  const auto at = s.find(from);
  REQUIRE(at != std::string::npos);
  return s.replace(at, from.size(), to);
}

/// `text` as UTF-16LE, with or without a byte-order mark.
std::string utf16le(const std::string& text, bool bom) {
  std::string s = bom ? std::string("\xFF\xFE", 2) : std::string();
  for (char ch : text) s += std::string{ch, '\0'};
  return s;
}

/// The bytes of an HDF5 LoR file whose dataset is `rows` x `width` doubles, chunked in
/// chunk x chunk_width (chunk 0: contiguous), with no value ever written.
std::string hdf5_file(unsigned long long rows, unsigned long long width, unsigned long long chunk,
                      bool square_chunks) {
  const fs::path tmp = fs::path(PEPTFLOW_TEST_TMP) / "hostile_hdf5_scratch.h5";
  const hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t dims[2] = {rows, width};
  const hsize_t maxdims[2] = {H5S_UNLIMITED, width};
  const hid_t space = H5Screate_simple(2, dims, chunk ? maxdims : nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (chunk) {
    const hsize_t shape[2] = {chunk, square_chunks ? chunk : width};
    H5Pset_chunk(dcpl, 2, shape);
  }
  const hid_t d = H5Dcreate2(f, "lors", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(f);
  return test::read_file(tmp);
}

const std::vector<Case>& cases() {
  static const std::vector<Case> all = {
      // --- Birmingham text
      {"B1", "separation promising 10^12 mm", Reader::birmingham, "b1.txt",
       [] { return "x\n\nSeparation= 1e12\n\n" + rows(3); },
       "separation 1000000000000 mm is not in (0, 10000] mm"},
      {"B2", "separation in metres (0.6 for 600 mm)", Reader::birmingham, "b2.txt",
       [] { return "x\n\nSeparation= 0.6\n\n" + rows(3); }, "is it in metres or cm?"},
      {"B3", "separation NaN", Reader::birmingham, "b3.txt",
       [] { return "x\n\nSeparation= nan\n\n" + rows(3); }, "separation nan mm is not in"},
      {"B4", "no Separation= line (another text file)", Reader::birmingham, "b4.txt",
       [] { return std::string("just some notes\nmore notes\n"); }, "no 'Separation=' line"},
      {"B5", "rows before the Separation= line", Reader::birmingham, "b5.txt",
       [] { return rows(2) + "Separation= 600\n"; },
       "LoR rows start before any 'Separation=' line"},
      {"B6", "a 2 MB line in the rows", Reader::birmingham, "b6.txt",
       [] { return kBirminghamHeader + rows(2) + std::string(2 << 20, '7') + "\n" + rows(2, 1.0); },
       "line longer than 1048576 bytes"},
      {"B7", "8 MB with no line break at all", Reader::birmingham, "b7.txt",
       [] { return std::string(8 << 20, 'x'); }, "line longer than 1048576 bytes"},
      {"B8", "NUL byte (binary garbage) in a row", Reader::birmingham, "b8.txt",
       [] {
         return kBirminghamHeader + rows(2) + std::string("1\t2\0\t3\t4\t5\n", 12) + rows(2, 1.0);
       },
       "NUL byte in a text file"},
      {"B9", "high-bit binary garbage between rows", Reader::birmingham, "b9.txt",
       [] {
         return kBirminghamHeader + rows(2) + "\xff\xfe\x80\x81\xc3\x28\xa0\xa1\n" + rows(2, 1.0);
       },
       "expected 5 fields (t x1 y1 x2 y2), found 1"},
      {"B10", "time running backwards", Reader::birmingham, "b10.txt",
       [] { return kBirminghamHeader + rows(3, 5.0) + rows(1, 1.0); },
       "time runs backwards: 1 ms after 5.2 ms"},
      {"B11", "an infinite coordinate", Reader::birmingham, "b11.txt",
       [] { return kBirminghamHeader + rows(2) + "0.3\tinf\t1\t2\t3\n"; },
       "column x1: non-finite value inf"},
      {"B12", "six fields in a row", Reader::birmingham, "b12.txt",
       [] { return kBirminghamHeader + rows(2) + "0.3\t1\t2\t3\t4\t5\n" + rows(1, 1.0); },
       "found 6"},
      {"B13", "a header and no rows", Reader::birmingham, "b13.txt",
       [] { return std::string(kBirminghamHeader); }, "not followed by any LoR rows"},
      {"B14", "a number too large for a double (1e400)", Reader::birmingham, "b14.txt",
       [] { return kBirminghamHeader + rows(1) + "1e400\t1\t2\t3\t4\n"; },
       "column t: '1e400' is beyond the range of a double"},
      {"B15", "a sign after a sign (+-190 once read as -190)", Reader::birmingham, "b15.txt",
       [] { return kBirminghamHeader + rows(1) + "0.3\t+-190\t1\t2\t3\n"; },
       "column x1: '+-190' is not a number"},
      {"B16", "two Separation= lines (the last once won)", Reader::birmingham, "b16.txt",
       [] { return "x\nSeparation= 600\nSeparation= 712\n\n" + rows(3); },
       "a second 'Separation=' line (the first is line 2)"},
      {"B17", "UTF-16 text (once called binary garbage)", Reader::birmingham, "b17.txt",
       [] { return utf16le(std::string(kBirminghamHeader) + rows(2), true); }, "UTF-16 text"},
      // --- CSV
      {"C1", "a header of 100,000 columns", Reader::csv_lors, "c1.csv",
       [] {
         std::string s = "t,x1,y1,z1,x2,y2,z2";
         for (int k = 0; k < 100000; ++k) s += ",c" + std::to_string(k);
         return s + "\n";
       },
       "100007 columns in the header; at most 256 are supported"},
      {"C2", "an empty file", Reader::csv_lors, "c2.csv", [] { return std::string("\n\n  \n"); },
       "empty file: no header row"},
      {"C3", "numbers where the header should be", Reader::csv_lors, "c3.csv",
       [] { return std::string(kCsvRow) + kCsvRow; },
       "the first row must be a header naming the columns"},
      {"C4", "a header naming no LoR or location columns", Reader::csv_lors, "c4.csv",
       [] { return std::string("a,b,c\n1,2,3\n"); }, "names neither LoR columns"},
      {"C5", "a column named twice", Reader::csv_lors, "c5.csv",
       [] { return std::string("t,x1,y1,z1,x2,y2,z2,x1\n0,1,2,0,4,5,600,1\n"); },
       "column 'x1' appears twice"},
      {"C6", "a row with too few fields", Reader::csv_lors, "c6.csv",
       [] { return std::string(kCsvHeader) + kCsvRow + "1,2,3\n"; }, "expected 7 fields, found 3"},
      {"C7", "a location file given where LoRs are needed", Reader::csv_lors, "c7.csv",
       [] { return std::string("t,x,y,z\n0,1,2,3\n"); }, "holds locations, not lors"},
      {"C8", "a non-numeric field", Reader::csv_lors, "c8.csv",
       [] { return std::string(kCsvHeader) + "0.5,1,2,0,4,five,600\n"; },
       "column y2: 'five' is not a number"},
      {"C9", "an empty field", Reader::locations, "c9.csv",
       [] { return std::string("t,x,y,z\n0,1,,3\n"); }, "column y: '' is not a number"},
      {"C10", "a tracer column of 100,001 different ids (memory growing with the file)",
       Reader::locations, "c10.csv",
       [] {
         std::string s = "t,x,y,z,tracer\n";
         for (int k = 0; k <= 100000; ++k) s += "0,1,2,3," + std::to_string(k) + "\n";
         return s;
       },
       "more than 100000 different tracer ids"},
      // --- auto-detection
      {"X1", "binary garbage with NUL bytes", Reader::lors, "x1.bin",
       [] { return std::string("\x7f\x45\x4c\x46\x02\x01\x01\0\0\0garbage", 17); },
       "unrecognised binary file (use --format to force one)"},
      {"X2", "an empty file", Reader::lors, "x2.csv", [] { return std::string(); }, "empty file"},
      {"X3", "a truncated HDF5 file (signature, then nothing)", Reader::hdf5, "x3.h5",
       [] { return std::string("\x89HDF\r\n\x1a\n", 8) + std::string(40, '\0'); },
       "cannot open as HDF5: unable to open file"},
      {"X4", "UTF-16 text without a byte-order mark, format detected", Reader::lors, "x4.csv",
       [] { return utf16le(std::string(kCsvHeader) + kCsvRow, false); }, "UTF-16 text"},
      {"X5", "another kind of file: its first line is never printed whole", Reader::lors, "x5.csv",
       [] { return "secret,key," + std::string(5000, 'k') + "\x1b[2J\n1,2\n"; },
       "header 'secret,key,kkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkkk...' names neither"},
      // --- HDF5 (memory bounded as a whole: columns, declared rows, chunk shapes)
      {"H1", "a dataset of 300 columns", Reader::hdf5, "h1.h5",
       [] { return hdf5_file(10, 300, 0, false); }, "has 300 columns; at most 256 are supported"},
      {"H2", "a few kB declaring 10^12 rows never written", Reader::hdf5, "h2.h5",
       [] { return hdf5_file(1000000000000ull, 7, 8192, false); },
       "declares 1000000000000 rows (5.6e+13 bytes) but the file stores 0 bytes of it"},
      {"H3", "1 x 1 chunks", Reader::hdf5, "h3.h5", [] { return hdf5_file(100000, 7, 1, true); },
       "chunks of 1 x 1 values are too small for its 100000 x 7 values"},
      // --- ADAC list mode
      {"A1", "shorter than the header", Reader::adac, "a1.da01",
       [] { return std::string(100, '\0'); },
       "the file is 100 bytes, shorter than the 1016-byte header"},
      {"A2", "head separation 2^31-1 mm", Reader::adac, "a2.da01",
       [] { return adac_header(0x7fffffff) + le32(1) + le32(0) + le32(0xFACEFACEu) + le32(2); },
       "head separation 2147483647 mm in the header is not in 1..10000 mm"},
      {"A3", "negative head separation", Reader::adac, "a3.da01",
       [] { return adac_header(-600) + le32(1) + le32(0); }, "head separation -600 mm"},
      {"A4", "no buffer marker after the header", Reader::adac, "a4.da01",
       [] { return adac_header(600, 0x12345678u) + le32(1); },
       "expected the buffer marker 0xFACEFACE"},
      {"A5", "a trailing partial word", Reader::adac, "a5.da01",
       [] { return adac_header(600) + le32(1) + "ab"; }, "trailing partial word of 2 bytes"},
      {"A6", "one buffer only (no clock calibration)", Reader::adac, "a6.da01",
       [] { return adac_header(600) + le32(5) + le32(0); }, "fewer than two buffers"},
      {"A7", "CPU time running backwards", Reader::adac, "a7.da01",
       [] { return adac_header(600) + le32(50) + le32(0) + le32(0xFACEFACEu) + le32(10); },
       "CPU time 10 ms of this buffer is before 50 ms"},
      // --- track / ctrack locations (.a), GATE coincidences, ECAT HR++, modular camera
      {"K1", "a track row of 9 fields", Reader::locations, "k1.a",
       [] {
         return track_text({"  1.0 1.0 2.0 3.0 1.2 0.0 0.00 250", "  2.0 1 2 3 1.2 0 0 250 9"});
       },
       "expected 8 fields (t x y z error c6 c7 n_used), found 9"},
      {"K2", "a negative LoR count", Reader::locations, "k2.a",
       [] { return track_text({"  1.0 1.0 2.0 3.0 1.2 0.0 0.00 -250"}); }, "is not a count"},
      {"K3", "track times running backwards", Reader::locations, "k3.a",
       [] {
         return track_text({"  5.0 1 2 3 1.2 0 0 250", "  1.0 1 2 3 1.2 0 0 250"});
       },
       "time runs backwards"},
      {"Q1", "a first row of 1000 numbers (GATE has at most 128)", Reader::lors,
       "q1Coincidences.dat",
       [] {
         std::string row;
         for (int i = 0; i < 1000; ++i) row += " 1.5";
         return row + "\n";
       },
       "1000 columns in the header; at most 256 are supported"},
      {"Q2", "a GATE row of another width", Reader::lors, "q2Coincidences.dat",
       [] { return std::string(kGateRow) + "0.002 1 2 3 0.002 4 5\n" + kGateRow; },
       "7 columns, but the first row has 8"},
      {"Q3", "GATE times running backwards", Reader::lors, "q3Coincidences.dat",
       [] { return "0.5 1 2 3 0.5 4 5 6\n0.1 1 2 3 0.1 4 5 6\n"; }, "time runs backwards"},
      {"E1", "an ECAT part cut inside a record", Reader::lors, "e1_1.lm",
       [] { return be32(0x80000005u) + be32(0x00001234u) + "ab"; }, "byte 8: a partial record"},
      {"E2", "an ECAT time mark going backwards", Reader::lors, "e2_1.lm",
       [] { return be32(0x80000050u) + be32(0x00001234u) + be32(0x80000010u); },
       "byte 8: time mark 16 ms after 80 ms"},
      {"E3", "an ECAT time mark of 2^27-1 ms then one of 0", Reader::lors, "e3_1.lm",
       [] { return be32(0x87FFFFFFu) + be32(0x80000000u); }, "byte 4: time mark 0 ms after"},
      {"P1", "a modular file shorter than its header", Reader::modular, "p1.dat",
       [] { return std::string(700, ' '); }, "byte 700: the file ends after 700 bytes"},
      {"P2", "no buffer marker after the modular header", Reader::modular, "p2.dat",
       [] { return std::string(1000, '\0') + le32(0x12345678u) + le32(1); },
       "byte 1000: expected the buffer marker 0xFACEFACE after the header, found 0x12345678"},
      {"P3", "a trailing partial modular word", Reader::modular, "p3.dat",
       [] { return std::string(1000, '\0') + le32(0xFACEFACEu) + le32(0) + "ab"; },
       "byte 1008: a partial word"},
      {"P4", "a modular file read without the tick length", Reader::lors, "p4.dat",
       [] { return std::string(1000, '\0') + le32(0xFACEFACEu) + le32(0) + le32(0); },
       "option 'modular.tick_ms': is required"},
      // --- time-of-flight LoRs (pept's t1 ... t2 columns)
      {"F1", "a time of flight t2 - t1 beyond a double", Reader::lors, "f1.csv",
       [] { return std::string("t1,x1,y1,z1,x2,y2,z2,t2\n-1e308,1,2,0,3,4,600,1e308\n"); },
       "f1.csv:2: t2 - t1 (time of flight) is not a finite number of ms"},
      {"F2", "t1 and t2 and a tof_dt column as well", Reader::lors, "f2.csv",
       [] { return std::string("t1,x1,y1,z1,x2,y2,z2,t2,tof_dt\n0,1,2,0,3,4,600,0,0\n"); },
       "f2.csv:1: columns t1 and t2 (time of flight) and a column 'tof_dt' too"},
      {"F3", "time-of-flight t1 running backwards", Reader::lors, "f3.csv",
       [] {
         return std::string("t1,x1,y1,z1,x2,y2,z2,t2\n5,1,2,0,3,4,600,5\n1,1,2,0,3,4,600,1\n");
       },
       "f3.csv:3: time runs backwards: 1 ms after 5 ms"},
      // --- LIGGGHTS dump
      {"D1", "NUMBER OF ATOMS promising 10^15 atoms", Reader::dump, "d1.dump",
       [] {
         return dump_step("1000", "1000000000000000", "id type radius x y z vx vy vz",
                          "1 1 0.003 0.01 0.005 -0.02 0 0 0\n");
       },
       "declares 1000000000000000 atoms but only 1 rows follow"},
      {"D2", "timesteps running backwards", Reader::dump, "d2.dump",
       [] {
         return std::string(kDumpStep) +
                dump_step("500", "1", "id type radius x y z vx vy vz", "1 1 0.003 0 0 0 0 0 0\n");
       },
       "timestep 500 after 1000: timesteps run backwards"},
      {"D3", "an unknown ITEM block", Reader::dump, "d3.dump",
       [] { return std::string(kDumpStep) + "ITEM: BONDS\n1 2\n"; }, "unknown block 'ITEM: BONDS'"},
      {"D4", "no x column", Reader::dump, "d4.dump",
       [] { return dump_step("1000", "1", "id type radius y z", "1 1 0.003 0 0\n"); },
       "missing required column 'x'"},
      {"D5", "a negative atom count", Reader::dump, "d5.dump",
       [] { return dump_step("1000", "-5", "id x y z", ""); },
       "number of atoms '-5' is not a count"},
      // --- LIGGGHTS torque log
      {"T1", "the torque column is missing", Reader::ligg_torque, "t1.txt",
       [] { return std::string("# x\n# TimeStep f_shell[1]\n100 0.5\n"); },
       "no column 'f_shell[5]'"},
      {"T2", "a comment line after the data", Reader::ligg_torque, "t2.txt",
       [] { return std::string(kLiggTorque) + "100 0.5 0.1\n# again\n200 0.5 0.1\n"; },
       "comment line after the data rows"},
      // --- torque / speed logs (power/measured.hpp)
      {"M1", "no time column", Reader::torque_log, "m1.csv",
       [] { return std::string("seconds,torque_Nm\n0,1\n1,2\n"); },
       "no time column (time_s) in the header"},
      {"M2", "negative speed", Reader::speed_log, "m2.csv",
       [] { return std::string("time_s,speed_rpm\n0,55\n1,-55\n"); }, "must be >= 0, got -55"},
      {"M3", "torque log with times in ms (read as s)", Reader::measured, "m3.csv",
       [] { return torque_rows(10.0, 300); }, "are its times in ms instead of s?"},
      {"M4", "torque log promising 10^15 s", Reader::measured, "m4.csv",
       [] { return std::string("time_s,torque_Nm\n0,10\n1e15,10\n"); },
       "spans 9.167e+14 revolutions"},
      // --- experiment configuration
      {"G1", "a 2 MB file given as the configuration", Reader::config_file, "g1.ini",
       [] { return std::string(2 << 20, '#'); }, "too large for an experiment file"},
      {"G2", "an unknown section", Reader::config_text, "g2.ini",
       [] { return std::string(kConfig) + "[camera]\nx = 1\n"; }, "unknown section [camera]"},
      {"G3", "a negative mill diameter", Reader::config_text, "g3.ini",
       [] { return config_with("diameter = 300", "diameter = -300"); },
       "key 'mill.diameter': must be > 0"},
      {"G4", "a key given twice", Reader::config_text, "g4.ini",
       [] { return config_with("speed = 55", "speed = 55\nspeed = 60"); },
       "key 'mill.speed' given twice"},
      {"G5", "a speed that is not a number", Reader::config_text, "g5.ini",
       [] { return config_with("speed = 55", "speed = fast"); },
       "key 'mill.speed': expected a number, got 'fast'"},
      {"G6", "a class name with a '/' (it becomes a file name)", Reader::config_text, "g6.ini",
       [] { return config_with("name = a", "name = up/../../x"); },
       "class name may not contain '/'"},
      {"G7", "the same data file listed twice (counted twice)", Reader::config_text, "g7.ini",
       [] { return config_with("data = a.csv", "data = a.csv, ./a.csv"); }, "is listed twice"},
      {"G8", "an axis of 1e300 components (0 W everywhere)", Reader::config_text, "g8.ini",
       [] { return config_with("axis = 0,0,1", "axis = 0,0,1e300"); }, "is too long to normalise"},
      {"G9", "a mill larger than any built", Reader::config_text, "g9.ini",
       [] { return config_with("diameter = 300", "diameter = 3e7"); }, "is larger than any mill"},
      {"G10", "a centre 10^9 mm away", Reader::config_text, "g10.ini",
       [] { return config_with("centre = 0,0,0", "centre = 1e9,0,0"); },
       "km from the camera's origin"},
      {"G11", "a velocity window of 10^5 points (every velocity flattened)", Reader::config_text,
       "g11.ini", [] { return std::string(kConfig) + "[track]\nvelocity_window = 100001\n"; },
       "points is more than 1001"},
      {"G12", "a binary file given as the configuration", Reader::config_file, "g12.ini",
       [] { return std::string("[mill]\0\x01\x02", 9); }, "NUL byte"},
      {"G13", "cells x blocks beyond memory (each alone allowed)", Reader::config_text, "g13.ini",
       [] { return std::string(kConfig) + "[grid]\nnr = 10000\nntheta = 1001\n"; },
       "10010000 cells (10000 x 1001): at most 10000000"},
      {"G14", "classes x cells x blocks beyond memory", Reader::config_text, "g14.ini",
       [] {
         return std::string(kConfig) + "[grid]\nnr = 1000\nntheta = 1000\n[blocks]\ncount = 100\n";
       },
       "1000000 cells x 101 grids (100 time blocks and the total) x 1 classes need 15.4 GB"},
  };
  return all;
}

template <class Batch, class R>
void drain(R& reader) {
  Batch b;
  while (reader.next(b, 1000)) {
  }
}

/// Runs one case; returns the message it threw ("" if none).
std::string run(const Case& c, const fs::path& path) {
  try {
    switch (c.reader) {
      case Reader::lors: {
        auto r = io::open_lors({path});
        drain<LorBatch>(*r);
        break;
      }
      case Reader::locations: {
        auto r = io::open_locations({path});
        drain<LocationBatch>(*r);
        break;
      }
      case Reader::birmingham: {
        auto r = io::open_birmingham(path);
        drain<LorBatch>(*r);
        break;
      }
      case Reader::csv_lors: {
        auto r = io::open_csv_lors(path);
        drain<LorBatch>(*r);
        break;
      }
      case Reader::adac: {
        auto r = io::open_adac({path});
        drain<LorBatch>(*r);
        break;
      }
      case Reader::hdf5: {
        auto r = io::open_hdf5_lors(path);
        drain<LorBatch>(*r);
        break;
      }
      case Reader::dump: {
        io::DumpReadOptions o;
        o.dt_s = 1e-5;
        io::LiggghtsDumpReader r({path}, o);
        drain<LocationBatch>(r);
        break;
      }
      case Reader::ligg_torque: {
        io::TorqueReadOptions o;
        o.dt_s = 1e-5;
        (void)io::read_torque_log(path, o);
        break;
      }
      case Reader::torque_log:
        (void)power::read_torque_log(path);
        break;
      case Reader::speed_log:
        (void)power::read_speed_log(path);
        break;
      case Reader::measured:
        (void)power::measured_power(power::read_torque_log(path), power::Signal::of(55.0),
                                    power::Signal::of(0.0));
        break;
      case Reader::modular: {
        io::ModularOptions o;
        o.tick_ms = 0.001;
        o.buckets = io::modular_pept_geometry();
        auto r = io::open_modular(path, o);
        drain<LorBatch>(*r);
        break;
      }
      case Reader::config_file:
        (void)config::load_experiment(path);
        break;
      case Reader::config_text:
        (void)config::parse_experiment(test::read_file(path), path);
        break;
    }
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string md_escape(std::string s) {
  std::string out;
  for (char ch : s) {
    if (ch == '|')
      out += "\\|";
    else if (ch == '\n')
      out += ' ';
    else
      out += ch;
  }
  return out;
}

}  // namespace

TEST_CASE(
    "hostile inputs: every case gets its clear error, naming the file, with no large allocation",
    "[robustness]") {
  const fs::path dir = test::fresh_dir("hostile");
  std::string table =
      "| id | bad input | error (the file is DIR/NAME) | largest allocation |\n|---|---|---|---|\n";
  REQUIRE(cases().size() >= 30);
  for (const Case& c : cases()) {
    INFO(c.id << ": " << c.what);
    const fs::path path = dir / c.file;
    test::write_file(path, c.content());
    g_largest.store(0);
    const std::string message = run(c, path);
    const std::size_t largest = g_largest.load();
    CHECK_THAT(message, Catch::Contains(c.expect));
    CHECK_THAT(message, Catch::Contains(path.string()));
    if (PEPTFLOW_TRACK_ALLOCATIONS) CHECK(largest < kMaxAllocation);
    std::string shown = message;
    const std::string prefix = dir.string() + "/";
    for (std::size_t at; (at = shown.find(prefix)) != std::string::npos;)
      shown.replace(at, prefix.size(), "");
    const std::string size =
        largest < 10240 ? fmt::format("{} B", largest)
        : largest < (10u << 20)
            ? fmt::format("{:.0f} KiB", static_cast<double>(largest) / 1024.0)
            : fmt::format("{:.1f} MiB", static_cast<double>(largest) / (1 << 20));
    table += fmt::format("| {} | {} | `{}` | {} |\n", c.id, c.what, md_escape(shown), size);
  }
  test::write_file(dir / "table.md", table);
}
