#pragma once
// A string as a JSON string literal: quoted, '"' and '\' escaped, newline,
// carriage return and tab as \n \r \t, other control characters as \u00XX;
// bytes from 0x20 up as they are (UTF-8 passes through). Here, in the store,
// so that both the store (jobs.params) and the command line (query --json)
// use it: the store includes nothing of the command line.
#include <cstdio>
#include <string>
#include <string_view>

namespace gp::store {

inline std::string json_string(std::string_view v) {
  std::string q = "\"";
  for (unsigned char c : v) {
    switch (c) {
      case '"': q += "\\\""; break;
      case '\\': q += "\\\\"; break;
      case '\n': q += "\\n"; break;
      case '\r': q += "\\r"; break;
      case '\t': q += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          q += buf;
        } else {
          q += char(c);
        }
    }
  }
  return q + "\"";
}

}  // namespace gp::store
