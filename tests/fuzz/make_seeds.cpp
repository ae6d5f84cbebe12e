// tests/fuzz/make_seeds.cpp - writes the binary seed files of the fuzz corpora from the
// real Birmingham sample (tests/fuzz/corpus/{adac,hdf5}/; the text seeds are excerpts of
// data-samples/ files, cut by hand). Run once after a format change:
//
//     build-fuzz/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
//
// Small on purpose: libFuzzer mutates bytes, and every byte of a seed costs executions.
#include <cstdio>
#include <filesystem>

#include "peptflow/io/adac.hpp"
#include "peptflow/io/hdf5.hpp"
#include "peptflow/io/reader.hpp"

namespace fs = std::filesystem;
using namespace peptflow;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  const LorBatch all =
      io::read_all_lors({fs::path(PEPTFLOW_DATA_DIR) / "birmingham/sample_2p_42rpm.csv"});
  LorBatch few;
  few.append(all, 0, 24);
  fs::create_directories(out / "fuzz_adac");
  fs::create_directories(out / "fuzz_hdf5");

  // ADAC: the frame wants z2 = separation, times from 0 and y2 >= 0.59 mm.
  LorBatch adac;
  const double t0 = few(0, 0);
  for (std::size_t i = 0; i < few.size(); ++i)
    adac.push_back(
        {few(i, 0) - t0, few(i, 1), few(i, 2), 0.0, few(i, 4), std::max(few(i, 5), 0.59), 600.0});
  io::AdacEncodeOptions ao;
  ao.separation_mm = 600.0;
  ao.header_text = "peptflow fuzz seed";
  ao.words_per_buffer = 16;
  io::write_adac(out / "fuzz_adac/seed.da01", adac, ao);
  ao.words_per_buffer = 64;
  ao.noise_seed = 7;
  io::write_adac(out / "fuzz_adac/noise.da01", adac, ao);

  // HDF5: small chunks, so several chunks are read.
  io::WriteOptions wo;
  wo.separation_mm = 600.0;
  io::Hdf5WriteOptions layout;
  layout.chunk_rows = 8;
  auto lw = io::create_hdf5_lor_writer(out / "fuzz_hdf5/lors.h5", wo, layout);
  lw->write(few);
  lw->commit();
  const LocationBatch loc =
      io::read_all_locations({fs::path(PEPTFLOW_DATA_DIR) / "mill/class_3mm.csv"});
  LocationBatch some;
  some.append(loc, 0, 16);
  auto locw = io::create_hdf5_location_writer(out / "fuzz_hdf5/locations.h5", wo, layout);
  locw->write(some);
  locw->commit();
  return 0;
}
