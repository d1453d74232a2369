// SPDX-License-Identifier: MIT
// Coordination number from a contact list, walls excluded, with and without rattlers.
//   Z_i           = number of particle-particle contacts of particle i (j >= 0); walls do
//                   not count toward Z;
//   mean Z        = mean of Z_i over the counted particles (all, or those in `include`);
//   rattlers      = removed iteratively: a particle with fewer than `min_contacts` contacts
//                   (particle contacts to particles still present, plus wall contacts, which
//                   hold a particle in place) is removed, which lowers its neighbours' counts,
//                   until no count changes. min_contacts = d + 1 = 4 is the frictionless
//                   (isostatic, MC) rule; for frictional DEM packings use 2 (Agnolin & Roux,
//                   PRE 76, 061302, 2007: a frictional particle needs >= 2 contacts);
//   mean Z (no rattlers) = mean over the counted non-rattlers of their contacts to other
//                   non-rattlers (the backbone's coordination, as in Silbert et al.).
// With forces, contacts with |f| <= force_threshold are dropped first (threshold < 0 keeps
// all), so "contact" can mean "force-carrying contact".
#pragma once

#include <vector>

#include "metrics/packing.hpp"

namespace polyell::metrics {

struct CoordinationOptions {
  int min_contacts = 4;           // rattler rule, >= 1
  double force_threshold = -1.0;  // N; < 0: keep every contact
  std::vector<char> include;      // size n or empty (all particles counted)
};

struct Coordination {
  std::vector<int> contacts;              // Z_i per particle (particle contacts, all of them)
  std::vector<int> wall_contacts;         // per particle
  std::vector<char> rattler;              // 1 when removed by the rattler rule
  std::vector<int> contacts_backbone;     // contacts to non-rattlers (0 for rattlers)
  double mean = 0.0;                      // mean Z over counted particles
  double mean_without_rattlers = 0.0;     // mean backbone Z over counted non-rattlers; NaN
                                          // when all are rattlers (no rigid backbone)
  std::size_t counted = 0, rattlers = 0;  // rattlers among the counted particles
  std::vector<double> histogram;          // fraction of counted particles with Z = k, k = 0..max
  std::vector<double> histogram_without_rattlers;  // same, backbone Z over non-rattlers
};

/// n particles; contacts validated (validate_contacts) by the caller or here.
Coordination coordination_number(std::size_t n, const ContactList& contacts,
                                 const CoordinationOptions& options = {});

}  // namespace polyell::metrics
