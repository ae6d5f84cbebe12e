// peptflow/core/error.hpp - the typed errors the library throws.
//
// The library never prints and never exits: every failure is one of these exceptions,
// and its message is one line a person can act on. Errors about data name the file and
// the line (text) or byte offset (binary) where the problem was found; errors about
// options name the option.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace peptflow {

/// At most `max_chars` bytes of `text` for a message, printable: control and non-ASCII
/// bytes as \xNN, a longer text cut with "...". Messages quote file contents only
/// through this (an error on a foreign file must not print its contents).
std::string excerpt(std::string_view text, std::size_t max_chars = 40);

/// Base of every exception peptflow throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad content in an input file: the message is "PATH:line N: WHAT",
/// "PATH: byte N: WHAT" or "PATH: WHAT".
class InputError : public Error {
 public:
  enum class Where { file, line, byte };

  /// A problem with the file as a whole (empty, unknown format, ...).
  static InputError in_file(const std::string& path, const std::string& what);
  /// A problem on a 1-based text line.
  static InputError at_line(const std::string& path, std::uint64_t line, const std::string& what);
  /// A problem at a 0-based byte offset of a binary file.
  static InputError at_byte(const std::string& path, std::uint64_t offset, const std::string& what);

  const std::string& path() const noexcept { return path_; }
  Where where() const noexcept { return where_; }
  /// The line (Where::line) or byte offset (Where::byte); 0 for Where::file.
  std::uint64_t position() const noexcept { return position_; }
  /// The description without the location prefix.
  const std::string& reason() const noexcept { return reason_; }

 private:
  InputError(std::string message, std::string path, Where where, std::uint64_t position,
             std::string reason);
  std::string path_;
  Where where_;
  std::uint64_t position_;
  std::string reason_;
};

/// The operating system refused a file operation: "cannot open file PATH: REASON".
class IoError : public Error {
 public:
  IoError(const std::string& action, const std::string& path, const std::string& reason);
  const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

/// An option (of a stage's Options struct, a CLI flag or a configuration key) has a
/// value that cannot be used: "option 'NAME': WHAT".
class OptionError : public Error {
 public:
  OptionError(const std::string& option, const std::string& what);
  const std::string& option() const noexcept { return option_; }
  /// The description without the "option 'NAME': " prefix (to re-throw under another name).
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string option_;
  std::string reason_;
};

/// A run stopped because its caller asked it to (a cancellation flag it polls was set,
/// e.g. by Ctrl-C in the CLI). Outputs not yet committed were discarded: no half-written
/// file is left behind. Message: "interrupted".
class Cancelled : public Error {
 public:
  Cancelled() : Error("interrupted") {}
};

}  // namespace peptflow
