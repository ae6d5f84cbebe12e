// track_text.hpp (private) - telling the location text of `track` / `ctrack` from LoR text.
#pragma once

#include <optional>
#include <string_view>

#include "peptflow/io/format.hpp"

namespace peptflow::io::detail {

/// For the first bytes of a text file with a `Separation=` header: Format::track if its first
/// row of numbers has the 8 columns of a location file, Format::birmingham if it has the 5 (or
/// 7) of LoR text, nothing if no complete row of numbers is among them.
std::optional<Format> classify_separation_text(std::string_view head);

}  // namespace peptflow::io::detail
