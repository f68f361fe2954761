#include "polydem/material.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace polydem {

namespace {
double series(double a, double b) { return (a > 0.0 && b > 0.0) ? a * b / (a + b) * 2.0 : 0.0; }
}  // namespace

MaterialRangeError material_range_error(const Material& m) {
  const auto check = [](const char* key, double v, bool positive) -> MaterialRangeError {
    if (std::isfinite(v) && (positive ? v > 0.0 : v >= 0.0)) return {};
    std::ostringstream r;
    r.precision(17);
    r << (positive ? "must be > 0" : "must be >= 0") << " and finite (got " << v << ")";
    return {key, r.str()};
  };
  const ContactParams& c = m.contact;
  for (const MaterialRangeError& e :
       {check("density", m.density, true), check("kn", c.kn, true), check("kt", c.kt, false), check("mu", c.mu, false),
        check("gamma_n", c.gamma_n, false), check("gamma_t", c.gamma_t, false)})
    if (e) return e;
  return {};
}

ContactParams combine(const ContactParams& a, const ContactParams& b) {
  ContactParams c;
  // Series combination normalised so that combine(x, x) == x.
  c.kn = series(a.kn, b.kn);
  c.kt = series(a.kt, b.kt);
  c.mu = std::min(a.mu, b.mu);
  c.gamma_n = 0.5 * (a.gamma_n + b.gamma_n);
  c.gamma_t = 0.5 * (a.gamma_t + b.gamma_t);
  return c;
}

PairTable::PairTable(const std::vector<Material>& materials)
    : count_(static_cast<unsigned>(materials.size())), table_(materials.size() * materials.size()) {
  for (unsigned a = 0; a < count_; ++a)
    for (unsigned b = 0; b < count_; ++b)
      table_[a * count_ + b] = (a == b) ? materials[a].contact : combine(materials[a].contact, materials[b].contact);
}

}  // namespace polydem
