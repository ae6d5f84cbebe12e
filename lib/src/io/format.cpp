#include "peptflow/io/format.hpp"

#include <fmt/format.h>

#include <array>
#include <cstring>
#include <fstream>

#include "peptflow/core/error.hpp"
#include "peptflow/io/gate.hpp"
#include "peptflow/io/hdf5.hpp"
#include "text_source.hpp"
#include "track_text/track_text.hpp"

namespace peptflow::io {

namespace {
constexpr std::array<FormatEntry, 10> kFormats{{
    {Format::automatic, "auto", "decide from the content, then the extension"},
    {Format::birmingham, "birmingham", "Birmingham LoR text (Separation= header; t x1 y1 x2 y2)"},
    {Format::csv, "csv", "CSV/TSV of LoRs or locations with a header naming the columns"},
    {Format::hdf5, "hdf5", "peptflow HDF5 (LoRs, locations, trajectories)"},
    {Format::adac, "adac", "ADAC Forte list mode (.da01, .da02, ... one recording)"},
    {Format::liggghts, "liggghts", "LIGGGHTS / LAMMPS dump custom (DEM particles)"},
    {Format::track, "track", "locations of Birmingham track / Cape Town ctrack (.a)"},
    {Format::gate, "gate", "GATE ASCII coincidences (8-column mask or full form)"},
    {Format::ecat, "ecat",
     "Siemens ECAT HR++ list mode (PREFIX_1.lm, _2.lm, ...; untested on real files)"},
    {Format::modular, "modular",
     "Birmingham modular camera list mode (experimental; needs --modular-tick-ms and "
     "--modular-geometry)"},
}};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::span<const FormatEntry> formats() noexcept { return kFormats; }

std::string format_names() {
  std::string s;
  for (const auto& e : kFormats) {
    if (!s.empty()) s += ", ";
    s += e.name;
  }
  return s;
}

std::string format_help() {
  std::string s = "force the input format (default auto):";
  for (const auto& e : kFormats) s += fmt::format("\n  {:<11}{}", e.name, e.summary);
  return s;
}

std::string_view to_string(Format f) noexcept {
  for (const auto& e : kFormats)
    if (e.format == f) return e.name;
  return "?";
}

Format format_from_string(std::string_view name, std::string_view option) {
  for (const auto& e : kFormats)
    if (e.name == name) return e.format;
  throw OptionError(std::string(option),
                    fmt::format("unknown format '{}' (expected one of {})", name, format_names()));
}

std::string_view to_string(DataKind k) noexcept {
  return k == DataKind::lors ? "lors" : "locations";
}

Format detect_format(const std::filesystem::path& path) {
  // Detection reads the head of the file and the reader then opens it again: a FIFO or
  // /dev/stdin would lose its first block, and a device like /dev/zero never ends. Such
  // inputs are refused here; with --format they are read once, streaming (text formats).
  std::error_code sec;
  const auto st = std::filesystem::status(path, sec);
  if (!sec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) &&
      !std::filesystem::is_directory(st))
    throw InputError::in_file(
        path.string(),
        fmt::format("is {}, not a regular file: its format cannot be detected without reading "
                    "it twice (give --format to read it once, or save it to a file)",
                    std::filesystem::is_fifo(st)             ? "a FIFO (pipe)"
                    : std::filesystem::is_character_file(st) ? "a character device"
                    : std::filesystem::is_socket(st)         ? "a socket"
                                                             : "a special file"));
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw IoError("open", path.string(), "no such file");
    throw IoError("open", path.string(), std::strerror(errno));
  }
  if (std::filesystem::is_directory(path))
    throw IoError("read", path.string(), "it is a directory");
  std::array<char, 4096> head{};
  in.read(head.data(), head.size());
  const auto n = static_cast<std::size_t>(in.gcount());
  if (n == 0) throw InputError::in_file(path.string(), "empty file");

  // HDF5: the signature at byte 0 or after a user block (is_hdf5_file knows where to look).
  if (is_hdf5_file(path)) return Format::hdf5;

  const std::string ext = lower(path.extension().string());
  // ADAC list mode: .daNN or .daNN_MM, or the 0xFACEFACE marker at byte 1008.
  auto digit = [&](std::size_t i) { return std::isdigit(static_cast<unsigned char>(ext[i])); };
  if ((ext.size() == 5 || (ext.size() == 8 && ext[5] == '_' && digit(6) && digit(7))) &&
      ext.rfind(".da", 0) == 0 && digit(3) && digit(4))
    return Format::adac;
  // Siemens ECAT HR++ list mode has no header: only its extension tells it.
  if (ext == ".lm") return Format::ecat;
  if (n >= 1012) {
    std::uint32_t marker;
    std::memcpy(&marker, head.data() + 1008, 4);
    if (marker == 0xFACEFACEu) return Format::adac;
  }
  // Birmingham modular camera: a 1000-byte header, then the marker (little-endian).
  if (n >= 1004) {
    std::uint32_t marker;
    std::memcpy(&marker, head.data() + 1000, 4);
    if (marker == 0xFACEFACEu) return Format::modular;
  }

  // Text: a Birmingham header has a "Separation=" line before the rows.
  const std::string_view text(head.data(), n);
  if (const std::string why = detail::utf16_reason(text); !why.empty())
    throw InputError::in_file(path.string(), why);
  if (text.find('\0') != std::string_view::npos)
    throw InputError::in_file(path.string(),
                              "unrecognised binary file (use --format to force one)");
  // LIGGGHTS / LAMMPS `dump custom`: every step starts with "ITEM: TIMESTEP", so the first
  // non-blank line of a dump is that line (no other format starts with "ITEM:").
  {
    std::size_t a = text.find_first_not_of(" \t\r\n");
    if (a != std::string_view::npos && text.substr(a, 14) == "ITEM: TIMESTEP")
      return Format::liggghts;
  }
  if (text.find("Separation=") != std::string_view::npos ||
      text.find("separation=") != std::string_view::npos) {
    // LoR text (5 or 7 columns) or track/ctrack locations (8): the first row decides.
    if (auto f = detail::classify_separation_text(text)) return *f;
    return ext == ".a" ? Format::track : Format::birmingham;
  }
  // GATE coincidences: no header, the first row is 8 numbers (the mask) or the full form.
  {
    const std::size_t a = text.find_first_not_of(" \t\r\n");
    const std::size_t e = a == std::string_view::npos ? a : text.find('\n', a);
    if (e != std::string_view::npos && looks_like_gate_row(text.substr(a, e - a)))
      return Format::gate;
  }
  return Format::csv;
}

}  // namespace peptflow::io
