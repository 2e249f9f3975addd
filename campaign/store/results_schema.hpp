#pragma once
// The text of schemas/results.sql, embedded at build time.
#include <string_view>

namespace gp::store {

// Every statement of schemas/results.sql, as it was when the library was built.
std::string_view results_schema_sql();

}  // namespace gp::store
