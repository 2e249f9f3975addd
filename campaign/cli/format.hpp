#pragma once
// A query result (store::QueryResult) as text: what `grainpress query` and
// `grainpress status --json` print.
#include <string>

#include "campaign/store/store.hpp"

namespace gp::cli {

std::string to_csv(const store::QueryResult& r);    // RFC 4180: header line, quoted where needed, NULL empty
std::string to_json(const store::QueryResult& r);   // array of objects, one per row, NULL and infinities as null
std::string to_table(const store::QueryResult& r);  // aligned columns for a terminal

}  // namespace gp::cli
