// peptflow/report/json.hpp - a small streaming JSON writer for summaries.
//
// Builds compact or indented JSON text with correct string escaping. Numbers must be
// finite: a NaN or Inf is a programming error here and throws peptflow::Error instead of
// writing invalid JSON (JSON has no NaN). Use null() for "no value".
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace peptflow::report {

class JsonWriter {
 public:
  explicit JsonWriter(bool indent = true) : indent_(indent) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  /// The next member's name (inside an object).
  JsonWriter& key(std::string_view name);
  JsonWriter& value(double v);
  JsonWriter& value(std::int64_t v);
  JsonWriter& value(std::uint64_t v);
  JsonWriter& value(int v) { return value(static_cast<std::int64_t>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(std::string_view v);
  JsonWriter& value(const char* v) { return value(std::string_view(v)); }
  JsonWriter& null();

  /// The text so far; complete once every object and array is closed.
  const std::string& str() const noexcept { return out_; }
  bool complete() const noexcept { return stack_.empty() && !out_.empty(); }

 private:
  void before_value();
  void newline();
  std::string out_;
  struct Level {
    bool object;
    bool first = true;
  };
  std::vector<Level> stack_;
  bool indent_;
  bool after_key_ = false;
};

/// `text` as a JSON string literal, quotes included.
std::string json_quote(std::string_view text);

}  // namespace peptflow::report
