#include "campaign/store/params_json.hpp"

#include <set>
#include <stdexcept>

#include "campaign/store/json_string.hpp"

namespace gp::store {

namespace {

// Whether `w` is a number as JSON writes one: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][-+]?[0-9]+)?
bool json_number(std::string_view w) {
  std::size_t i = 0;
  auto digits = [&] {
    const std::size_t a = i;
    while (i < w.size() && w[i] >= '0' && w[i] <= '9') ++i;
    return i - a;
  };
  if (i < w.size() && w[i] == '-') ++i;
  const std::size_t lead = i;
  const std::size_t n = digits();
  if (n == 0 || (n > 1 && w[lead] == '0')) return false;
  if (i < w.size() && w[i] == '.') {
    ++i;
    if (digits() == 0) return false;
  }
  if (i < w.size() && (w[i] == 'e' || w[i] == 'E')) {
    ++i;
    if (i < w.size() && (w[i] == '+' || w[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == w.size();
}

// A bare word of the canonical string as a JSON value (see the header).
std::string word_json(std::string_view key, std::string_view w) {
  if (key == "content_fnv1a64") return json_string(w);
  if (w == "none") return "null";
  if (w == "true" || w == "false") return std::string(w);
  if (w == "inf") return "1e999";
  if (w == "-inf") return "-1e999";
  if (json_number(w)) return std::string(w);
  return json_string(w);
}

class Parser {
 public:
  explicit Parser(std::string_view s) : s_(s) {}

  std::string top() {
    std::string out;
    const std::size_t bar = s_.find('|');
    if (bar != std::string_view::npos) {
      const std::string_view parent = s_.substr(0, bar);
      if (parent.find_first_of("{}[];,=") != std::string_view::npos) fail("a '|' inside a value");
      pos_ = bar + 1;
      out = object_at(word(), std::string("\"parent\":").append(json_string(parent)), {"parent"});
    } else {
      out = value("");
      if (out.empty() || out[0] != '{') fail("not an object");
    }
    if (pos_ != s_.size()) fail("text after the end");
    return out;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("canonical parameters: " + what + " at character " + std::to_string(pos_) + " of '" +
                                std::string(s_) + "'");
  }
  bool at(char c) const { return pos_ < s_.size() && s_[pos_] == c; }
  void expect(char c) {
    if (!at(c)) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string_view word() {
    const std::size_t a = pos_;
    while (pos_ < s_.size() && std::string_view("{}[];,=|").find(s_[pos_]) == std::string_view::npos) ++pos_;
    return s_.substr(a, pos_ - a);
  }

  // value := '[' values ']' | word | word '{' fields '}'
  std::string value(std::string_view key) {
    if (at('[')) {
      ++pos_;
      std::string out = "[";
      while (!at(']')) {
        if (out.size() > 1) {
          expect(',');
          out += ',';
        }
        out += value(key);
      }
      ++pos_;
      return out + "]";
    }
    const std::string_view w = word();
    if (at('{')) return object_at(w, "", {});
    if (w.empty()) fail("an empty value");
    return word_json(key, w);
  }

  // At the '{' after `tag`: the fields as one JSON object, after `first` (already JSON).
  std::string object_at(std::string_view tag, std::string first, std::set<std::string> keys) {
    expect('{');
    std::string out = "{";
    out += first;
    if (tag.substr(0, 3) == "gp-") {
      keys.insert("format");
      if (out.size() > 1) out += ',';
      out += "\"format\":";
      out += json_string(tag);
    }
    bool any = false;
    while (!at('}')) {
      if (any) expect(';');
      any = true;
      const std::string_view key = word();
      if (key.empty()) fail("an empty key");
      if (!keys.insert(std::string(key)).second) fail("the key '" + std::string(key) + "' twice");
      expect('=');
      if (out.size() > 1) out += ',';
      out += json_string(key);
      out += ':';
      out += value(key);
    }
    ++pos_;
    return out + "}";
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string canonical_json(std::string_view canonical) { return Parser(canonical).top(); }

std::string json_with(std::string object, std::string_view key, std::string_view value) {
  if (object.size() < 2 || object.front() != '{' || object.back() != '}')
    throw std::invalid_argument("json_with: not a JSON object: " + object);
  object.pop_back();
  if (object.size() > 1) object += ',';
  return object + json_string(key) + ":" + std::string(value) + "}";
}

}  // namespace gp::store
