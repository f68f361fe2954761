#pragma once
// The contact law: from the overlap geometry and the relative motion of two grains to
// the force on grain i (grain j receives the opposite force at the same point).
// Eqs. (1), (2), (3) and (5) of the reference paper; model.md §2.
//
// The law is an interface: its parameters (ContactParams, per material pair) live apart
// from the per-contact state (ContactHistory), so another tangential law (e.g. one
// without the ratcheting of the incremental spring, McNamara et al., PRE 77, 031304)
// can be added without touching the step.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "polydem/material.hpp"
#include "polydem/overlap.hpp"
#include "polydem/vec2.hpp"

namespace polydem {

/// Per-contact state, keyed by the grain-id pair, born with the contact and dropped at
/// separation. dx_t is the elastic tangential displacement of Eq. (2), a scalar along
/// the contact tangent t = perp(n): because it is measured in the contact frame it
/// rotates with the contact line, which makes the law objective.
struct ContactHistory {
  double dx_t = 0.0;
  /// Viscous forces of the previous step (Eq. 5) along n and t, from the damping stage
  /// (damping.hpp). The Coulomb cap uses the normal one; outputs report both.
  double fn_visc = 0.0;
  double ft_visc = 0.0;
};

struct ContactInput {
  const Overlap* overlap = nullptr;  ///< geometry: normal n (from j to i), depth dx_n, centroid
  Vec2 rel_velocity;                 ///< velocity of i's material point minus j's, at the centroid (Eq. 3)
  double dt = 0.0;
};

/// The law computes the elastic force of Eq. (1) with the Coulomb limit of Eq. (2).
/// The viscous force of Eq. (5) is integrated by the damping stage (damping.hpp), which
/// is unconditionally stable; the law only reports the previous step's value.
struct ContactResult {
  Vec2 force;            ///< elastic force on i
  double fn = 0.0;       ///< elastic normal force k_n dx_n (>= 0)
  double ft = 0.0;       ///< elastic tangential force along t (signed)
  double fn_visc = 0.0;  ///< viscous normal force along n of the previous step
  double ft_visc = 0.0;  ///< viscous tangential force along t of the previous step
  bool sliding = false;  ///< the Coulomb limit was reached in this step
  double energy_normal = 0.0;      ///< elastic energy stored in the normal spring [J/m]
  double energy_tangential = 0.0;  ///< elastic energy stored in the tangential spring [J/m]
  double friction_loss = 0.0;      ///< energy dissipated by Coulomb slip in this step [J/m]
};

class ContactLaw {
 public:
  virtual ~ContactLaw() = default;
  virtual std::string name() const = 0;
  /// Computes the force and advances the history by one time step.
  virtual void compute(const ContactInput& in, const ContactParams& p, ContactHistory& h,
                       ContactResult& out) const = 0;
};

/// The paper's law: linear normal spring on the overlap length, incremental tangential
/// spring with a Coulomb cap.
class CoulombSpringLaw final : public ContactLaw {
 public:
  std::string name() const override { return "coulomb-spring"; }
  /// Defined here so that the contacts stage, which calls it through this (final) type,
  /// can inline it (World::contacts_stage).
  void compute(const ContactInput& in, const ContactParams& p, ContactHistory& h,
               ContactResult& out) const override {
    const Overlap& g = *in.overlap;
    const Vec2 n = g.normal;
    const Vec2 t = perp(n);
    const double vt = dot(in.rel_velocity, t);

    // Eq. (1), normal part: f_n = k_n dx_n with dx_n = overlap area / contact length.
    const double fn = p.kn * g.depth;
    // The Coulomb limit bounds the tangential force by mu times the normal force the
    // contact actually transmits, elastic plus viscous (clipped at zero; the viscous part
    // is the previous step's, from the damping stage). With the elastic part alone, a
    // rocking or bouncing contact, whose viscous normal force averages below zero, would
    // transmit more friction than mu times its mean normal force (a block on an incline
    // would slide too slowly). The paper's Eq. (2) leaves f_n unqualified; LAMMPS'
    // granular models make the same choice. docs/physics.md.
    const double fn_total = std::max(0.0, fn + h.fn_visc);

    // Eq. (2): the tangential spring accumulates v_t dt while it sticks. The force on i
    // opposes i's sliding relative to j, hence the minus sign with our v_c = v_i - v_j.
    // At the Coulomb limit |k_t dx_t| = mu f_n the contact slides and dx_t is reset to the
    // capped value, so |f_t| never exceeds mu f_n.
    const double trial = h.dx_t + vt * in.dt;
    const double cap = (p.kt > 0.0) ? p.mu * fn_total / p.kt : 0.0;
    // (Written as selects, not a branch, for the compiler to form without one: which
    // contacts slide follows no pattern a branch predicts.)
    const double magnitude = std::fabs(trial);
    const bool slides = magnitude > cap;
    const double dx_t = slides ? std::copysign(cap, trial) : trial;
    out.sliding = slides;
    // Energy dissipated by the slip of this step: the capped force times the slip length.
    out.friction_loss = slides ? p.kt * cap * (magnitude - cap) : 0.0;
    h.dx_t = dx_t;
    const double ft = -p.kt * dx_t;

    out.fn = fn;
    out.ft = ft;
    out.fn_visc = h.fn_visc;
    out.ft_visc = h.ft_visc;
    out.force = n * fn + t * ft;
    out.energy_normal = 0.5 * p.kn * g.depth * g.depth;
    out.energy_tangential = 0.5 * p.kt * dx_t * dx_t;
  }
};

/// Law by name ("coulomb-spring"); throws std::invalid_argument for an unknown name.
std::unique_ptr<ContactLaw> make_contact_law(const std::string& name);

}  // namespace polydem
