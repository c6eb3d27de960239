// SPDX-License-Identifier: GPL-3.0-or-later
#include <parachute/membrane/MembraneModel.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace parachute::membrane {
namespace {

// Work below this many triangles stays on the calling thread (threads cost more than they save).
constexpr std::size_t kParallelTriangles = 2000;

struct V3 {
  double x, y, z;
};
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 load(const double* x, const double* y, const double* z, int i) { return {x[i], y[i], z[i]}; }
inline void store(double* out, V3 v) {
  out[0] = v.x;
  out[1] = v.y;
  out[2] = v.z;
}
inline void addTo(double* out, V3 v) {
  out[0] += v.x;
  out[1] += v.y;
  out[2] += v.z;
}
// Keeps a triangle's cross(b - a, c - a) (2 A n) and its length in tn[0..3] for step 5 of the
// force evaluation; returns the length (twice the area).
inline double keepNormal(double* tn, V3 a, V3 b, V3 c) {
  const V3 nv = cross(b - a, c - a);
  const double len = std::sqrt(dot(nv, nv));
  store(tn, nv);
  tn[3] = len;
  return len;
}

// Strain energy density W(I1, I2) per reference area and its partial derivatives.
struct LawValue {
  double w, w1, w2;
};
inline LawValue evaluateLaw(const MembraneParameters& p, double i1, double i2) {
  const double gs = p.shear_modulus;
  if (p.law == ElasticLaw::skalak) {
    const double c = p.area_dilation_ratio;
    return {0.25 * gs * (i1 * i1 + 2.0 * i1 - 2.0 * i2 + c * i2 * i2), 0.5 * gs * (i1 + 1.0),
            0.5 * gs * (c * i2 - 1.0)};
  }
  const double j2 = i2 + 1.0;  // (λ1 λ2)²
  return {0.5 * gs * (i1 - 1.0 + 1.0 / j2), 0.5 * gs, -0.5 * gs / (j2 * j2)};
}

// Geometry of an interior edge a-b with wings c (triangle a, b, c) and d (triangle b, a, d):
// signed dihedral angle (> 0 where convex), length, and the gradients of both.
// theta = atan2(sin_r, cos_r): sin_r and cos_r are r sin theta and r cos theta with r > 0.
// Angle = false sets theta to 0 (the dihedral schemes need only sin_r and cos_r: no atan2).
struct EdgeGeometry {
  double theta, length;
  double sin_r, cos_r;
  V3 gtheta[4];  // d theta / d(a, b, c, d)
  V3 glength_b;  // d l / d b  (= -d l / d a)
};
template <bool Angle = true>
inline EdgeGeometry edgeGeometry(V3 a, V3 b, V3 c, V3 d) {
  EdgeGeometry g;
  const V3 e = b - a;
  const V3 n1 = cross(e, c - a);
  const V3 n2 = cross(a - b, d - b);
  const double l2 = dot(e, e);
  const double l = std::sqrt(l2);
  const double n1n = dot(n1, n1), n2n = dot(n2, n2);
  g.length = l;
  g.sin_r = dot(cross(n1, n2), e) / l;
  g.cos_r = dot(n1, n2);
  if constexpr (Angle)
    g.theta = std::atan2(g.sin_r, g.cos_r);
  else
    g.theta = 0.0;
  const V3 gc = (-l / n1n) * n1;
  const V3 gd = (-l / n2n) * n2;
  const double sc = dot(c - a, e) / l2;
  const double sd = dot(d - a, e) / l2;
  g.gtheta[2] = gc;
  g.gtheta[3] = gd;
  g.gtheta[0] = (-(1.0 - sc)) * gc + (-(1.0 - sd)) * gd;
  g.gtheta[1] = (-sc) * gc + (-sd) * gd;
  g.glength_b = (1.0 / l) * e;
  return g;
}

// kd of the dihedral scheme from the Helfrich kb: on an even triangulation of a sphere every
// normal turns by θ = l / (√3 R) across an edge, so Σ (1 - cos θ) → 4π/√3 and kd = 2√3 kb gives
// the Helfrich sphere energy 8π kb.
inline double dihedralModulus(double kb) { return 2.0 * std::sqrt(3.0) * kb; }
// Edge energy per kd and its derivative in θ: 1 - cos θ (Kantor-Nelson) or 2 tan²(θ/2).
// The tangent form's stiffness E'' = (1 + 3t²)(1 + t²), t = tan(θ/2), diverges as θ → π,
// which an explicit time step cannot follow; beyond |θ| = 2π/3 (E'' = 40, about 30 G_s per
// node at the shipped mesh, well below the area modulus 201 G_s that sets the time step) it
// continues as its second-order Taylor polynomial: still unbounded, stiffness capped.
constexpr double kTanSwitch = 2.0943951023931957;  // 2π/3: t = √3
constexpr double kTanE = 6.0, kTanE1 = 13.856406460551018, kTanE2 = 40.0;  // E, E', E'' there
inline double edgeBendingEnergy(BendingScheme s, double theta) {
  if (s == BendingScheme::dihedral) return 1.0 - std::cos(theta);
  const double a = std::abs(theta);
  if (a <= kTanSwitch) {
    const double t = std::tan(0.5 * a);
    return 2.0 * t * t;
  }
  const double d = a - kTanSwitch;
  return kTanE + kTanE1 * d + 0.5 * kTanE2 * d * d;
}
inline double edgeBendingDerivative(BendingScheme s, double theta) {
  if (s == BendingScheme::dihedral) return std::sin(theta);
  const double a = std::abs(theta);
  double g;
  if (a <= kTanSwitch) {
    const double t = std::tan(0.5 * a);
    g = 2.0 * t * (1.0 + t * t);
  } else {
    g = kTanE1 + kTanE2 * (a - kTanSwitch);
  }
  return theta < 0.0 ? -g : g;
}
// edgeBendingDerivative(s, atan2(sin_r, cos_r)) without the atan2 and the tan where it can:
// sin θ = sin_r / r and tan(|θ|/2) = |sin_r| / (r + cos_r) (or (r - cos_r) / |sin_r| when
// cos_r < 0, the well-conditioned form), r = |(cos_r, sin_r)|. The same function; the two
// evaluations differ by rounding only (a few ulp). Beyond |θ| = 2π/3 (rare) it takes the
// angle as edgeBendingDerivative does, bit for bit.
inline double edgeBendingDerivativeSinCos(BendingScheme s, double sin_r, double cos_r) {
  const double r = std::sqrt(cos_r * cos_r + sin_r * sin_r);
  if (r == 0.0) return 0.0;  // atan2(0, 0) = 0; NaN goes on as NaN
  if (s == BendingScheme::dihedral) return sin_r / r;
  const double ay = std::abs(sin_r);
  const double t = cos_r >= 0.0 ? ay / (r + cos_r) : (r - cos_r) / ay;
  constexpr double kTanAtSwitch = 1.7320508075688772;  // tan(kTanSwitch / 2) = √3
  if (!(t <= kTanAtSwitch)) return edgeBendingDerivative(s, std::atan2(sin_r, cos_r));
  const double g = 2.0 * t * (1.0 + t * t);
  return std::signbit(sin_r) ? -g : g;  // the sign of atan2(sin_r, cos_r)
}
// Signed dihedral angle of the interior edge a-b with wings c (triangle a, b, c) and d
// (triangle b, a, d), > 0 where convex; 0 for a degenerate edge. Same as edgeGeometry().theta.
inline double signedDihedral(V3 a, V3 b, V3 c, V3 d) {
  const V3 ev = b - a;
  const V3 n1 = cross(ev, c - a), n2 = cross(a - b, d - b);
  const double l = std::sqrt(dot(ev, ev));
  return l > 0.0 ? std::atan2(dot(cross(n1, n2), ev) / l, dot(n1, n2)) : 0.0;
}
inline double triangleArea(V3 a, V3 b, V3 c) {
  const V3 n = cross(b - a, c - a);
  return 0.5 * std::sqrt(dot(n, n));
}

std::string describeParameter(const char* name, double v, const char* rule) {
  std::ostringstream s;
  s << "MembraneModel: " << name << " " << v << " " << rule;
  return s.str();
}

}  // namespace

bool MembraneHealth::ok(double max_relative_drift) const noexcept {
  return finite && inverted_triangles == 0 && std::abs(volume_drift) <= max_relative_drift &&
         std::abs(area_drift) <= max_relative_drift;
}

MembraneModel::MembraneModel(const TriangleMesh& reference, MembraneParameters p)
    : params_(p), reference_(reference) {
  const auto& m = reference_;
  node_count_ = m.nodeCount();
  if (node_count_ < 3 || m.triangles.empty()) {
    throw std::invalid_argument("MembraneModel: reference mesh has " + std::to_string(node_count_) +
                                " nodes and " + std::to_string(m.triangles.size()) +
                                " triangles; needs at least 3 and 1");
  }
  if (m.y.size() != node_count_ || m.z.size() != node_count_) {
    throw std::invalid_argument("MembraneModel: reference mesh x, y, z sizes differ (" +
                                std::to_string(m.x.size()) + ", " + std::to_string(m.y.size()) +
                                ", " + std::to_string(m.z.size()) + ")");
  }
  if (!(p.shear_modulus > 0.0) || !std::isfinite(p.shear_modulus))
    throw std::invalid_argument(describeParameter("shear_modulus", p.shear_modulus, "must be > 0"));
  if (!(p.area_dilation_ratio >= 0.0) || !std::isfinite(p.area_dilation_ratio))
    throw std::invalid_argument(
        describeParameter("area_dilation_ratio", p.area_dilation_ratio, "must be >= 0"));
  if (!(p.bending_modulus >= 0.0) || !std::isfinite(p.bending_modulus))
    throw std::invalid_argument(describeParameter("bending_modulus", p.bending_modulus, "must be >= 0"));
  if (p.bending_scheme != BendingScheme::julicher && p.spontaneous_curvature != 0.0)
    throw std::invalid_argument(describeParameter("spontaneous_curvature", p.spontaneous_curvature,
                                                  "must be 0 with the dihedral bending scheme"));
  if (!std::isfinite(p.spontaneous_curvature))
    throw std::invalid_argument(
        describeParameter("spontaneous_curvature", p.spontaneous_curvature, "must be finite"));
  if (!(p.volume_modulus >= 0.0) || !std::isfinite(p.volume_modulus))
    throw std::invalid_argument(describeParameter("volume_modulus", p.volume_modulus, "must be >= 0"));
  if (!(p.global_area_modulus >= 0.0) || !std::isfinite(p.global_area_modulus))
    throw std::invalid_argument(
        describeParameter("global_area_modulus", p.global_area_modulus, "must be >= 0"));

  const double* X = m.x.data();
  const double* Y = m.y.data();
  const double* Z = m.z.data();
  for (std::size_t i = 0; i < node_count_; ++i) {
    if (!std::isfinite(X[i]) || !std::isfinite(Y[i]) || !std::isfinite(Z[i]))
      throw std::invalid_argument("MembraneModel: reference node " + std::to_string(i) +
                                  " has a non-finite coordinate");
  }

  tri_ = m.triangles;
  const std::size_t nt = tri_.size();
  ref_.resize(nt);
  const int n = static_cast<int>(node_count_);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tr = tri_[t];
    for (int k = 0; k < 3; ++k) {
      if (tr[k] < 0 || tr[k] >= n)
        throw std::invalid_argument("MembraneModel: triangle " + std::to_string(t) + " has node index " +
                                    std::to_string(tr[k]) + " outside [0, " + std::to_string(n) + ")");
    }
    if (tr[0] == tr[1] || tr[1] == tr[2] || tr[0] == tr[2])
      throw std::invalid_argument("MembraneModel: triangle " + std::to_string(t) + " repeats a node");
    const V3 a = load(X, Y, Z, tr[0]), b = load(X, Y, Z, tr[1]), c = load(X, Y, Z, tr[2]);
    const V3 e1 = b - a, e2 = c - a;
    const double l1 = std::sqrt(dot(e1, e1));
    const V3 nn = cross(e1, e2);
    const double twice_area = std::sqrt(dot(nn, nn));
    if (!(l1 > 0.0) || !(twice_area > 1e-14 * l1 * l1))
      throw std::invalid_argument("MembraneModel: reference triangle " + std::to_string(t) +
                                  " is degenerate (area " + std::to_string(0.5 * twice_area) + ")");
    const double da = l1, db = dot(e2, e1) / l1, dc = twice_area / l1;  // Dref = [[da, db], [0, dc]]
    ref_[t] = {1.0 / da, -db / (da * dc), 1.0 / dc, 0.5 * twice_area};
  }

  // Edges, with their wing nodes and triangles; orientation and manifoldness checks.
  std::unordered_map<std::uint64_t, int> edge_index;
  edge_index.reserve(nt * 2);
  tri_edges_.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tr = tri_[t];
    for (int k = 0; k < 3; ++k) {
      const int u = tr[k], v = tr[(k + 1) % 3], w = tr[(k + 2) % 3];
      const std::uint64_t key = static_cast<std::uint64_t>(std::min(u, v)) * static_cast<std::uint64_t>(n) +
                                static_cast<std::uint64_t>(std::max(u, v));
      auto it = edge_index.find(key);
      if (it == edge_index.end()) {
        edge_index.emplace(key, static_cast<int>(edge_.size()));
        tri_edges_[t][k] = static_cast<int>(edge_.size());
        edge_.push_back({u, v, w, -1, static_cast<int>(t), -1});
      } else {
        Edge& e = edge_[static_cast<std::size_t>(it->second)];
        if (e.d >= 0)
          throw std::invalid_argument("MembraneModel: edge (" + std::to_string(u) + ", " + std::to_string(v) +
                                      ") belongs to more than two triangles (non-manifold mesh)");
        if (e.a != v || e.b != u)
          throw std::invalid_argument("MembraneModel: triangles " + std::to_string(e.t1) + " and " +
                                      std::to_string(t) + " are oriented inconsistently (edge " +
                                      std::to_string(u) + "-" + std::to_string(v) + ")");
        e.d = w;
        e.t2 = static_cast<int>(t);
        tri_edges_[t][k] = it->second;
      }
    }
  }
  closed_ = std::all_of(edge_.begin(), edge_.end(), [](const Edge& e) { return e.d >= 0; });
  if (p.volume_modulus > 0.0 && !closed_)
    throw std::invalid_argument("MembraneModel: volume_modulus " + std::to_string(p.volume_modulus) +
                                " needs a closed mesh, but the reference mesh has boundary edges");

  // Gather tables (CSR by node).
  auto buildGather = [&](Gather& g, std::size_t elements, int stride, auto nodeOf) {
    g.offset.assign(node_count_ + 1, 0);
    for (std::size_t el = 0; el < elements; ++el)
      for (int k = 0; k < stride; ++k) {
        const int nd = nodeOf(el, k);
        if (nd >= 0) ++g.offset[static_cast<std::size_t>(nd) + 1];
      }
    for (std::size_t i = 0; i < node_count_; ++i) g.offset[i + 1] += g.offset[i];
    g.slot.assign(static_cast<std::size_t>(g.offset[node_count_]), 0);
    std::vector<int> fill(g.offset.begin(), g.offset.end() - 1);
    for (std::size_t el = 0; el < elements; ++el)
      for (int k = 0; k < stride; ++k) {
        const int nd = nodeOf(el, k);
        if (nd >= 0) g.slot[static_cast<std::size_t>(fill[static_cast<std::size_t>(nd)]++)] =
                         static_cast<int>(el) * stride + k;
      }
  };
  buildGather(tri_gather_, nt, 3, [&](std::size_t t, int k) { return tri_[t][k]; });
  for (std::size_t i = 0; i < node_count_; ++i) {
    if (tri_gather_.offset[i + 1] == tri_gather_.offset[i])
      throw std::invalid_argument("MembraneModel: node " + std::to_string(i) + " belongs to no triangle");
  }
  buildGather(edge_gather_, edge_.size(), 4, [&](std::size_t e, int k) {
    const Edge& ed = edge_[e];
    if (ed.d < 0) return -1;  // boundary edges carry no bending
    return k == 0 ? ed.a : k == 1 ? ed.b : k == 2 ? ed.c : ed.d;
  });

  tri_force_.assign(nt * 9, 0.0);
  edge_force_.assign(edge_.size() * 12, 0.0);
  vertex_m_.assign(node_count_, 0.0);
  vertex_a_.assign(node_count_, 0.0);
  vertex_alpha_.assign(node_count_, 0.0);
  vertex_beta_.assign(node_count_, 0.0);
  edge_theta_.assign(edge_.size(), 0.0);
  tri_area_.assign(nt, 0.0);
  tri_normal_.assign(nt * 4, 0.0);
  tri_area_force_.assign(nt * 9, 0.0);
  tri_volume_force_.assign(nt * 9, 0.0);
  tri_volume6_.assign(nt, 0.0);

  volume0_ = volume(X, Y, Z);
  area0_ = area(X, Y, Z);
  if (closed_ && !(volume0_ > 0.0))
    throw std::invalid_argument("MembraneModel: reference volume " + std::to_string(volume0_) +
                                " is not positive; triangles must be oriented outward");
}

// Inlined into the force loops (otherwise one call per triangle, and the unused energy).
[[gnu::always_inline]] inline double MembraneModel::elasticTriangle(int t, const double* x,
                                                                    const double* y, const double* z,
                                                                    double* g) const noexcept {
  const auto& tr = tri_[static_cast<std::size_t>(t)];
  const RefShape& r = ref_[static_cast<std::size_t>(t)];
  const V3 p0 = load(x, y, z, tr[0]);
  const V3 u1 = load(x, y, z, tr[1]) - p0;
  const V3 u2 = load(x, y, z, tr[2]) - p0;
  // F = [u1 u2] Dref⁻¹ (3x2): columns f1, f2.
  const V3 f1 = r.i11 * u1;
  const V3 f2 = r.i12 * u1 + r.i22 * u2;
  const double g11 = dot(f1, f1), g12 = dot(f1, f2), g22 = dot(f2, f2);
  const double i1 = g11 + g22 - 2.0;
  const double i2 = g11 * g22 - g12 * g12 - 1.0;
  const LawValue lw = evaluateLaw(params_, i1, i2);
  if (g != nullptr) {
    // S = dW/dG = W1 Id + W2 cof(G);  dE/dF = 2 A0 F S;  dE/d[u1 u2] = (dE/dF) Dref⁻ᵀ.
    const double s11 = lw.w1 + lw.w2 * g22, s22 = lw.w1 + lw.w2 * g11, s12 = -lw.w2 * g12;
    const double k = 2.0 * r.area0;
    const V3 p1 = k * (s11 * f1 + s12 * f2);
    const V3 p2 = k * (s12 * f1 + s22 * f2);
    const V3 du1 = r.i11 * p1 + r.i12 * p2;
    const V3 du2 = r.i22 * p2;
    // Forces = -gradient.
    store(g, du1 + du2);
    store(g + 3, -1.0 * du1);
    store(g + 6, -1.0 * du2);
  }
  return r.area0 * lw.w;
}

void MembraneModel::computeForcesSerial(const double* x, const double* y, const double* z, double* fx,
                                        double* fy, double* fz) noexcept {
  const MembraneParameters& p = params_;
  const std::size_t nt = tri_.size();
  const std::size_t ne = edge_.size();
  const std::size_t nn = node_count_;
  const bool bending = p.bending_modulus > 0.0;
  const bool julicher = bending && p.bending_scheme == BendingScheme::julicher;
  const bool need_volume = p.volume_modulus > 0.0;
  const bool need_area = p.global_area_modulus > 0.0;
  double* ef = edge_force_.data();
  double* vm = vertex_m_.data();
  double* va = vertex_a_.data();
  double* valpha = vertex_alpha_.data();
  double* vbeta = vertex_beta_.data();
  double* tnorm = tri_normal_.data();
  auto scatter = [&](int node, V3 v) {
    fx[node] += v.x;
    fy[node] += v.y;
    fz[node] += v.z;
  };
  for (std::size_t i = 0; i < nn; ++i) fx[i] = fy[i] = fz[i] = 0.0;
  if (julicher)
    for (std::size_t i = 0; i < nn; ++i) vm[i] = va[i] = 0.0;

  // 1. Triangles: elastic forces, areas (total and per vertex), volume.
  double vol_sum = 0.0, area_sum = 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    double g[9];
    elasticTriangle(static_cast<int>(t), x, y, z, g);
    const auto& tr = tri_[t];
    for (int k = 0; k < 3; ++k) scatter(tr[k], {g[3 * k], g[3 * k + 1], g[3 * k + 2]});
    const V3 a = load(x, y, z, tr[0]), b = load(x, y, z, tr[1]), c = load(x, y, z, tr[2]);
    const double ar = 0.5 * keepNormal(tnorm + 4 * t, a, b, c);  // triangleArea(a, b, c)
    area_sum += ar;
    vol_sum += dot(a, cross(b, c));
    if (julicher) {  // vertex areas A_i (the dihedral schemes do not use them)
      const double third = ar * (1.0 / 3.0);
      va[tr[0]] += third;
      va[tr[1]] += third;
      va[tr[2]] += third;
    }
  }
  if (bending && p.bending_scheme != BendingScheme::julicher) {
    // Dihedral energy kd (1 - cos θ) per edge: force -kd sin θ ∇θ.
    const double kd = dihedralModulus(p.bending_modulus);
    for (std::size_t e = 0; e < ne; ++e) {
      const Edge& ed = edge_[e];
      if (ed.d < 0) continue;
      const EdgeGeometry g = edgeGeometry<false>(load(x, y, z, ed.a), load(x, y, z, ed.b),
                                                 load(x, y, z, ed.c), load(x, y, z, ed.d));
      const double w = -kd * edgeBendingDerivativeSinCos(p.bending_scheme, g.sin_r, g.cos_r);
      scatter(ed.a, w * g.gtheta[0]);
      scatter(ed.b, w * g.gtheta[1]);
      scatter(ed.c, w * g.gtheta[2]);
      scatter(ed.d, w * g.gtheta[3]);
    }
  } else if (bending) {
    // 2. Edges: M_i += ¼ l θ and ∇(l θ) into the edge scratch.
    for (std::size_t e = 0; e < ne; ++e) {
      const Edge& ed = edge_[e];
      if (ed.d < 0) continue;
      const EdgeGeometry g = edgeGeometry(load(x, y, z, ed.a), load(x, y, z, ed.b), load(x, y, z, ed.c),
                                          load(x, y, z, ed.d));
      const double lt = 0.25 * g.length * g.theta;
      vm[ed.a] += lt;
      vm[ed.b] += lt;
      double* out = ef + 12 * e;
      store(out, g.length * g.gtheta[0] + (-g.theta) * g.glength_b);
      store(out + 3, g.length * g.gtheta[1] + g.theta * g.glength_b);
      store(out + 6, g.length * g.gtheta[2]);
      store(out + 9, g.length * g.gtheta[3]);
    }
    // 3. Vertices: dE/dM_i and dE/dA_i.
    const double kb = p.bending_modulus, c0 = p.spontaneous_curvature;
    for (std::size_t i = 0; i < nn; ++i) {
      const double h2 = 2.0 * vm[i] / va[i];  // 2H
      valpha[i] = 2.0 * kb * (h2 - c0);
      vbeta[i] = 0.5 * kb * (c0 * c0 - h2 * h2);
    }
    // 4. Edges: forces -(α_a + α_b)/4 ∇(l θ).
    for (std::size_t e = 0; e < ne; ++e) {
      const Edge& ed = edge_[e];
      if (ed.d < 0) continue;
      const double w = -0.25 * (valpha[ed.a] + valpha[ed.b]);
      const double* q = ef + 12 * e;
      scatter(ed.a, {w * q[0], w * q[1], w * q[2]});
      scatter(ed.b, {w * q[3], w * q[4], w * q[5]});
      scatter(ed.c, {w * q[6], w * q[7], w * q[8]});
      scatter(ed.d, {w * q[9], w * q[10], w * q[11]});
    }
  }
  if (!(bending || need_volume || need_area)) return;
  // 5. Triangles: area-dependent terms (bending vertex areas, global area) and volume.
  const double vol_coef = need_volume ? p.volume_modulus * (vol_sum / 6.0 - volume0_) / volume0_ : 0.0;
  const double area_coef = need_area ? p.global_area_modulus * (area_sum - area0_) / area0_ : 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tr = tri_[t];
    const V3 a = load(x, y, z, tr[0]), b = load(x, y, z, tr[1]), c = load(x, y, z, tr[2]);
    double ca = area_coef;
    if (julicher) ca += (vbeta[tr[0]] + vbeta[tr[1]] + vbeta[tr[2]]) * (1.0 / 3.0);
    if (ca != 0.0) {
      const double* tn = tnorm + 4 * t;  // cross(b - a, c - a) and its length, from step 1
      const V3 nv = {tn[0], tn[1], tn[2]};
      const double len = tn[3];
      if (len > 0.0) {
        const V3 nh = (0.5 * ca / len) * nv;
        scatter(tr[0], -1.0 * cross(nh, c - b));
        scatter(tr[1], -1.0 * cross(nh, a - c));
        scatter(tr[2], -1.0 * cross(nh, b - a));
      }
    }
    if (vol_coef != 0.0) {
      const double sc = -vol_coef / 6.0;
      scatter(tr[0], sc * cross(b, c));
      scatter(tr[1], sc * cross(c, a));
      scatter(tr[2], sc * cross(a, b));
    }
  }
}

void MembraneModel::computeForces(const double* x, const double* y, const double* z, double* fx,
                                  double* fy, double* fz) {
  if (threads_ <= 1 || tri_.size() < kParallelTriangles) {
    computeForcesSerial(x, y, z, fx, fy, fz);
    return;
  }
  // The serial path's arithmetic, reordered so that no two threads write the same memory: each
  // element writes its own scratch, and each node then gathers its terms in the order in which
  // the serial path scatters them (elastic terms by triangle, bending terms by edge, then each
  // triangle's area and volume terms), and the volume and area sums are taken in triangle order
  // by one thread. So the forces equal the serial ones bit for bit, on any number of threads.
  const MembraneParameters& p = params_;
  const std::size_t nt = tri_.size();
  const std::size_t ne = edge_.size();
  const std::size_t nn = node_count_;
  const bool bending = p.bending_modulus > 0.0;
  const bool julicher = bending && p.bending_scheme == BendingScheme::julicher;
  const bool need_volume = p.volume_modulus > 0.0;
  const bool need_area = p.global_area_modulus > 0.0;
  const bool area_terms = julicher || need_area;  // step 5's area-dependent term
  const bool second_triangle_pass = area_terms || need_volume;
  const double kd = dihedralModulus(p.bending_modulus);
  double* tf = tri_force_.data();
  double* tfa = tri_area_force_.data();
  double* tfv = tri_volume_force_.data();
  double* ef = edge_force_.data();
  double* ta = tri_area_.data();
  double* tv = tri_volume6_.data();
  double* tnorm = tri_normal_.data();
  double* vm = vertex_m_.data();
  double* va = vertex_a_.data();
  double* valpha = vertex_alpha_.data();
  double* vbeta = vertex_beta_.data();
  double* etheta = edge_theta_.data();
  const int* tg_off = tri_gather_.offset.data();
  const int* tg_slot = tri_gather_.slot.data();
  const int* eg_off = edge_gather_.offset.data();
  const int* eg_slot = edge_gather_.slot.data();
  const long nti = static_cast<long>(nt), nei = static_cast<long>(ne), nni = static_cast<long>(nn);
  double vol_coef = 0.0, area_coef = 0.0;

#pragma omp parallel num_threads(threads_)
  {
    // 1. Triangles: elastic forces, normals, areas, volume terms.
#pragma omp for schedule(static)
    for (long t = 0; t < nti; ++t) {
      elasticTriangle(static_cast<int>(t), x, y, z, tf + 9 * t);
      const auto& tr = tri_[static_cast<std::size_t>(t)];
      const V3 a = load(x, y, z, tr[0]), b = load(x, y, z, tr[1]), c = load(x, y, z, tr[2]);
      ta[t] = 0.5 * keepNormal(tnorm + 4 * t, a, b, c);
      tv[t] = dot(a, cross(b, c));
    }
    if (bending) {
      // 2. Edges: the dihedral force, or (Julicher) ¼ l θ and ∇(l θ), scaled in step 4.
#pragma omp for schedule(static)
      for (long e = 0; e < nei; ++e) {
        const Edge& ed = edge_[static_cast<std::size_t>(e)];
        double* out = ef + 12 * e;
        if (ed.d < 0) {
          etheta[e] = 0.0;
          for (int k = 0; k < 12; ++k) out[k] = 0.0;
          continue;
        }
        if (!julicher) {  // dihedral: the final force -kd E'(θ) ∇θ
          const EdgeGeometry g = edgeGeometry<false>(load(x, y, z, ed.a), load(x, y, z, ed.b),
                                                     load(x, y, z, ed.c), load(x, y, z, ed.d));
          const double w = -kd * edgeBendingDerivativeSinCos(p.bending_scheme, g.sin_r, g.cos_r);
          store(out, w * g.gtheta[0]);
          store(out + 3, w * g.gtheta[1]);
          store(out + 6, w * g.gtheta[2]);
          store(out + 9, w * g.gtheta[3]);
          continue;
        }
        const EdgeGeometry g = edgeGeometry(load(x, y, z, ed.a), load(x, y, z, ed.b),
                                            load(x, y, z, ed.c), load(x, y, z, ed.d));
        etheta[e] = 0.25 * g.length * g.theta;
        // ∇(l θ) = l ∇θ + θ ∇l
        store(out, g.length * g.gtheta[0] + (-g.theta) * g.glength_b);
        store(out + 3, g.length * g.gtheta[1] + g.theta * g.glength_b);
        store(out + 6, g.length * g.gtheta[2]);
        store(out + 9, g.length * g.gtheta[3]);
      }
    }
    if (julicher) {
      // 3. Vertices: A_i, M_i and dE/dM_i, dE/dA_i.
      const double kb = p.bending_modulus, c0 = p.spontaneous_curvature;
#pragma omp for schedule(static)
      for (long i = 0; i < nni; ++i) {
        double ai = 0.0;
        for (int s = tg_off[i]; s < tg_off[i + 1]; ++s) ai += ta[tg_slot[s] / 3] * (1.0 / 3.0);
        double mi = 0.0;
        for (int s = eg_off[i]; s < eg_off[i + 1]; ++s) {
          const int sl = eg_slot[s];
          if ((sl & 3) < 2) mi += etheta[sl >> 2];
        }
        va[i] = ai;
        vm[i] = mi;
        const double h2 = 2.0 * mi / ai;  // 2H
        valpha[i] = 2.0 * kb * (h2 - c0);
        vbeta[i] = 0.5 * kb * (c0 * c0 - h2 * h2);
      }
      // 4. Edges: forces -(α_a + α_b)/4 ∇(l θ).
#pragma omp for schedule(static)
      for (long e = 0; e < nei; ++e) {
        const Edge& ed = edge_[static_cast<std::size_t>(e)];
        if (ed.d < 0) continue;
        const double w = -0.25 * (valpha[ed.a] + valpha[ed.b]);
        double* out = ef + 12 * e;
        for (int k = 0; k < 12; ++k) out[k] *= w;
      }
    }
    if (second_triangle_pass) {
#pragma omp single
      {
        double vol_sum = 0.0, area_sum = 0.0;
        for (long t = 0; t < nti; ++t) {
          area_sum += ta[t];
          vol_sum += tv[t];
        }
        vol_coef = need_volume ? p.volume_modulus * (vol_sum / 6.0 - volume0_) / volume0_ : 0.0;
        area_coef = need_area ? p.global_area_modulus * (area_sum - area0_) / area0_ : 0.0;
      }
      // 5. Triangles: area-dependent terms (bending vertex areas, global area) and volume.
#pragma omp for schedule(static)
      for (long t = 0; t < nti; ++t) {
        const auto& tr = tri_[static_cast<std::size_t>(t)];
        const V3 a = load(x, y, z, tr[0]), b = load(x, y, z, tr[1]), c = load(x, y, z, tr[2]);
        double ca = area_coef;
        if (julicher) ca += (vbeta[tr[0]] + vbeta[tr[1]] + vbeta[tr[2]]) * (1.0 / 3.0);
        double* out_a = tfa + 9 * t;
        double* out_v = tfv + 9 * t;
        for (int k = 0; k < 9; ++k) out_a[k] = out_v[k] = 0.0;
        const double* tn = tnorm + 4 * t;
        if (ca != 0.0 && tn[3] > 0.0) {
          const V3 nh = (0.5 * ca / tn[3]) * V3{tn[0], tn[1], tn[2]};  // ca ½ n̂
          store(out_a, -1.0 * cross(nh, c - b));
          store(out_a + 3, -1.0 * cross(nh, a - c));
          store(out_a + 6, -1.0 * cross(nh, b - a));
        }
        if (vol_coef != 0.0) {
          const double sc = -vol_coef / 6.0;
          store(out_v, sc * cross(b, c));
          store(out_v + 3, sc * cross(c, a));
          store(out_v + 6, sc * cross(a, b));
        }
      }
    }
    // 6. Nodes: gather, in the serial path's order.
    const bool add_area = second_triangle_pass && area_terms, add_volume = vol_coef != 0.0;
#pragma omp for schedule(static)
    for (long i = 0; i < nni; ++i) {
      double sx = 0.0, sy = 0.0, sz = 0.0;
      for (int s = tg_off[i]; s < tg_off[i + 1]; ++s) {
        const double* q = tf + 3 * tg_slot[s];
        sx += q[0];
        sy += q[1];
        sz += q[2];
      }
      if (bending) {
        for (int s = eg_off[i]; s < eg_off[i + 1]; ++s) {
          const double* q = ef + 3 * eg_slot[s];
          sx += q[0];
          sy += q[1];
          sz += q[2];
        }
      }
      if (add_area || add_volume) {
        for (int s = tg_off[i]; s < tg_off[i + 1]; ++s) {
          if (add_area) {
            const double* q = tfa + 3 * tg_slot[s];
            sx += q[0];
            sy += q[1];
            sz += q[2];
          }
          if (add_volume) {
            const double* q = tfv + 3 * tg_slot[s];
            sx += q[0];
            sy += q[1];
            sz += q[2];
          }
        }
      }
      fx[i] = sx;
      fy[i] = sy;
      fz[i] = sz;
    }
  }
}

void MembraneModel::setThreads(int threads) {
  if (threads < 1)
    throw std::invalid_argument("MembraneModel::setThreads: " + std::to_string(threads) + " must be >= 1");
  threads_ = threads;
}

double MembraneModel::volume(const double* x, const double* y, const double* z) const noexcept {
  double v = 0.0;
  for (const auto& tr : tri_) v += dot(load(x, y, z, tr[0]), cross(load(x, y, z, tr[1]), load(x, y, z, tr[2])));
  return v / 6.0;
}

double MembraneModel::area(const double* x, const double* y, const double* z) const noexcept {
  double s = 0.0;
  for (const auto& tr : tri_) s += triangleArea(load(x, y, z, tr[0]), load(x, y, z, tr[1]), load(x, y, z, tr[2]));
  return s;
}

double MembraneModel::elasticEnergy(const double* x, const double* y, const double* z) const noexcept {
  double e = 0.0;
  for (std::size_t t = 0; t < tri_.size(); ++t) e += elasticTriangle(static_cast<int>(t), x, y, z, nullptr);
  return e;
}

void MembraneModel::meanCurvature(const double* x, const double* y, const double* z, double* h) const {
  std::vector<double> m(node_count_, 0.0), a(node_count_, 0.0);
  for (const auto& tr : tri_) {
    const double ar = triangleArea(load(x, y, z, tr[0]), load(x, y, z, tr[1]), load(x, y, z, tr[2]));
    for (int k = 0; k < 3; ++k) a[static_cast<std::size_t>(tr[k])] += ar / 3.0;
  }
  for (const Edge& ed : edge_) {
    if (ed.d < 0) continue;
    const EdgeGeometry g = edgeGeometry(load(x, y, z, ed.a), load(x, y, z, ed.b), load(x, y, z, ed.c),
                                        load(x, y, z, ed.d));
    m[static_cast<std::size_t>(ed.a)] += 0.25 * g.length * g.theta;
    m[static_cast<std::size_t>(ed.b)] += 0.25 * g.length * g.theta;
  }
  for (std::size_t i = 0; i < node_count_; ++i) h[i] = m[i] / a[i];
}

double MembraneModel::bendingEnergy(const double* x, const double* y, const double* z) const noexcept {
  if (params_.bending_modulus == 0.0) return 0.0;
  if (params_.bending_scheme != BendingScheme::julicher) {
    double e = 0.0;
    for (const Edge& ed : edge_) {
      if (ed.d < 0) continue;
      e += edgeBendingEnergy(params_.bending_scheme, signedDihedral(load(x, y, z, ed.a), load(x, y, z, ed.b),
                                                                    load(x, y, z, ed.c), load(x, y, z, ed.d)));
    }
    return dihedralModulus(params_.bending_modulus) * e;
  }
  // Same discretisation as computeForces, evaluated without the object's scratch (const).
  const double kb = params_.bending_modulus, c0 = params_.spontaneous_curvature;
  double e = 0.0;
  const int* tg_off = tri_gather_.offset.data();
  const int* tg_slot = tri_gather_.slot.data();
  const int* eg_off = edge_gather_.offset.data();
  const int* eg_slot = edge_gather_.slot.data();
  for (std::size_t i = 0; i < node_count_; ++i) {
    double ai = 0.0;
    for (int s = tg_off[i]; s < tg_off[i + 1]; ++s) {
      const auto& tr = tri_[static_cast<std::size_t>(tg_slot[s] / 3)];
      ai += triangleArea(load(x, y, z, tr[0]), load(x, y, z, tr[1]), load(x, y, z, tr[2]));
    }
    ai /= 3.0;
    double mi = 0.0;
    for (int s = eg_off[i]; s < eg_off[i + 1]; ++s) {
      const int sl = eg_slot[s];
      if ((sl & 3) >= 2) continue;
      const Edge& ed = edge_[static_cast<std::size_t>(sl >> 2)];
      const V3 a = load(x, y, z, ed.a), b = load(x, y, z, ed.b), ev = b - a;
      mi += 0.25 * std::sqrt(dot(ev, ev)) * signedDihedral(a, b, load(x, y, z, ed.c), load(x, y, z, ed.d));
    }
    const double q = 2.0 * mi / ai - c0;
    e += 0.5 * kb * ai * q * q;
  }
  return e;
}

MembraneEnergies MembraneModel::energies(const double* x, const double* y, const double* z) const noexcept {
  MembraneEnergies en;
  en.elastic = elasticEnergy(x, y, z);
  en.bending = bendingEnergy(x, y, z);
  if (params_.volume_modulus > 0.0) {
    const double dv = volume(x, y, z) - volume0_;
    en.volume = 0.5 * params_.volume_modulus * dv * dv / volume0_;
  }
  if (params_.global_area_modulus > 0.0) {
    const double da = area(x, y, z) - area0_;
    en.area = 0.5 * params_.global_area_modulus * da * da / area0_;
  }
  return en;
}

MembraneHealth MembraneModel::check(const double* x, const double* y, const double* z) const {
  MembraneHealth h;
  for (std::size_t i = 0; i < node_count_; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i])) {
      h.finite = false;
      h.inverted_triangles = -1;
      h.volume_drift = std::nan("");
      h.area_drift = std::nan("");
      return h;
    }
  }
  // A triangle is folded if it has (numerically) no area, or if its normal turns by more than
  // kFoldAngle against a neighbour's: smooth membranes at any usable resolution stay far below.
  constexpr double kFoldAngle = 0.75 * 3.14159265358979323846;
  std::vector<char> bad(tri_.size(), 0);
  for (std::size_t t = 0; t < tri_.size(); ++t) {
    const auto& tr = tri_[t];
    const V3 a = load(x, y, z, tr[0]);
    const V3 nt = cross(load(x, y, z, tr[1]) - a, load(x, y, z, tr[2]) - a);
    if (!(std::sqrt(dot(nt, nt)) > 1e-12 * 2.0 * ref_[t].area0)) bad[t] = 1;
  }
  for (const Edge& ed : edge_) {
    if (ed.d < 0) continue;
    const double theta =
        signedDihedral(load(x, y, z, ed.a), load(x, y, z, ed.b), load(x, y, z, ed.c), load(x, y, z, ed.d));
    if (!(std::abs(theta) < kFoldAngle)) {
      bad[static_cast<std::size_t>(ed.t1)] = 1;
      bad[static_cast<std::size_t>(ed.t2)] = 1;
    }
  }
  h.inverted_triangles = static_cast<int>(std::count(bad.begin(), bad.end(), char{1}));
  if (closed_) h.volume_drift = (volume(x, y, z) - volume0_) / volume0_;
  h.area_drift = (area(x, y, z) - area0_) / area0_;
  return h;
}

}  // namespace parachute::membrane
