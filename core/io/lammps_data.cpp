// LAMMPS data files in and out.
//
// Reading follows LAMMPS's read_data: the first line is a title and always
// skipped; the header holds counts and the box, blank lines and `#` comments
// are ignored; the header ends at the first line that starts with a word (a
// section name). A section name is followed by its entries, exactly as many
// as the header declares for it (Atoms: atoms, Masses: atom types, Bonds:
// bonds, Pair Coeffs: atom types, ...). LAMMPS skips one line after a section
// name and then reads blindly; we skip the blank lines there and then insist
// that the entries are contiguous and that the count matches, so a miscount
// is reported where it happens instead of shifting every later section.
// Sections this program has no use for (Angles, Pair Coeffs, ...) are
// skipped with their declared counts. Comments carry what the format has no
// column for (what write_lammps_data writes, lammps_data.hpp): an axis
// line's "# lx L" is its edge to the bit, a Bonds line's "# r0 e_p
// activated" its bond's history; LAMMPS, MDAnalysis and ASE skip them.
//
// Every malformed input throws DataFileError "FILE:LINE: expected ..., got ...".
//
// Hostile sizes. The file is read in 64 KiB blocks and split into lines as it
// comes; a line longer than 64 KiB stops the reading there ("FILE:LINE: line
// longer than 65536 bytes"): no line of a data file is longer than a few
// hundred bytes (14 numbers of 25 characters at most), and before the limit a
// 64 MiB line cost 2.4 GB (its copies and one std::string per word) and a
// 1 GiB one ended in std::bad_alloc. A line has at most 64 columns (no
// section has more than 14), so a line's words cost at most 64 strings. Every
// header count of entries (atoms, bonds, angles, ...) is at most the file's
// number of lines, since each entry is a line, and is checked when it is read,
// before anything is sized by it; atoms are also fewer than 2^32 (particle
// indices are 32-bit). Counts that do not fit 64 bits are not integers to
// from_chars and are refused as such. What is kept in memory is then
// proportional to the file: each line's text and words (a few times its
// length); a comment is split into at most 4 words.
#include "core/io/lammps_data.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <vector>

#include "core/io/io_error.hpp"
#include "core/system/system.hpp"
#include "core/version.hpp"

namespace gp {

namespace {

// One line of the file, split into words with the comment removed.
struct Line {
  std::size_t number = 0;  // 1-based
  std::string text;        // the raw line
  std::vector<std::string> words;
  std::string comment;  // text after '#', trimmed
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

constexpr std::size_t max_line_bytes = 65536;  // see the top of the file
constexpr std::size_t max_columns = 64;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

// Splits into words as `istream >> string` would (on the same white space);
// false if there are more than max_columns.
bool split(std::size_t number, std::string raw, Line& l) {
  l.number = number;
  l.text = std::move(raw);
  std::string_view body = l.text;
  if (const auto h = body.find('#'); h != std::string_view::npos) {
    l.comment = trim(std::string(body.substr(h + 1)));
    body = body.substr(0, h);
  }
  std::size_t k = 0;
  while (k < body.size()) {
    while (k < body.size() && is_space(body[k])) ++k;
    if (k == body.size()) break;
    const std::size_t b = k;
    while (k < body.size() && !is_space(body[k])) ++k;
    if (l.words.size() == max_columns) return false;
    l.words.emplace_back(body.substr(b, k - b));
  }
  return true;
}

// The first `most` + 1 words of a line's comment (at most that many strings
// for any comment, so a caller sees "more than `most`" without splitting a
// 64 KiB comment into thousands of words).
std::vector<std::string> comment_words(const Line& l, std::size_t most) {
  std::vector<std::string> w;
  std::string_view c = l.comment;
  std::size_t k = 0;
  while (k < c.size() && w.size() <= most) {
    while (k < c.size() && is_space(c[k])) ++k;
    if (k == c.size()) break;
    const std::size_t b = k;
    while (k < c.size() && !is_space(c[k])) ++k;
    w.emplace_back(c.substr(b, k - b));
  }
  return w;
}

// A line as quoted in a message: at most 100 characters of it.
std::string quoted(const std::string& s) {
  const std::string t = trim(s);
  if (t.size() > 100) return "'" + t.substr(0, 100) + "...' (" + std::to_string(t.size()) + " characters)";
  return t.empty() ? "an empty line" : "'" + t + "'";
}

std::string join(const std::vector<std::string>& w, std::size_t from, std::size_t to) {
  std::string s;
  for (std::size_t k = from; k < to && k < w.size(); ++k) s += (k > from ? " " : "") + w[k];
  return s;
}

bool parse_int(const std::string& w, std::int64_t& out) {
  const char* b = w.data();
  const char* e = w.data() + w.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && p == e && b != e;
}

bool parse_double(const std::string& w, double& out) {
  const char* b = w.data();
  const char* e = w.data() + w.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, out, std::chars_format::general);
  return ec == std::errc() && p == e && b != e && std::isfinite(out);
}

std::string g17(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool is_number(const std::string& w) {
  double d;
  std::int64_t i;
  return parse_double(w, d) || parse_int(w, i);
}

// Header keywords and how many numbers precede each.
struct HeaderKey {
  const char* name;
  int values;
};
constexpr HeaderKey header_keys[] = {
    {"atoms", 1},
    {"bonds", 1},
    {"angles", 1},
    {"dihedrals", 1},
    {"impropers", 1},
    {"atom types", 1},
    {"bond types", 1},
    {"angle types", 1},
    {"dihedral types", 1},
    {"improper types", 1},
    {"extra bond per atom", 1},
    {"extra angle per atom", 1},
    {"extra dihedral per atom", 1},
    {"extra improper per atom", 1},
    {"extra special per atom", 1},
    {"ellipsoids", 1},
    {"lines", 1},
    {"triangles", 1},
    {"bodies", 1},
    {"xlo xhi", 2},
    {"ylo yhi", 2},
    {"zlo zhi", 2},
    {"xy xz yz", 3},
};

// Sections and the header count that says how many entries each has.
const std::map<std::string, std::string>& section_counts() {
  static const std::map<std::string, std::string> m = {
      {"Atoms", "atoms"},
      {"Velocities", "atoms"},
      {"Masses", "atom types"},
      {"Bonds", "bonds"},
      {"Angles", "angles"},
      {"Dihedrals", "dihedrals"},
      {"Impropers", "impropers"},
      {"Ellipsoids", "ellipsoids"},
      {"Lines", "lines"},
      {"Triangles", "triangles"},
      {"Pair Coeffs", "atom types"},
      {"PairIJ Coeffs", "atom type pairs"},
      {"Bond Coeffs", "bond types"},
      {"Angle Coeffs", "angle types"},
      {"Dihedral Coeffs", "dihedral types"},
      {"Improper Coeffs", "improper types"},
      {"BondBond Coeffs", "angle types"},
      {"BondAngle Coeffs", "angle types"},
      {"MiddleBondTorsion Coeffs", "dihedral types"},
      {"EndBondTorsion Coeffs", "dihedral types"},
      {"AngleTorsion Coeffs", "dihedral types"},
      {"AngleAngleTorsion Coeffs", "dihedral types"},
      {"BondBond13 Coeffs", "dihedral types"},
      {"AngleAngle Coeffs", "improper types"},
  };
  return m;
}

// Column layout of an Atoms line for one atom_style (0-based columns, -1: absent).
struct AtomLayout {
  std::string style;
  std::size_t columns;  // without image flags
  int mol, type, x, diameter, density;
};
const std::vector<AtomLayout>& atom_layouts() {
  static const std::vector<AtomLayout> v = {
      {"bond", 6, 1, 2, 3, -1, -1}, {"molecular", 6, 1, 2, 3, -1, -1}, {"bpm/sphere", 8, 1, 2, 5, 3, 4},
      {"full", 7, 1, 2, 4, -1, -1}, {"atomic", 5, -1, 1, 2, -1, -1},
  };
  return v;
}
const AtomLayout* layout_named(const std::string& style) {
  for (const AtomLayout& l : atom_layouts())
    if (l.style == style) return &l;
  return nullptr;
}

struct AtomRecord {
  std::size_t line;
  std::int64_t id, mol;
  std::int32_t type;
  Vec3 x;
  std::array<int, 3> image{0, 0, 0};
  double diameter = 0, density = 0;
};

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  System read();
  bool bond_history() const { return bond_history_; }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw DataFileError(path_ + ":" + std::to_string(line) + ": " + what);
  }
  std::int64_t integer(const Line& l, std::size_t k, const std::string& field) const {
    std::int64_t v;
    if (!parse_int(l.words[k], v))
      fail(l.number,
           "expected an integer " + field + " in column " + std::to_string(k + 1) + ", got '" + l.words[k] + "'");
    return v;
  }
  double real(const Line& l, std::size_t k, const std::string& field) const {
    double v;
    if (!parse_double(l.words[k], v))
      fail(l.number,
           "expected a finite number " + field + " in column " + std::to_string(k + 1) + ", got '" + l.words[k] + "'");
    return v;
  }
  std::int64_t count(const std::string& key) const {
    if (key == "atom type pairs") {
      const std::int64_t n = count("atom types");
      return n * (n + 1) / 2;
    }
    auto it = counts_.find(key);
    return it == counts_.end() ? 0 : it->second;
  }

  void read_lines();
  void add_line(std::string raw);
  void read_header();
  void read_section(const Line& head);
  void atoms_section(const Line& head, const std::vector<Line>& body);
  void build(System& s);

  std::string path_;
  std::vector<Line> lines_;
  std::size_t pos_ = 0;  // next line to read
  std::map<std::string, std::int64_t> counts_;
  std::map<std::string, std::size_t> count_line_;
  std::optional<std::array<double, 2>> bounds_[3];
  std::optional<double> edge_[3];  // "# lx L" on the axis line: the edge to the bit
  std::optional<std::array<double, 3>> tilt_;
  std::size_t tilt_line_ = 0;
  std::set<std::string> seen_;

  std::vector<AtomRecord> atoms_;
  const AtomLayout* layout_ = nullptr;
  std::vector<Line> velocities_, masses_, bonds_;
  bool bond_history_ = false;
};

void Reader::read_header() {
  static const char* axes[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (; pos_ < lines_.size(); ++pos_) {
    const Line& l = lines_[pos_];
    if (l.words.empty()) continue;
    // A header line ends with a keyword after its numbers; find which.
    const HeaderKey* key = nullptr;
    std::size_t key_words = 0;
    for (const HeaderKey& h : header_keys) {
      std::istringstream in(h.name);
      std::vector<std::string> kw;
      for (std::string w; in >> w;) kw.push_back(w);
      if (kw.size() <= l.words.size() && std::equal(kw.begin(), kw.end(), l.words.end() - kw.size()) &&
          kw.size() > key_words) {
        key = &h;
        key_words = kw.size();
      }
    }
    if (!key) {
      if (is_number(l.words[0]))
        fail(l.number, "expected a header line such as 'N atoms' or 'xlo xhi', got " + quoted(l.text));
      return;  // the first section
    }
    const std::size_t nv = l.words.size() - key_words;
    if (nv != std::size_t(key->values))
      fail(l.number, "expected " + std::to_string(key->values) + " number(s) before '" + key->name + "', got " +
                         quoted(join(l.words, 0, nv)));
    if (count_line_.count(key->name))
      fail(l.number, std::string("expected one '") + key->name + "' line, got a second one (first at line " +
                         std::to_string(count_line_[key->name]) + ")");
    count_line_[key->name] = l.number;
    const std::string name = key->name;
    for (int a = 0; a < 3; ++a)
      if (name == axes[a]) {
        const double lo = real(l, 0, std::string("for ") + name.substr(0, 3));
        const double hi = real(l, 1, std::string("for ") + name.substr(4, 3));
        if (!(hi > lo))
          fail(l.number, "expected " + name.substr(4, 3) + " > " + name.substr(0, 3) + ", got " + quoted(l.text));
        bounds_[a] = std::array<double, 2>{lo, hi};
        // "# lx L": the edge itself (hi - lo may differ from it in the last
        // bit); any other comment is the reader's to ignore, as LAMMPS does
        const std::string edge_name = std::string("l") + "xyz"[a];
        const std::vector<std::string> c = comment_words(l, 2);
        if (!c.empty() && c[0] == edge_name) {
          double L = 0;
          if (c.size() != 2 || !parse_double(c[1], L) || !(L > 0))
            fail(l.number, "expected the comment '# " + edge_name + " L' with L the finite positive edge, got '# " +
                               l.comment.substr(0, 100) + "'");
          // hi = lo + L rounded once, then hi - lo: within 2 ulps of |lo| + |hi|
          const double slack = 2 * std::numeric_limits<double>::epsilon() * (std::abs(lo) + std::abs(hi));
          if (!(std::abs((hi - lo) - L) <= slack))
            fail(l.number, "expected the edge " + edge_name + " in the comment to be " + name.substr(4, 3) + " - " +
                               name.substr(0, 3) + " = " + g17(hi - lo) + " up to round-off, got " + c[1]);
          edge_[a] = L;
        }
      }
    if (name == "xy xz yz") {
      tilt_ = std::array<double, 3>{real(l, 0, "xy"), real(l, 1, "xz"), real(l, 2, "yz")};
      tilt_line_ = l.number;
    } else if (key->values == 1) {
      const std::int64_t n = integer(l, 0, "count of " + name);
      if (n < 0) fail(l.number, "expected a non-negative count of " + name + ", got " + l.words[0]);
      if (name.ends_with("types") && n > INT32_MAX)
        fail(l.number, "expected fewer than 2^31 " + name + ", got " + l.words[0]);
      // Counts of entries: each entry is a line of this file.
      if (!name.ends_with("types") && !name.starts_with("extra ") && std::uint64_t(n) > lines_.size())
        fail(l.number, "expected at most " + std::to_string(lines_.size()) + " " + name +
                           " (one entry per line, and the file has " + std::to_string(lines_.size()) + " lines), got " +
                           l.words[0]);
      if (name == "atoms" && n > std::int64_t(UINT32_MAX))
        fail(l.number, "expected fewer than 2^32 atoms (particle indices are 32-bit), got " + l.words[0]);
      counts_[name] = n;
    }
  }
}

void Reader::read_section(const Line& head) {
  const std::string name = join(head.words, 0, head.words.size());
  auto it = section_counts().find(name);
  if (it == section_counts().end())
    fail(head.number, "expected a section name (Atoms, Velocities, Masses, Bonds, ...), got " + quoted(head.text));
  if (!seen_.insert(name).second) fail(head.number, "expected one " + name + " section, got a second one");
  const std::string& counted = it->second;
  const std::string governing = counted == "atom type pairs" ? "atom types" : counted;
  if (!counts_.count(governing))
    fail(head.number, "expected an 'N " + governing + "' line in the header before the " + name + " section, got none");
  const std::int64_t n = count(counted);
  ++pos_;
  while (pos_ < lines_.size() && lines_[pos_].words.empty()) ++pos_;
  std::vector<Line> body;
  for (std::int64_t k = 0; k < n; ++k, ++pos_) {
    if (pos_ >= lines_.size() || lines_[pos_].words.empty() || !is_number(lines_[pos_].words[0])) {
      const std::size_t at = pos_ < lines_.size() ? lines_[pos_].number : lines_.size() + 1;
      fail(at, "expected " + std::to_string(n) + " entries in the " + name + " section (the header's '" + counted +
                   "'), got " + std::to_string(k) + " before " +
                   (pos_ < lines_.size() ? quoted(lines_[pos_].text) : std::string("the end of the file")));
    }
    // moved, not copied (a section is most of the file); Masses' lines are
    // copied, as the mass check quotes them from lines_ later
    if (name == "Masses") body.push_back(lines_[pos_]);
    else body.push_back(std::move(lines_[pos_]));
  }
  // The next non-blank line must start another section (or the file ends).
  while (pos_ < lines_.size() && lines_[pos_].words.empty()) ++pos_;
  if (pos_ < lines_.size() && is_number(lines_[pos_].words[0]))
    fail(lines_[pos_].number, "expected the " + name + " section to end after " + std::to_string(n) +
                                  " entries (the header's '" + counted + "'), got another entry " +
                                  quoted(lines_[pos_].text));
  if (name == "Atoms") atoms_section(head, body);
  else if (name == "Velocities") velocities_ = std::move(body);
  else if (name == "Masses") masses_ = std::move(body);
  else if (name == "Bonds") bonds_ = std::move(body);
  // Every other section is skipped: nothing in this model uses it.
}

void Reader::atoms_section(const Line& head, const std::vector<Line>& body) {
  if (!head.comment.empty()) {
    std::istringstream in(head.comment);
    std::string style;
    in >> style;
    layout_ = layout_named(style);
    if (!layout_)
      fail(head.number,
           "expected atom style bond, molecular, bpm/sphere, full or atomic after 'Atoms #', got '" + style + "'");
  } else if (!body.empty()) {
    // No style comment: infer from the first line's column count.
    const std::size_t c = body[0].words.size();
    if (c == 6 || c == 9) layout_ = layout_named("bond");
    else if (c == 8 || c == 11) layout_ = layout_named("bpm/sphere");
    else if (c == 7 || c == 10) layout_ = layout_named("full");
    else
      fail(body[0].number,
           "expected 6 or 9 columns (atom_style bond/molecular), 7 or 10 (full) or 8 or 11 "
           "(bpm/sphere), got " +
               std::to_string(c) + "; name the style as 'Atoms # bond'");
    if (c == 8 || c == 11) {
      // 8 columns are also atom_style atomic with image flags: the
      // bpm/sphere reading is taken only if diameter and density look like one.
      double d, rho;
      if (!(parse_double(body[0].words[3], d) && parse_double(body[0].words[4], rho) && d > 0 && rho > 0))
        fail(body[0].number, "expected " + std::to_string(c) +
                                 " columns to be atom_style bpm/sphere (id mol type diameter density x y z), but "
                                 "diameter/density are not positive; if this is another style name it as "
                                 "'Atoms # atomic'");
    }
  }
  const AtomLayout& L = *layout_;
  atoms_.reserve(body.size());
  for (const Line& l : body) {
    const std::size_t c = l.words.size();
    if (c != L.columns && c != L.columns + 3)
      fail(l.number, "expected " + std::to_string(L.columns) + " or " + std::to_string(L.columns + 3) +
                         " columns for atom_style " + L.style + ", got " + std::to_string(c));
    AtomRecord a;
    a.line = l.number;
    a.id = integer(l, 0, "atom id");
    if (a.id <= 0) fail(l.number, "expected a positive atom id, got " + l.words[0]);
    a.mol = L.mol >= 0 ? integer(l, L.mol, "molecule id") : 0;
    if (a.mol < 0 || a.mol > INT32_MAX) fail(l.number, "expected a molecule id in [0, 2^31), got " + l.words[L.mol]);
    const std::int64_t t = integer(l, L.type, "atom type");
    if (t < 1 || t > count("atom types"))
      fail(l.number, "expected an atom type in [1, " + std::to_string(count("atom types")) +
                         "] (header's 'atom types'), got " + l.words[L.type]);
    a.type = std::int32_t(t);
    if (L.diameter >= 0) {
      a.diameter = real(l, L.diameter, "diameter");
      a.density = real(l, L.density, "density");
      if (!(a.diameter > 0)) fail(l.number, "expected a positive diameter, got " + l.words[L.diameter]);
      if (!(a.density > 0)) fail(l.number, "expected a positive density, got " + l.words[L.density]);
    }
    a.x = {real(l, L.x, "x"), real(l, L.x + 1, "y"), real(l, L.x + 2, "z")};
    if (c == L.columns + 3)
      for (int k = 0; k < 3; ++k) {
        const std::int64_t im = integer(l, L.columns + k, std::string("image flag i") + "xyz"[k]);
        if (im < INT32_MIN || im > INT32_MAX)
          fail(l.number, "expected an image flag within 32 bits, got " + l.words[L.columns + k]);
        a.image[k] = int(im);
      }
    atoms_.push_back(a);
  }
}

void Reader::build(System& s) {
  const std::size_t last = lines_.size() + 1;
  if (!counts_.count("atoms")) fail(1, "expected an 'N atoms' line in the header, got none");
  if (!counts_.count("atom types")) fail(1, "expected an 'N atom types' line in the header, got none");
  static const char* axes[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a)
    if (!bounds_[a]) fail(1, std::string("expected a '") + axes[a] + "' line in the header, got none");
  if (count("atoms") > 0 && !seen_.count("Atoms"))
    fail(last, "expected an Atoms section with " + std::to_string(count("atoms")) + " entries, got none");
  if (count("bonds") > 0 && !seen_.count("Bonds"))
    fail(last, "expected a Bonds section with " + std::to_string(count("bonds")) + " entries, got none");

  // Box: lo and edge lengths, tilts within half an edge (what the minimum image needs).
  Box& box = s.box;
  box.lo = {(*bounds_[0])[0], (*bounds_[1])[0], (*bounds_[2])[0]};
  box.lx = (*bounds_[0])[1] - (*bounds_[0])[0];
  box.ly = (*bounds_[1])[1] - (*bounds_[1])[0];
  box.lz = (*bounds_[2])[1] - (*bounds_[2])[0];
  if (edge_[0]) box.lx = *edge_[0];
  if (edge_[1]) box.ly = *edge_[1];
  if (edge_[2]) box.lz = *edge_[2];
  if (tilt_) {
    box.xy = (*tilt_)[0];
    box.xz = (*tilt_)[1];
    box.yz = (*tilt_)[2];
    // 1e-12: a tilt written as exactly half an edge may round to a hair above it.
    const double lim = 0.5 * (1.0 + 1e-12);
    if (std::abs(box.xy) > lim * box.lx || std::abs(box.xz) > lim * box.lx || std::abs(box.yz) > lim * box.ly)
      fail(tilt_line_,
           "expected tilts with |xy|, |xz| <= lx/2 and |yz| <= ly/2, got " + quoted(lines_[tilt_line_ - 1].text));
  }

  // Particles in file order; ids are global ids, molecule ids grain ids.
  Particles& p = s.particles;
  const std::size_t n = atoms_.size();
  p.resize(n);
  std::unordered_map<std::int64_t, std::size_t> index;
  index.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const AtomRecord& a = atoms_[i];
    auto [it, fresh] = index.emplace(a.id, i);
    if (!fresh)
      fail(a.line, "expected distinct atom ids, got id " + std::to_string(a.id) + " again (first at line " +
                       std::to_string(atoms_[it->second].line) + ")");
    p.id[i] = a.id;
    p.type[i] = a.type;
    p.grain[i] = std::int32_t(a.mol);
    p.x[i] = a.x;
    p.v[i] = {};
    p.f[i] = {};
    p.image[i] = a.image;
  }

  // Mass: one value for all particles (the model has one m).
  std::map<std::int32_t, std::size_t> first_of_type;  // type -> first atom record
  for (std::size_t i = 0; i < n; ++i) first_of_type.emplace(atoms_[i].type, i);
  if (layout_ && layout_->diameter >= 0) {
    // bpm/sphere: m = rho pi d^3 / 6 per atom; diameter becomes the model's d.
    for (std::size_t i = 0; i < n; ++i) {
      const AtomRecord& a = atoms_[i];
      const double m = a.density * std::numbers::pi / 6.0 * a.diameter * a.diameter * a.diameter;
      if (i == 0) {
        s.model.mass = m;
        s.model.d = a.diameter;
        s.contacts.cutoff = a.diameter;
        continue;
      }
      if (a.diameter != atoms_[0].diameter)
        fail(a.line, "expected every diameter equal to the first atom's " + g17(atoms_[0].diameter) +
                         " (the model has "
                         "one particle diameter d), got " +
                         g17(a.diameter));
      // 1e-12 relative: densities written by hand to fewer digits than m.
      if (std::abs(m - s.model.mass) > 1e-12 * s.model.mass)
        fail(a.line, "expected every mass (density pi/6 diameter^3) equal to the first atom's, got a different one");
    }
  } else if (!masses_.empty()) {
    std::map<std::int64_t, std::pair<double, std::size_t>> mass;  // type -> (mass, line)
    for (const Line& l : masses_) {
      if (l.words.size() != 2)
        fail(l.number, "expected 2 columns 'type mass' in Masses, got " + std::to_string(l.words.size()));
      const std::int64_t t = integer(l, 0, "atom type");
      if (t < 1 || t > count("atom types"))
        fail(l.number, "expected an atom type in [1, " + std::to_string(count("atom types")) + "], got " + l.words[0]);
      const double m = real(l, 1, "mass");
      if (!(m > 0)) fail(l.number, "expected a positive mass, got " + l.words[1]);
      if (!mass.emplace(t, std::make_pair(m, l.number)).second)
        fail(l.number, "expected one mass for atom type " + l.words[0] + ", got a second one");
    }
    const std::pair<double, std::size_t>* ref = nullptr;
    for (const auto& [t, i] : first_of_type) {
      auto it = mass.find(t);
      if (it == mass.end())
        fail(atoms_[i].line, "expected atom type " + std::to_string(t) + " to have a mass in Masses, got none");
      if (!ref) ref = &it->second;
      else if (it->second.first != ref->first)
        fail(it->second.second, "expected every atom type in use to have the same mass (" +
                                    lines_[ref->second - 1].words[1] + " at line " + std::to_string(ref->second) +
                                    "), got " + lines_[it->second.second - 1].words[1] + " for type " +
                                    std::to_string(t) + "; the model has one particle mass");
    }
    if (ref) s.model.mass = ref->first;
  }

  // Velocities (angular velocities of bpm/sphere are ignored: no rotation in this model).
  if (!velocities_.empty()) {
    const std::size_t want = layout_ && layout_->diameter >= 0 ? 7 : 4;
    std::vector<std::size_t> line_of(n, 0);
    for (const Line& l : velocities_) {
      if (l.words.size() != want && l.words.size() != 4)
        fail(l.number, "expected " + std::to_string(want) + " columns 'id vx vy vz" + (want == 7 ? " wx wy wz" : "") +
                           "' in Velocities, got " + std::to_string(l.words.size()));
      const std::int64_t id = integer(l, 0, "atom id");
      auto it = index.find(id);
      if (it == index.end()) fail(l.number, "expected the id of an atom in Atoms, got " + l.words[0]);
      if (line_of[it->second])
        fail(l.number, "expected one velocity for atom " + l.words[0] + ", got a second one (first at line " +
                           std::to_string(line_of[it->second]) + ")");
      line_of[it->second] = l.number;
      p.v[it->second] = {real(l, 1, "vx"), real(l, 2, "vy"), real(l, 3, "vz")};
    }
  }

  // Bonds: r0, e_p and the activation flag from each line's comment
  // "# r0 e_p [activated]" when the file records them (on every line, or on
  // none); otherwise r0 = current length through the minimum image, e_p = 0.
  std::vector<BondPair> pairs;
  std::size_t history_line = 0;  // the first Bonds line: with a comment or without, every line follows it
  pairs.reserve(bonds_.size());
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::size_t> bond_line;
  std::unordered_map<std::int64_t, std::size_t> bond_ids;
  for (const Line& l : bonds_) {
    if (l.words.size() != 4)
      fail(l.number, "expected 4 columns 'id type atom1 atom2' in Bonds, got " + std::to_string(l.words.size()));
    const std::int64_t bid = integer(l, 0, "bond id");
    if (!bond_ids.emplace(bid, l.number).second)
      fail(l.number, "expected distinct bond ids, got id " + l.words[0] + " again (first at line " +
                         std::to_string(bond_ids[bid]) + ")");
    const std::int64_t bt = integer(l, 1, "bond type");
    if (bt < 1 || bt > count("bond types"))
      fail(l.number, "expected a bond type in [1, " + std::to_string(count("bond types")) +
                         "] (header's 'bond types'), got " + l.words[1]);
    std::uint32_t ends[2];
    for (int e = 0; e < 2; ++e) {
      const std::int64_t id = integer(l, 2 + e, "atom id");
      auto it = index.find(id);
      if (it == index.end())
        fail(l.number,
             "expected bond atom " + std::to_string(e + 1) + " to be an atom in Atoms, got id " + l.words[2 + e]);
      ends[e] = std::uint32_t(it->second);
    }
    if (ends[0] == ends[1])
      fail(l.number, "expected a bond between two different atoms, got atom " + l.words[2] + " twice");
    const auto key = std::minmax(ends[0], ends[1]);
    if (auto [it, fresh] = bond_line.emplace(key, l.number); !fresh)
      fail(l.number, "expected each pair bonded once, got atoms " + l.words[2] + " and " + l.words[3] +
                         " again (first at line " + std::to_string(it->second) + ")");
    const double r = norm(box.minimum_image(p.x[ends[1]] - p.x[ends[0]]));
    if (!(r > 0))
      fail(l.number,
           "expected a bond of positive length, got atoms " + l.words[2] + " and " + l.words[3] + " at the same place");
    if (&l == &bonds_.front()) {
      bond_history_ = !l.comment.empty();
      history_line = l.number;
    }
    if (l.comment.empty() == bond_history_)
      fail(l.number, bond_history_
                         ? "expected the comment '# r0 e_p' on every Bonds line, as on line " +
                               std::to_string(history_line) + ", got none"
                         : "expected no comment on any Bonds line, as on line " + std::to_string(history_line) +
                               " (r0 and e_p are recorded on every line or on none), got '# " +
                               l.comment.substr(0, 100) + "'");
    if (!bond_history_) {
      pairs.push_back({ends[0], ends[1], r, 0.0, false});
      continue;
    }
    const std::vector<std::string> c = comment_words(l, 3);
    if (c.size() != 2 && c.size() != 3)
      fail(l.number, "expected the comment '# r0 e_p' or '# r0 e_p activated' on a Bonds line, got '# " +
                         l.comment.substr(0, 100) + "'");
    double r0 = 0, e_p = 0;
    if (!parse_double(c[0], r0) || !(r0 > 0))
      fail(l.number, "expected a finite positive r0 as the comment's first field, got '" + c[0] + "'");
    // r_eq = (1 + e_p) r0 must be a positive length
    if (!parse_double(c[1], e_p) || !(e_p > -1) || !std::isfinite((1 + e_p) * r0))
      fail(l.number,
           "expected a finite e_p > -1 (r_eq = (1 + e_p) r0 > 0) as the comment's second field, got '" + c[1] + "'");
    bool activated = e_p != 0;  // without the flag: a bond whose e_p has moved
    if (c.size() == 3) {
      if (c[2] != "0" && c[2] != "1")
        fail(l.number, "expected the activation flag 0 or 1 as the comment's third field, got '" + c[2] + "'");
      activated = c[2] == "1";
    }
    pairs.push_back({ends[0], ends[1], r0, e_p, activated});
  }
  s.bonds = Bonds::from_pairs(n, pairs);
}

void Reader::add_line(std::string raw) {
  const std::size_t number = lines_.size() + 1;
  Line l;
  if (!split(number, std::move(raw), l))
    fail(number, "expected at most " + std::to_string(max_columns) +
                     " columns, got more (no section of a data "
                     "file has more than 14)");
  lines_.push_back(std::move(l));
}

// Lines as getline would give them (a last line without a newline counts),
// read in blocks so that no line is ever held beyond max_line_bytes.
void Reader::read_lines() {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path_.c_str(), "rb"), &std::fclose);
  if (!f) throw DataFileError(path_ + ": cannot open the data file for reading");
  constexpr std::size_t block = 1 << 16;
  const std::unique_ptr<char[]> buf(new char[block]);  // not zeroed: fread fills what is used
  std::string line;
  bool pending = false;  // bytes of an unfinished line are in `line`
  for (;;) {
    const std::size_t got = std::fread(buf.get(), 1, block, f.get());
    if (got == 0) break;
    const char* p = buf.get();
    const char* end = p + got;
    while (p < end) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', std::size_t(end - p)));
      const char* stop = nl ? nl : end;
      if (line.size() + std::size_t(stop - p) > max_line_bytes)
        fail(lines_.size() + 1,
             "line longer than " + std::to_string(max_line_bytes) +
                 " bytes (no line of a data file is longer than a few hundred; is this a data file?)");
      line.append(p, stop);
      pending = true;
      if (!nl) break;
      add_line(std::move(line));
      line.clear();
      pending = false;
      p = nl + 1;
    }
  }
  if (std::ferror(f.get())) throw DataFileError(path_ + ": reading the data file failed");
  if (pending) add_line(std::move(line));
}

System Reader::read() {
  read_lines();
  if (lines_.empty()) fail(1, "expected a title line and a header, got an empty file");
  pos_ = 1;  // line 1 is the title, always skipped (as LAMMPS does)
  read_header();
  while (pos_ < lines_.size()) {
    if (lines_[pos_].words.empty()) {
      ++pos_;
      continue;
    }
    read_section(lines_[pos_]);
  }
  System s;
  build(s);
  return s;
}

// A FILE that remembers the cause of its first failed write (errno then:
// stdio's error flag keeps no cause, and a later call may change errno).
struct Out {
  std::FILE* f;
  int err = 0;
  void check(bool ok) {
    if (!ok && err == 0) err = errno != 0 ? errno : EIO;
  }
  void printf(const char* fmt, ...) __attribute__((format(printf, 2, 3))) {
    std::va_list a;
    va_start(a, fmt);
    errno = 0;
    check(std::vfprintf(f, fmt, a) >= 0);
    va_end(a);
  }
  // %.17g: reads back to the same bits
  void put(double v) { printf("%.17g", v); }
};

}  // namespace

System read_lammps_data(const std::string& path, DataFileInfo* info) {
  System s;
  {
    Reader r(path);
    s = r.read();
    if (info) info->bond_history = r.bond_history();
  }
#ifdef __GLIBC__
  // the file's lines were many small blocks, freed now: give them back to
  // the system rather than keep them for a run that never asks again
  malloc_trim(0);
#endif
  return s;
}

void write_lammps_data(const System& s, const std::string& path) {
  errno = 0;
  Out o{std::fopen(path.c_str(), "w")};
  if (!o.f)
    throw DataFileError(path + ": cannot open the data file for writing: " + io_error_text(errno ? errno : EIO));
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::int32_t types = 1;
  for (std::int32_t t : p.type) types = std::max(types, t);
  std::vector<BondPair> bonds = s.bonds.empty() ? std::vector<BondPair>{} : s.bonds.pairs();
  for (BondPair& b : bonds)
    if (p.id[b.i] > p.id[b.j]) std::swap(b.i, b.j);
  std::sort(bonds.begin(), bonds.end(), [&](const BondPair& a, const BondPair& b) {
    return std::make_pair(p.id[a.i], p.id[a.j]) < std::make_pair(p.id[b.i], p.id[b.j]);
  });

  // The format stores bounds, not edges, and an edge comes back as
  // (lo + L) - lo, which may differ from L in its last bit (unless lo = 0 or
  // lo = -L/2): each axis line carries the edge itself as "# lx L".
  const Box& box = s.box;
  o.printf("LAMMPS data file written by grainpress %s, timestep = %lld, units = lj\n\n", version_string().c_str(),
           static_cast<long long>(s.step));
  o.printf("%zu atoms\n%zu bonds\n%d atom types\n1 bond types\n\n", n, bonds.size(), types);
  const double lo[3] = {box.lo.x, box.lo.y, box.lo.z};
  const double len[3] = {box.lx, box.ly, box.lz};
  static const char* axes[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int a = 0; a < 3; ++a) {
    o.put(lo[a]);
    o.printf(" ");
    o.put(lo[a] + len[a]);
    o.printf(" %s # l%c ", axes[a], "xyz"[a]);
    o.put(len[a]);
    o.printf("\n");
  }
  if (!box.orthogonal()) {
    o.put(box.xy);
    o.printf(" ");
    o.put(box.xz);
    o.printf(" ");
    o.put(box.yz);
    o.printf(" xy xz yz\n");
  }
  // The model has one particle mass: every type gets it.
  o.printf("\nMasses\n\n");
  for (std::int32_t t = 1; t <= types; ++t) {
    o.printf("%d ", t);
    o.put(s.model.mass);
    o.printf("\n");
  }
  o.printf("\nAtoms # bond\n\n");
  for (std::size_t i : order) {
    o.printf("%lld %d %d ", static_cast<long long>(p.id[i]), p.grain[i], p.type[i]);
    o.put(p.x[i].x);
    o.printf(" ");
    o.put(p.x[i].y);
    o.printf(" ");
    o.put(p.x[i].z);
    o.printf(" %d %d %d\n", p.image[i][0], p.image[i][1], p.image[i][2]);
  }
  o.printf("\nVelocities\n\n");
  for (std::size_t i : order) {
    o.printf("%lld ", static_cast<long long>(p.id[i]));
    o.put(p.v[i].x);
    o.printf(" ");
    o.put(p.v[i].y);
    o.printf(" ");
    o.put(p.v[i].z);
    o.printf("\n");
  }
  if (!bonds.empty()) {
    // each bond's history after its comment sign, which LAMMPS, MDAnalysis and ASE skip
    o.printf("\nBonds # id type atom1 atom2 # r0 e_p activated\n\n");
    std::size_t k = 0;
    for (const BondPair& b : bonds) {
      o.printf("%zu 1 %lld %lld # ", ++k, static_cast<long long>(p.id[b.i]), static_cast<long long>(p.id[b.j]));
      o.put(b.r0);
      o.printf(" ");
      o.put(b.e_p);
      o.printf(" %d\n", b.activated ? 1 : 0);
    }
  }
  errno = 0;
  o.check(std::fflush(o.f) == 0);
  errno = 0;
  const bool closed = std::fclose(o.f) == 0;
  o.check(closed);
  if (o.err != 0) throw DataFileError(path + ": writing the data file failed: " + io_error_text(o.err));
}

}  // namespace gp
