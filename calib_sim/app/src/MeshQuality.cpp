// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/simapp/MeshQuality.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

namespace parachute::simapp {

FoldDetector::FoldDetector(const std::vector<std::array<int, 3>>& triangles, double fold_angle_rad)
    : tri_(triangles), sharp_count_(triangles.size(), 0), cos_fold_(std::cos(fold_angle_rad)) {
  std::map<std::pair<int, int>, std::pair<int, int>> first;  // edge -> (triangle, opposite node)
  int max_node = -1;
  for (std::size_t t = 0; t < tri_.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = tri_[t][static_cast<std::size_t>(k)], b = tri_[t][static_cast<std::size_t>((k + 1) % 3)];
      const int opposite = tri_[t][static_cast<std::size_t>((k + 2) % 3)];
      max_node = std::max({max_node, a, b, opposite});
      const auto key = std::minmax(a, b);
      const auto it = first.find(key);
      if (it == first.end()) {
        first.emplace(key, std::make_pair(static_cast<int>(t), opposite));
      } else {
        edges_.push_back({a, b, it->second.first, static_cast<int>(t), it->second.second, opposite});
      }
    }
  }
  valence_.assign(static_cast<std::size_t>(max_node + 1), 0);
  link_sharp_.assign(valence_.size(), 0);
  for (const auto& t : tri_) {
    for (int v : t) ++valence_[static_cast<std::size_t>(v)];
  }
}

MeshQuality FoldDetector::check(const double* x, const double* y, const double* z) {
  MeshQuality q;
  std::fill(sharp_count_.begin(), sharp_count_.end(), 0);
  std::fill(link_sharp_.begin(), link_sharp_.end(), 0);
  auto normal = [&](int t) {
    const auto& r = tri_[static_cast<std::size_t>(t)];
    const double ux = x[r[1]] - x[r[0]], uy = y[r[1]] - y[r[0]], uz = z[r[1]] - z[r[0]];
    const double vx = x[r[2]] - x[r[0]], vy = y[r[2]] - y[r[0]], vz = z[r[2]] - z[r[0]];
    return std::array<double, 3>{uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
  };
  double min_cos = 1.0;
  for (const Edge& e : edges_) {
    const auto n1 = normal(e.t1), n2 = normal(e.t2);
    const double l1 = std::sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
    const double l2 = std::sqrt(n2[0] * n2[0] + n2[1] * n2[1] + n2[2] * n2[2]);
    if (!(l1 > 0.0) || !(l2 > 0.0)) {
      sharp_count_[static_cast<std::size_t>(l1 > 0.0 ? e.t2 : e.t1)] = 3;
      continue;
    }
    const double c = (n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2]) / (l1 * l2);
    min_cos = std::min(min_cos, c);
    if (c < cos_fold_) {
      ++q.sharp_edges;
      ++sharp_count_[static_cast<std::size_t>(e.t1)];
      ++sharp_count_[static_cast<std::size_t>(e.t2)];
      ++link_sharp_[static_cast<std::size_t>(e.c)];
      ++link_sharp_[static_cast<std::size_t>(e.d)];
    }
  }
  for (int s : sharp_count_) q.inverted_triangles += s >= 3 ? 1 : 0;
  for (std::size_t v = 0; v < valence_.size(); ++v) {
    if (valence_[v] >= 3 && link_sharp_[v] >= valence_[v] - 1) q.inverted_triangles += valence_[v];
  }
  q.max_dihedral_deg = std::acos(std::clamp(min_cos, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
  return q;
}

std::string describeWallCrossing(std::span<const double> x, std::span<const double> y, std::span<const double> z,
                                 bool walls_y, double ny, double nz) {
  std::size_t count = 0, worst = 0;
  double worst_depth = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double depth = std::max(-0.5 - z[i], z[i] - (nz - 0.5));
    if (walls_y) depth = std::max({depth, -0.5 - y[i], y[i] - (ny - 0.5)});
    if (depth >= 0.0) {
      if (count == 0 || depth > worst_depth) worst = i, worst_depth = depth;
      ++count;
    }
  }
  if (count == 0) return {};
  char buf[200];
  std::snprintf(buf, sizeof buf,
                "%zu membrane node(s) crossed a wall; node %zu furthest, %.3g lattice units beyond it at "
                "(x, y, z) = (%.2f, %.2f, %.2f)",
                count, worst, worst_depth, x[worst], y[worst], z[worst]);
  return buf;
}


// ---------------------------------------------------------------------------------------------

namespace {
constexpr std::size_t kBuckets = 4096;  // spatial hash size; collisions only add candidates
std::size_t bucketOf(long i, long j, long k) noexcept {
  const auto h = static_cast<unsigned long>(i) * 73856093UL ^ static_cast<unsigned long>(j) * 19349663UL ^
                 static_cast<unsigned long>(k) * 83492791UL;
  return h % kBuckets;
}
}  // namespace

SelfApproach::SelfApproach(const std::vector<std::array<int, 3>>& triangles, std::size_t node_count,
                           double search_radius, int exclusion_rings)
    : radius_(search_radius), bucket_start_(kBuckets + 1, 0), bucket_nodes_(node_count), bucket_of_(node_count) {
  if (!(search_radius > 0.0)) throw std::invalid_argument("SelfApproach: search radius must be positive");
  if (exclusion_rings < 1) throw std::invalid_argument("SelfApproach: exclusion_rings must be >= 1");
  std::vector<std::vector<int>> adjacent(node_count);
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::size_t>(t[static_cast<std::size_t>(k)]);
      if (a >= node_count) throw std::invalid_argument("SelfApproach: a triangle names node " + std::to_string(a));
      adjacent[a].push_back(t[static_cast<std::size_t>((k + 1) % 3)]);
      adjacent[a].push_back(t[static_cast<std::size_t>((k + 2) % 3)]);
    }
  }
  // Breadth-first rings around each node.
  near_start_.reserve(node_count + 1);
  near_start_.push_back(0);
  std::vector<int> seen, front, next;
  for (std::size_t s = 0; s < node_count; ++s) {
    seen.assign(1, static_cast<int>(s));
    front = seen;
    for (int ring = 0; ring < exclusion_rings; ++ring) {
      next.clear();
      for (int v : front) {
        for (int w : adjacent[static_cast<std::size_t>(v)]) {
          if (std::find(seen.begin(), seen.end(), w) == seen.end()) {
            seen.push_back(w);
            next.push_back(w);
          }
        }
      }
      front.swap(next);
    }
    std::sort(seen.begin(), seen.end());
    near_.insert(near_.end(), seen.begin(), seen.end());
    near_start_.push_back(static_cast<int>(near_.size()));
  }
}

bool SelfApproach::excluded(int a, int b) const noexcept {
  const auto first = near_.begin() + near_start_[static_cast<std::size_t>(a)];
  const auto last = near_.begin() + near_start_[static_cast<std::size_t>(a) + 1];
  return std::binary_search(first, last, b);
}

SelfGap SelfApproach::measure(const double* x, const double* y, const double* z) {
  const std::size_t n = bucket_of_.size();
  const auto cell = [&](double v) { return static_cast<long>(std::floor(v / radius_)); };
  // Counting sort of the nodes by bucket.
  std::fill(bucket_start_.begin(), bucket_start_.end(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    bucket_of_[i] = static_cast<int>(bucketOf(cell(x[i]), cell(y[i]), cell(z[i])));
    ++bucket_start_[static_cast<std::size_t>(bucket_of_[i]) + 1];
  }
  for (std::size_t b = 0; b < kBuckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  // bucket_nodes_ filled through a running cursor kept in bucket_start_ shifted by one bucket.
  for (std::size_t i = 0; i < n; ++i) {
    bucket_nodes_[static_cast<std::size_t>(bucket_start_[static_cast<std::size_t>(bucket_of_[i])]++)] = static_cast<int>(i);
  }
  for (std::size_t b = kBuckets; b > 0; --b) bucket_start_[b] = bucket_start_[b - 1];
  bucket_start_[0] = 0;

  SelfGap gap;
  gap.search_radius = radius_;
  double best2 = radius_ * radius_;
  for (std::size_t i = 0; i < n; ++i) {
    const long ci = cell(x[i]), cj = cell(y[i]), ck = cell(z[i]);
    for (long di = -1; di <= 1; ++di) {
      for (long dj = -1; dj <= 1; ++dj) {
        for (long dk = -1; dk <= 1; ++dk) {
          const std::size_t b = bucketOf(ci + di, cj + dj, ck + dk);
          for (int m = bucket_start_[b]; m < bucket_start_[b + 1]; ++m) {
            const int j = bucket_nodes_[static_cast<std::size_t>(m)];
            if (j <= static_cast<int>(i)) continue;  // each pair once (and hash collisions twice at most)
            const double ex = x[j] - x[i], ey = y[j] - y[i], ez = z[j] - z[i];
            const double d2 = ex * ex + ey * ey + ez * ez;
            if (d2 < best2 && !excluded(static_cast<int>(i), j)) {
              best2 = d2;
              gap = {true, std::sqrt(d2), static_cast<int>(i), j, radius_};
            }
          }
        }
      }
    }
  }
  return gap;
}

nlohmann::json selfGapRecord(const SelfGap& gap, double dx_um) {
  const double d = gap.cappedDistance();
  return {{"lattice_units", d},
          {"um", d * dx_um},
          {"capped", !gap.found},
          {"nodes", gap.found ? nlohmann::json::array({gap.node_a, gap.node_b}) : nlohmann::json()},
          {"searched_to_lattice_units", gap.search_radius}};
}

}  // namespace parachute::simapp
