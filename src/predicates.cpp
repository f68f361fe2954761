#include "polydem/predicates.hpp"

#include <cmath>

namespace polydem {
namespace {

int sign_of(double v) { return (v > 0.0) - (v < 0.0); }

// Error-free transformations: a + b = s + e and a * b = p + e exactly (Knuth's two-sum,
// which needs no ordering of |a| and |b|; the product error from a fused multiply-add).
void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a, av = s - bv;
  e = (a - av) + (b - bv);
}
void two_prod(double a, double b, double& p, double& e) {
  p = a * b;
  e = std::fma(a, b, -p);
}

// Exact sign of a sum of doubles: each term is added to a growing expansion (Shewchuk's
// Grow-Expansion), whose components stay non-overlapping and ordered by magnitude, so
// the sign of the sum is the sign of the largest nonzero component, the last one.
int exact_sign_of_sum(const double* t, int n) {
  double e[16];
  int len = 0;
  for (int k = 0; k < n; ++k) {
    double q = t[k];
    for (int i = 0; i < len; ++i) {
      double s, err;
      two_sum(q, e[i], s, err);
      e[i] = err;
      q = s;
    }
    e[len++] = q;
  }
  for (int i = len; i-- > 0;)
    if (e[i] != 0.0) return sign_of(e[i]);
  return 0;
}

}  // namespace

namespace detail {

int orient_sign_exact(Vec2 a, Vec2 b, Vec2 c) {
  // Exact: (ax - cx)(by - cy) - (ay - cy)(bx - cx) expanded in the input coordinates
  // (the cx*cy terms cancel): ax by - ax cy - cx by - ay bx + ay cx + cy bx.
  double t[12];
  two_prod(a.x, b.y, t[0], t[1]);
  two_prod(-a.x, c.y, t[2], t[3]);
  two_prod(-c.x, b.y, t[4], t[5]);
  two_prod(-a.y, b.x, t[6], t[7]);
  two_prod(a.y, c.x, t[8], t[9]);
  two_prod(c.y, b.x, t[10], t[11]);
  return exact_sign_of_sum(t, 12);
}

}  // namespace detail

}  // namespace polydem
