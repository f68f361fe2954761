#include "polydem/contact_law.hpp"

#include <stdexcept>

namespace polydem {

std::unique_ptr<ContactLaw> make_contact_law(const std::string& name) {
  if (name == "coulomb-spring") return std::make_unique<CoulombSpringLaw>();
  throw std::invalid_argument("unknown contact law '" + name + "' (known: coulomb-spring)");
}

}  // namespace polydem
