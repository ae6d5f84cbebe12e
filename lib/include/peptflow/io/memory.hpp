// peptflow/io/memory.hpp - a writer that collects rows in memory.
//
// For stages that stream into a small result (10^8 LoRs make only 5 x 10^5 locations):
// pass a MemoryWriter where a file writer would go, then take rows(). Attributes are
// kept too. Not thread-safe; commit() does nothing.
#pragma once

#include <map>
#include <string>
#include <utility>

#include "peptflow/io/writer.hpp"

namespace peptflow::io {

template <class Batch>
class MemoryWriter final : public BatchWriter<Batch> {
 public:
  void write(const Batch& batch) override { rows_.append(batch); }
  void set_attribute(const std::string& name, const std::string& value) override {
    attributes_[name] = value;
  }
  void commit() override {}

  const Batch& rows() const noexcept { return rows_; }
  Batch take_rows() { return std::exchange(rows_, Batch()); }
  const std::map<std::string, std::string>& attributes() const noexcept { return attributes_; }

 private:
  Batch rows_;
  std::map<std::string, std::string> attributes_;
};

}  // namespace peptflow::io
