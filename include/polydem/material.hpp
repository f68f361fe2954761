#pragma once
// Material and contact parameters (the paper's table, model.md §5). SI units:
// per unit thickness, so a "stiffness" k_n is a force per unit thickness per unit overlap
// length, i.e. a pressure (Pa), and a mass is kg/m.
#include <string>
#include <vector>

namespace polydem {

/// Parameters of the contact law between two grains (Eqs. 1, 2 and 5).
struct ContactParams {
  double kn = 160e6;      ///< normal stiffness k_n [Pa]
  double kt = 0.33 * 160e6;  ///< tangential stiffness k_t [Pa]
  double mu = 0.25;       ///< Coulomb friction coefficient
  double gamma_n = 0.0;   ///< normal damping rate gamma_n [1/s] (t_r = 1/gamma_n)
  double gamma_t = 0.0;   ///< tangential damping rate gamma_t [1/s]
};

struct Material {
  std::string name = "default";
  double density = 2600.0;  ///< [kg/m^3]; mass per unit thickness = density * area
  ContactParams contact;
};

/// The first parameter of m outside its range, as {key, reason} ("kn", "must be > 0 and
/// finite (got -1)"), or {} when all are in range: density and k_n positive, k_t, mu and
/// the damping rates at least zero, all finite (the ranges the scene file enforces).
/// World refuses such a material, and a checkpoint names the key.
struct MaterialRangeError {
  std::string key, reason;
  explicit operator bool() const { return !key.empty(); }
};
MaterialRangeError material_range_error(const Material& m);

/// Contact parameters of a pair of materials. Same material: its own parameters.
/// Different materials: stiffnesses combine in series (two springs meeting at the
/// contact), friction takes the smaller value (the weaker surface slips first) and
/// damping rates the arithmetic mean. The rule is symmetric in (a, b).
ContactParams combine(const ContactParams& a, const ContactParams& b);

/// Dense table of pair parameters, indexed [a * count + b].
class PairTable {
 public:
  PairTable() = default;
  explicit PairTable(const std::vector<Material>& materials);
  /// The table as a value (its entries' address and count), for loops that keep it in
  /// registers (World::contacts_stage: a reference to the table is reloaded after every
  /// byte store). The one place where an entry's index is formed.
  struct View {
    const ContactParams* entries;
    unsigned count;
    const ContactParams& operator()(unsigned a, unsigned b) const { return entries[a * count + b]; }
  };
  View view() const { return {table_.data(), count_}; }
  const ContactParams& operator()(unsigned a, unsigned b) const { return view()(a, b); }
  unsigned count() const { return count_; }

 private:
  unsigned count_ = 0;
  std::vector<ContactParams> table_;
};

}  // namespace polydem
