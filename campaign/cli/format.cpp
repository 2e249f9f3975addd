#include "campaign/cli/format.hpp"

#include <algorithm>

#include "campaign/store/json_string.hpp"

namespace gp::cli {

using store::Cell;
using store::json_string;
using store::QueryResult;

namespace {
std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string q = "\"";
  for (char c : v) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string json_value(const Cell& c) {
  switch (c.type) {
    case Cell::null: return "null";
    case Cell::integer: return c.value;
    case Cell::real:  // shortest round-trip text (Store::query); JSON has no inf or nan: null
      return c.value.find_first_of("in") != std::string::npos ? "null" : c.value;
    default: return json_string(c.value);
  }
}
}  // namespace

std::string to_csv(const QueryResult& r) {
  std::string out;
  for (std::size_t i = 0; i < r.columns.size(); ++i) {
    if (i) out += ',';
    out += csv_field(r.columns[i]);
  }
  out += "\n";
  for (const auto& row : r.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (i) out += ',';
      out += csv_field(row[i].value);
    }
    out += "\n";
  }
  return out;
}

std::string to_json(const QueryResult& r) {
  std::string out = "[";
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    out += k ? ",\n {" : "\n {";
    for (std::size_t i = 0; i < r.columns.size(); ++i)
      out += (i ? ", " : "") + json_string(r.columns[i]) + ": " + json_value(r.rows[k][i]);
    out += "}";
  }
  return out + (r.rows.empty() ? "]\n" : "\n]\n");
}

std::string to_table(const QueryResult& r) {
  std::vector<std::size_t> w(r.columns.size());
  for (std::size_t i = 0; i < w.size(); ++i) w[i] = r.columns[i].size();
  for (const auto& row : r.rows)
    for (std::size_t i = 0; i < w.size(); ++i)
      w[i] = std::max(w[i], row[i].type == Cell::null ? 4 : row[i].value.size());
  auto line = [&](auto get) {
    std::string l;
    for (std::size_t i = 0; i < w.size(); ++i) {
      std::string v = get(i);
      l += (i ? "  " : "") + v + std::string(w[i] - std::min(w[i], v.size()), ' ');
    }
    while (!l.empty() && l.back() == ' ') l.pop_back();
    return l + "\n";
  };
  std::string out = line([&](std::size_t i) { return r.columns[i]; });
  for (const auto& row : r.rows)
    out += line([&](std::size_t i) { return row[i].type == Cell::null ? std::string("NULL") : row[i].value; });
  return out;
}

}  // namespace gp::cli
