// SPDX-License-Identifier: MIT
#include "metrics/coordination.hpp"

#include <limits>

#include <algorithm>
#include <stdexcept>
#include <string>

namespace polyell::metrics {

namespace {

std::vector<double> histogram_of(const std::vector<int>& z, const std::vector<char>& use) {
  int zmax = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (use[i]) {
      zmax = std::max(zmax, z[i]);
      ++count;
    }
  std::vector<double> h(static_cast<std::size_t>(zmax) + 1, 0.0);
  if (count == 0) return h;
  for (std::size_t i = 0; i < z.size(); ++i)
    if (use[i]) h[static_cast<std::size_t>(z[i])] += 1.0 / static_cast<double>(count);
  return h;
}

}  // namespace

Coordination coordination_number(std::size_t n, const ContactList& contacts_in,
                                 const CoordinationOptions& opt) {
  if (opt.min_contacts < 1)
    throw std::invalid_argument("min_contacts must be >= 1, got " +
                                std::to_string(opt.min_contacts));
  if (!opt.include.empty() && opt.include.size() != n)
    throw std::invalid_argument("include must have one entry per particle (" + std::to_string(n) +
                                "), got " + std::to_string(opt.include.size()));
  ContactList contacts = contacts_in;
  validate_contacts(contacts, n);
  const std::size_t m = contacts.size();
  std::vector<char> active(m, 1);
  if (opt.force_threshold >= 0.0) {
    if (!contacts.has_forces())
      throw std::invalid_argument("force_threshold >= 0 needs contact forces, got none");
    for (std::size_t c = 0; c < m; ++c) active[c] = norm(contacts.force[c]) > opt.force_threshold;
  }

  Coordination r;
  r.contacts.assign(n, 0);
  r.wall_contacts.assign(n, 0);
  // Adjacency (CSR) of particle contacts, for the rattler cascade.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t c = 0; c < m; ++c) {
    if (!active[c]) continue;
    const auto i = static_cast<std::size_t>(contacts.i[c]);
    if (contacts.j[c] < 0) {
      ++r.wall_contacts[i];
      continue;
    }
    const auto j = static_cast<std::size_t>(contacts.j[c]);
    ++r.contacts[i];
    ++r.contacts[j];
  }
  for (std::size_t i = 0; i < n; ++i)
    start[i + 1] = start[i] + static_cast<std::size_t>(r.contacts[i]);
  std::vector<std::size_t> adj(start[n]), fill(start.begin(), start.end() - 1);
  for (std::size_t c = 0; c < m; ++c) {
    if (!active[c] || contacts.j[c] < 0) continue;
    const auto i = static_cast<std::size_t>(contacts.i[c]);
    const auto j = static_cast<std::size_t>(contacts.j[c]);
    adj[fill[i]++] = j;
    adj[fill[j]++] = i;
  }

  // Rattler cascade: a work list of particles whose support fell below the rule.
  std::vector<int> support(n);
  r.rattler.assign(n, 0);
  std::vector<std::size_t> work;
  for (std::size_t i = 0; i < n; ++i) {
    support[i] = r.contacts[i] + r.wall_contacts[i];
    if (support[i] < opt.min_contacts) {
      r.rattler[i] = 1;
      work.push_back(i);
    }
  }
  while (!work.empty()) {
    const std::size_t i = work.back();
    work.pop_back();
    for (std::size_t k = start[i]; k < start[i + 1]; ++k) {
      const std::size_t j = adj[k];
      if (r.rattler[j]) continue;
      if (--support[j] < opt.min_contacts) {
        r.rattler[j] = 1;
        work.push_back(j);
      }
    }
  }
  r.contacts_backbone.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (r.rattler[i]) continue;
    for (std::size_t k = start[i]; k < start[i + 1]; ++k)
      r.contacts_backbone[i] += !r.rattler[adj[k]];
  }

  std::vector<char> counted(n, 1), backbone(n, 0);
  if (!opt.include.empty()) counted = opt.include;
  double sum = 0.0, sum_b = 0.0;
  std::size_t nb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!counted[i]) continue;
    ++r.counted;
    sum += r.contacts[i];
    if (r.rattler[i]) {
      ++r.rattlers;
    } else {
      backbone[i] = 1;
      sum_b += r.contacts_backbone[i];
      ++nb;
    }
  }
  if (r.counted == 0) throw std::invalid_argument("no particle is counted (include selects none)");
  r.mean = sum / static_cast<double>(r.counted);
  // No rigid backbone (every counted particle a rattler): no backbone Z to report, not 0.
  r.mean_without_rattlers = nb ? sum_b / static_cast<double>(nb) : std::numeric_limits<double>::quiet_NaN();
  r.histogram = histogram_of(r.contacts, counted);
  r.histogram_without_rattlers = histogram_of(r.contacts_backbone, backbone);
  return r;
}

}  // namespace polyell::metrics
