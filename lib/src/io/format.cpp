#include "peptflow/io/format.hpp"

#include <fmt/format.h>

#include <array>
#include <cstring>
#include <fstream>

#include "peptflow/core/error.hpp"
#include "peptflow/io/hdf5.hpp"
#include "text_source.hpp"

namespace peptflow::io {

namespace {
constexpr std::array<std::pair<Format, std::string_view>, 6> kFormatNames{{
    {Format::automatic, "auto"},
    {Format::birmingham, "birmingham"},
    {Format::csv, "csv"},
    {Format::hdf5, "hdf5"},
    {Format::adac, "adac"},
    {Format::liggghts, "liggghts"},
}};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::string_view to_string(Format f) noexcept {
  for (const auto& [format, name] : kFormatNames)
    if (format == f) return name;
  return "?";
}

Format format_from_string(std::string_view name, std::string_view option) {
  for (const auto& [format, n] : kFormatNames)
    if (n == name) return format;
  throw OptionError(
      std::string(option),
      fmt::format("unknown format '{}' (expected auto, birmingham, csv, hdf5, adac or liggghts)",
                  name));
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
  // ADAC list mode: .daNN, or the 0xFACEFACE marker at byte 1008.
  if (ext.size() == 5 && ext.rfind(".da", 0) == 0 &&
      std::isdigit(static_cast<unsigned char>(ext[3])) &&
      std::isdigit(static_cast<unsigned char>(ext[4])))
    return Format::adac;
  if (n >= 1012) {
    std::uint32_t marker;
    std::memcpy(&marker, head.data() + 1008, 4);
    if (marker == 0xFACEFACEu) return Format::adac;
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
      text.find("separation=") != std::string_view::npos)
    return Format::birmingham;
  return Format::csv;
}

}  // namespace peptflow::io
