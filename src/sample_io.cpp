// Sample file reader and writer, format "polydem-sample 1" (docs/samples.md).
#include "polydem/sample_io.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "polydem/atomic_file.hpp"
#include "polydem/read_file.hpp"

namespace polydem {
namespace {

constexpr const char* kMagic = "polydem-sample";
constexpr const char* kVersion = "1";

void append_double(std::string& out, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
}

// ---- validation helpers of our own (polygon.cpp belongs to the geometry work) ----

double signed_area(const std::vector<Vec2>& v) {
  double a = 0.0;
  const std::size_t n = v.size();
  for (std::size_t i = 0; i < n; ++i) a += cross(v[i], v[(i + 1) % n]);
  return 0.5 * a;
}

// Empty when `v` is a valid grain: CCW, strictly convex, non-degenerate, simple.
// Tolerances are relative to the polygon's size and looser than what the generator
// guarantees (edges > 1e-9 cell, turn sines > 1e-10).
std::string polygon_problem(const std::vector<Vec2>& v) {
  const std::size_t n = v.size();
  double xmin = v[0].x, xmax = v[0].x, ymin = v[0].y, ymax = v[0].y;
  for (const Vec2& p : v) {
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  const double size = std::max(xmax - xmin, ymax - ymin);
  if (!(size > 0.0)) return "degenerate polygon: all vertices coincide";
  for (std::size_t i = 0; i < n; ++i) {
    if (norm(v[(i + 1) % n] - v[i]) <= 1e-12 * size) {
      return "degenerate polygon: vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n) +
             " coincide";
    }
  }
  const double area = signed_area(v);
  if (std::abs(area) <= 1e-14 * size * size) return "degenerate polygon: zero area";
  if (area < 0.0) return "clockwise polygon (negative signed area); grains must be counter-clockwise";
  double winding = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 e1 = v[i] - v[(i + n - 1) % n];
    const Vec2 e2 = v[(i + 1) % n] - v[i];
    const double c = cross(e1, e2), d = dot(e1, e2);
    const double sine = c / (norm(e1) * norm(e2));
    if (std::abs(sine) <= 1e-12) {
      return d > 0.0 ? "degenerate polygon: collinear vertices at vertex " + std::to_string(i)
                     : "degenerate polygon: edges fold back at vertex " + std::to_string(i);
    }
    if (sine < 0.0) return "non-convex polygon: reflex turn at vertex " + std::to_string(i);
    winding += std::atan2(c, d);
  }
  if (winding > 3.0 * std::numbers::pi) return "non-convex polygon: self-intersecting (boundary winds more than once)";
  return {};
}

// ---- reader ----

struct Line {
  int number = 0;  // 1-based
  std::vector<std::string> tokens;
};

class Parser {
 public:
  Parser(std::string file, std::vector<Line> lines) : file_(std::move(file)), lines_(std::move(lines)) {}

  [[noreturn]] void fail(int line, const std::string& key, const std::string& reason) const {
    throw InputError(file_, line, key, reason);
  }
  bool at_end() const { return pos_ >= lines_.size(); }
  int eof_line() const { return lines_.empty() ? 1 : lines_.back().number + 1; }
  const Line& next(const std::string& key, const std::string& what) {
    if (at_end()) fail(eof_line(), key, "unexpected end of file: missing " + what);
    return lines_[pos_++];
  }
  const Line& peek() const { return lines_[pos_]; }

  // A "key value" line with exactly that key; returns the value token.
  const std::string& key_value(const char* key) {
    const Line& l = next(key, std::string("key '") + key + "'");
    if (l.tokens.empty()) fail(l.number, key, std::string("expected key '") + key + "', found an empty line");
    if (l.tokens[0] != key) fail(l.number, key, std::string("expected key '") + key + "', found '" + l.tokens[0] + "'");
    if (l.tokens.size() < 2) fail(l.number, key, "missing value");
    if (l.tokens.size() > 2) fail(l.number, key, "trailing characters '" + l.tokens[2] + "' after the value");
    current_line_ = l.number;
    return l.tokens[1];
  }

  double to_double(const std::string& tok, int line, const std::string& key) const {
    double v = 0.0;
    const char* b = tok.data();
    const char* e = b + tok.size();
    const auto r = std::from_chars(b, e, v);
    if (r.ec == std::errc::result_out_of_range) fail(line, key, "number '" + tok + "' out of range");
    if (r.ec != std::errc() || r.ptr != e) fail(line, key, "malformed number '" + tok + "'");
    if (!std::isfinite(v)) fail(line, key, "NaN or infinite value '" + tok + "'");
    return v;
  }
  template <class Int>
  Int to_int(const std::string& tok, int line, const std::string& key) const {
    Int v = 0;
    const char* b = tok.data();
    const char* e = b + tok.size();
    const auto r = std::from_chars(b, e, v);
    if (r.ec == std::errc::result_out_of_range) fail(line, key, "integer '" + tok + "' out of range");
    if (r.ec != std::errc() || r.ptr != e) fail(line, key, "malformed integer '" + tok + "'");
    return v;
  }
  int current_line() const { return current_line_; }

 private:
  std::string file_;
  std::vector<Line> lines_;
  std::size_t pos_ = 0;
  int current_line_ = 0;
};

std::vector<Line> split_lines(const std::string& text) {
  std::vector<Line> out;
  std::size_t start = 0;
  int number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string s = text.substr(start, end - start);
    if (!s.empty() && s.back() == '\r') s.pop_back();
    Line l;
    l.number = ++number;
    std::size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
      std::size_t j = i;
      while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
      if (j > i) l.tokens.push_back(s.substr(i, j - i));
      i = j;
    }
    out.push_back(std::move(l));
    start = end + 1;
  }
  return out;
}

}  // namespace

void write_sample(const Sample& s, const std::string& path) {
  std::string out;
  out += std::string(kMagic) + " " + kVersion + "\n";
  out += "width ";
  append_double(out, s.width);
  out += "\nheight ";
  append_double(out, s.height);
  out += "\nnx " + std::to_string(s.options.nx);
  out += "\nny " + std::to_string(s.options.ny);
  out += "\nseed " + std::to_string(s.options.seed);
  out += "\nsubcell ";
  append_double(out, s.options.subcell);
  out += "\nshrink ";
  append_double(out, s.options.shrink);
  out += "\ngrains " + std::to_string(s.grains.size()) + "\n";
  for (const auto& g : s.grains) {
    out += std::to_string(g.size());
    for (const Vec2& v : g) {
      out += ' ';
      append_double(out, v.x);
      out += ' ';
      append_double(out, v.y);
    }
    out += '\n';
  }

  // Atomically (a temporary file renamed onto `path`, removed again on any failure), so
  // an existing sample is never left half written.
  try {
    write_file_atomic(path, out);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("write_sample: ") + e.what());
  }
}

Sample read_sample(const std::string& path) {
  Parser p(path, split_lines(read_file(path, "sample file")));

  // Header.
  {
    const Line& l = p.next("header", "header 'polydem-sample 1'");
    if (l.tokens.empty() || l.tokens[0] != kMagic) {
      p.fail(l.number, "header", "not a polydem sample file (expected first line 'polydem-sample 1')");
    }
    if (l.tokens.size() < 2) p.fail(l.number, "version", "missing format version");
    if (l.tokens[1] != kVersion) {
      p.fail(l.number, "version", "unsupported format version '" + l.tokens[1] + "' (this reader supports 1)");
    }
    if (l.tokens.size() > 2) p.fail(l.number, "header", "trailing characters '" + l.tokens[2] + "'");
  }

  Sample s;
  VoronoiOptions& o = s.options;
  auto positive = [&](const char* key, double v) {
    if (!(v > 0.0)) p.fail(p.current_line(), key, "must be > 0");
    return v;
  };
  auto unit_interval = [&](const char* key, double v) {
    if (!(v > 0.0 && v <= 1.0)) p.fail(p.current_line(), key, "must satisfy 0 < value <= 1");
    return v;
  };
  {
    const std::string& t = p.key_value("width");
    o.width = s.width = positive("width", p.to_double(t, p.current_line(), "width"));
  }
  {
    const std::string& t = p.key_value("height");
    o.height = s.height = positive("height", p.to_double(t, p.current_line(), "height"));
  }
  {
    const std::string& t = p.key_value("nx");
    o.nx = p.to_int<int>(t, p.current_line(), "nx");
    if (o.nx < 1) p.fail(p.current_line(), "nx", "must be >= 1");
  }
  {
    const std::string& t = p.key_value("ny");
    o.ny = p.to_int<int>(t, p.current_line(), "ny");
    if (o.ny < 1) p.fail(p.current_line(), "ny", "must be >= 1");
  }
  {
    const std::string& t = p.key_value("seed");
    o.seed = p.to_int<unsigned long long>(t, p.current_line(), "seed");
  }
  {
    const std::string& t = p.key_value("subcell");
    o.subcell = unit_interval("subcell", p.to_double(t, p.current_line(), "subcell"));
  }
  {
    const std::string& t = p.key_value("shrink");
    o.shrink = unit_interval("shrink", p.to_double(t, p.current_line(), "shrink"));
  }
  std::size_t count = 0;
  int grains_line = 0;
  {
    const std::string& t = p.key_value("grains");
    grains_line = p.current_line();
    const long long c = p.to_int<long long>(t, grains_line, "grains");
    if (c < 1) p.fail(grains_line, "grains", "must be >= 1");
    if (c > 100000000LL) p.fail(grains_line, "grains", "more than 1e8 grains");
    count = static_cast<std::size_t>(c);
  }

  s.grains.reserve(count);
  for (std::size_t g = 0; g < count; ++g) {
    const std::string key = "grain " + std::to_string(g);
    if (p.at_end()) {
      p.fail(p.eof_line(), "grains",
             "declared " + std::to_string(count) + " grains (line " + std::to_string(grains_line) +
                 "), found " + std::to_string(g));
    }
    const Line& l = p.next(key, "grain line");
    if (l.tokens.empty()) p.fail(l.number, key, "empty line where a grain was expected");
    const long long n = p.to_int<long long>(l.tokens[0], l.number, key);
    if (n < 3) p.fail(l.number, key, "fewer than 3 vertices (" + std::to_string(n) + ")");
    const std::size_t numbers = l.tokens.size() - 1;
    if (numbers != 2 * static_cast<std::size_t>(n)) {
      p.fail(l.number, key,
             "wrong vertex count: declared " + std::to_string(n) + " vertices (" + std::to_string(2 * n) +
                 " numbers), found " + std::to_string(numbers) + " numbers");
    }
    std::vector<Vec2> v(static_cast<std::size_t>(n));
    for (std::size_t k = 0; k < v.size(); ++k) {
      v[k].x = p.to_double(l.tokens[1 + 2 * k], l.number, key);
      v[k].y = p.to_double(l.tokens[2 + 2 * k], l.number, key);
    }
    const std::string problem = polygon_problem(v);
    if (!problem.empty()) p.fail(l.number, key, problem);
    s.grains.push_back(std::move(v));
  }

  while (!p.at_end()) {
    const Line& l = p.next("trailing", "");
    if (l.tokens.empty()) continue;  // blank lines at the end are allowed
    long long dummy = 0;
    const std::string& t = l.tokens[0];
    const auto r = std::from_chars(t.data(), t.data() + t.size(), dummy);
    if (r.ec == std::errc() && r.ptr == t.data() + t.size() && l.tokens.size() > 1) {
      p.fail(l.number, "grains",
             "declared " + std::to_string(count) + " grains (line " + std::to_string(grains_line) +
                 ") but more grain lines follow");
    }
    p.fail(l.number, "trailing", "unexpected content '" + t + "' after the last grain");
  }
  return s;
}

}  // namespace polydem
