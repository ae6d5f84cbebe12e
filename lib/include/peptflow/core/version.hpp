// peptflow/core/version.hpp - the library version.
#pragma once

#include <string_view>

namespace peptflow {

/// "MAJOR.MINOR.PATCH" of the library that is linked.
std::string_view version() noexcept;

}  // namespace peptflow
