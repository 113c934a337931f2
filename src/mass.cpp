// SPDX-License-Identifier: BSD-3-Clause
// Mass properties: boxes + point masses, validation, box-and-panel target, Table 3.
#include "touchless/mass.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>

namespace touchless {

namespace {
// Parallel-axis term m (|d|^2 E - d d^T) [kg m^2].
Eigen::Matrix3d steiner(double m, const Eigen::Vector3d& d) {
  return m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
}
}  // namespace

MassProperties compose(const std::vector<Box>& boxes, const std::vector<PointMass>& points) {
  MassProperties mp;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < boxes.size(); ++k) {
    const std::string f = "boxes[" + std::to_string(k) + "]";
    detail::require_positive(f + ".mass_kg", boxes[k].mass_kg);
    detail::require_finite_vec(f + ".center_B_m", boxes[k].center_B_m);
    for (int a = 0; a < 3; ++a)
      detail::require_positive(f + ".size_m[" + std::to_string(a) + "]", boxes[k].size_m[a]);
    mp.mass_kg += boxes[k].mass_kg;
    first_moment += boxes[k].mass_kg * boxes[k].center_B_m;
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::string f = "points[" + std::to_string(k) + "]";
    detail::require_positive(f + ".mass_kg", points[k].mass_kg);
    detail::require_finite_vec(f + ".position_B_m", points[k].position_B_m);
    mp.mass_kg += points[k].mass_kg;
    first_moment += points[k].mass_kg * points[k].position_B_m;
  }
  if (!(mp.mass_kg > 0)) detail::fail("mass_kg", mp.mass_kg, "a body needs at least one part with mass");
  mp.cm_B_m = first_moment / mp.mass_kg;
  for (const Box& b : boxes) {
    const Eigen::Vector3d s2 = b.size_m.cwiseAbs2();
    const Eigen::Vector3d own = b.mass_kg / 12.0 * Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y());
    mp.inertia_cm_B += own.asDiagonal();
    mp.inertia_cm_B += steiner(b.mass_kg, b.center_B_m - mp.cm_B_m);
  }
  for (const PointMass& p : points) mp.inertia_cm_B += steiner(p.mass_kg, p.position_B_m - mp.cm_B_m);
  return mp;
}

void validate_inertia(const Eigen::Matrix3d& I, const std::string& field) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      detail::require_finite(field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]", I(r, c));
  const double scale = I.cwiseAbs().maxCoeff();
  for (int r = 0; r < 3; ++r)
    for (int c = r + 1; c < 3; ++c)
      if (std::abs(I(r, c) - I(c, r)) > 1e-9 * scale)
        detail::fail(field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]", I(r, c),
                     "inertia must be symmetric (transposed entry " + detail::to_str(I(c, r)) + ")");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (I + I.transpose()));
  const Eigen::Vector3d J = es.eigenvalues();  // ascending
  if (!(J[0] > 0))
    detail::fail(field + ".min_principal_moment", J[0], "inertia must be positive definite");
  // Triangle inequality J1 + J2 >= J3 of principal moments (physical mass distribution).
  if (J[0] + J[1] < J[2] * (1 - 1e-12))
    detail::fail(field + ".principal_moments_sum", J[0] + J[1],
                 "violates the triangle inequality: J1 + J2 < J3 = " + detail::to_str(J[2]));
}

std::vector<Box> box_and_panel_boxes(OffsetMass where) {
  // docs/model.md §1 FIX: bus cube 3 m, 1490 kg at O; panel 3 x 0.2 x 8.5 m, 510 kg at (0, 1.4, 5.75).
  std::vector<Box> b{{1490.0, {0, 0, 0}, {3, 3, 3}}, {510.0, {0, 1.4, 5.75}, {3, 0.2, 8.5}}};
  if (where == OffsetMass::Bus) b.push_back({1000.0, {0, 0, 0}, {3, 3, 3}});  // eq (5)
  return b;
}

std::vector<PointMass> box_and_panel_points(OffsetMass where) {
  if (where == OffsetMass::XEdge) return {{1000.0, {1.5, 0, 0}}};  // eq (6)
  return {};
}

MassProperties box_and_panel(OffsetMass where) {
  return compose(box_and_panel_boxes(where), box_and_panel_points(where));
}

SphereSet<Eigen::Dynamic> msm_model_from_bus(int n_spheres) {
  Eigen::VectorXd R;
  Eigen::Matrix3Xd p;
  switch (n_spheres) {
    case 3:
      R = Eigen::Vector3d(2.039490, 1.323119, 1.120085);
      p.resize(3, 3);
      p << 0, 0, 0, -0.008373, 1.318888, 1.554560, -0.166258, 4.583897, 8.971854;
      break;
    case 2:
      R = Eigen::Vector2d(2.202207, 1.467764);
      p.resize(3, 2);
      p << 0, 0, 0.134982, 1.596384, 0.209640, 8.182859;
      break;
    case 1:
      R = Eigen::VectorXd::Constant(1, 3.021);
      p.resize(3, 1);
      p << 0, 0.626, 2.914;
      break;
    default:
      detail::fail("n_spheres", n_spheres, "paper Table 3 has MSM models with 1, 2 or 3 spheres");
  }
  return SphereSet<Eigen::Dynamic>(R, p, "msm_model");
}

double self_capacitance(const SphereSet<Eigen::Dynamic>& s, double k_c) {
  const Eigen::Index n = s.size();
  Eigen::MatrixXd S(n, n);
  for (Eigen::Index k = 0; k < n; ++k)
    for (Eigen::Index l = 0; l < n; ++l)
      S(k, l) = k == l ? 1.0 / s.radius()[k] : 1.0 / (s.r_B().col(k) - s.r_B().col(l)).norm();
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) detail::fail("spheres.elastance", 0, "not positive definite");
  return llt.solve(Eigen::VectorXd::Ones(n)).sum() / k_c;
}

namespace {
// Points of an nx x ny x nz lattice filling a box (cell centres).
void lattice(const Eigen::Vector3d& centre, const Eigen::Vector3d& size, const Eigen::Vector3i& cells,
             std::vector<Eigen::Vector3d>& out) {
  for (int i = 0; i < cells.x(); ++i)
    for (int j = 0; j < cells.y(); ++j)
      for (int k = 0; k < cells.z(); ++k)
        out.push_back(centre - size / 2 +
                      Eigen::Vector3d((i + 0.5) * size.x() / cells.x(), (j + 0.5) * size.y() / cells.y(),
                                      (k + 0.5) * size.z() / cells.z()));
}

SphereSet<Eigen::Dynamic> build_generated_model(int n, double k_c) {
  // Bus: a full b x b x b lattice; panel: an nx x nz grid with nx = 2 where the count
  // allows (else 1). Both keep the model symmetric in x, like the body.
  int b = 1, nx = 1;
  while ((b + 1) * (b + 1) * (b + 1) <= 0.6 * n) ++b;
  for (int bb = b; bb >= 1; --bb)
    if ((n - bb * bb * bb) % 2 == 0 && n - bb * bb * bb >= 2) {
      b = bb;
      nx = 2;
      break;
    }
  const int n_bus = b * b * b, n_panel = n - n_bus;
  std::vector<Eigen::Vector3d> p, bus, panel;
  lattice({0, 0, 0}, {3, 3, 3}, {b, b, b}, bus);
  lattice({0, 1.4, 5.75}, {3, 0.2, 8.5}, {nx, 1, n_panel / nx}, panel);
  p.insert(p.end(), bus.begin(), bus.end());
  p.insert(p.end(), panel.begin(), panel.end());
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) P.col(i) = p[i];
  // Radii: a fraction (at most one) of each part's lattice cell, so neighbours may overlap
  // as in volume MSM fits; the fraction is matched to the 3-sphere model's self-capacitance
  // by bisection where reachable (capacitance grows with the radii; an indefinite S counts
  // as too large).
  const double cell_bus = 3.0 / b, cell_panel = std::min(3.0 / nx, 8.5 / (n_panel / nx));
  Eigen::VectorXd spacing(n);
  for (int i = 0; i < n; ++i) spacing[i] = i < n_bus ? cell_bus : cell_panel;
  const double C_target = self_capacitance(msm_model_from_bus(3), k_c);
  auto cap = [&](double sc) {
    try {
      const SphereSet<Eigen::Dynamic> trial(sc * spacing, P);
      const double C = self_capacitance(trial, k_c);
      const MsmInteraction<Eigen::Dynamic> check(trial, SphereSet<1>(VectorN<1>::Ones(), Positions<1>::Zero()), k_c,
                                                 1e-6);  // keep well away from singular S
      return C;
    } catch (const InvalidInput&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  double lo = 0.05, hi = 1.0;
  if (cap(hi) < C_target) lo = hi;
  for (int it = 0; it < 60 && lo < hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (cap(mid) < C_target ? lo : hi) = mid;
  }
  return SphereSet<Eigen::Dynamic>(0.5 * (lo + hi) * spacing, P, "generated_msm_model");
}
}  // namespace

SphereSet<Eigen::Dynamic> generated_msm_model_from_bus(int n, double k_c) {
  if (n < 10 || n > 400) detail::fail("n_spheres", n, "a generated model has 10..400 spheres");
  // A run builds its truth model three times (validate, the contact check, the run), and the
  // radius bisection costs 120 Cholesky factorisations of n x n: 0.87 s at n = 400 in a
  // Release build, most of a short run. The result is a pure function of (n, k_c), so the
  // last few are kept (bounded: a sweep over k_c must not grow memory), under a lock for
  // the thread pool. A copy is returned; the build runs outside the lock.
  struct Entry {
    int n;
    double k_c;
    SphereSet<Eigen::Dynamic> model;
  };
  constexpr std::size_t kKept = 8;
  static std::mutex mutex;
  static std::deque<Entry> kept;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    for (const Entry& e : kept)
      if (e.n == n && e.k_c == k_c) return e.model;
  }
  SphereSet<Eigen::Dynamic> model = build_generated_model(n, k_c);
  const std::lock_guard<std::mutex> lock(mutex);
  kept.push_front(Entry{n, k_c, model});
  if (kept.size() > kKept) kept.pop_back();
  return model;
}

}  // namespace touchless

namespace touchless {

MassProperties cylinder_shell(double mass_kg, double diameter_m, double length_m) {
  detail::require_positive("cylinder.mass_kg", mass_kg);
  detail::require_positive("cylinder.diameter_m", diameter_m);
  detail::require_positive("cylinder.length_m", length_m);
  // Areal density sigma over the lateral area 2 pi R L and the two caps 2 pi R^2:
  //   m_l = m L / (L + R),  m_c = m R / (L + R) (both caps together).
  // Lateral shell (thin tube):  I_zz = m_l R^2,      I_xx = m_l (R^2 / 2 + L^2 / 12).
  // Caps (discs at z = +-L/2):  I_zz = m_c R^2 / 2,  I_xx = m_c (R^2 / 4 + (L / 2)^2)
  // (own disc moment R^2/4 plus the parallel-axis term (L/2)^2). I_yy = I_xx by symmetry.
  const double R = diameter_m / 2, L = length_m;
  const double m_l = mass_kg * L / (L + R), m_c = mass_kg * R / (L + R);
  const double I_zz = m_l * R * R + m_c * R * R / 2;
  const double I_xx = m_l * (R * R / 2 + L * L / 12) + m_c * (R * R / 4 + L * L / 4);
  MassProperties mp;
  mp.mass_kg = mass_kg;
  mp.cm_B_m.setZero();
  mp.inertia_cm_B = Eigen::Vector3d(I_xx, I_xx, I_zz).asDiagonal();
  return mp;
}

double cylinder_capacitance_estimate(double diameter_m, double length_m, double k_c) {
  detail::require_positive("cylinder.diameter_m", diameter_m);
  detail::require_positive("cylinder.length_m", length_m);
  detail::require_positive("k_c", k_c);
  // Empirical fit to numerical solutions for the closed (solid) right circular cylinder of
  // radius a and length L, C ~= eps0 a [8 + 4.1 (L/a)^0.76], quoted in capacitance handbooks
  // for 0 <= L/a <~ 8 (a few percent; L = 0 gives the disc's exact 8 eps0 a). For the 3 m x 9 m
  // body (L/a = 6): C = 24.0 eps0 a = 4.0e-10 F, the capacitance of a 2.87 m sphere.
  // An estimate only: the BEM value (touchless.fields) supersedes it.
  const double a = diameter_m / 2, eps0 = 1.0 / (4 * M_PI * k_c);
  return eps0 * a * (8.0 + 4.1 * std::pow(length_m / a, 0.76));
}

SphereSet<Eigen::Dynamic> cylinder_equal_sphere_model_from_center(int n, double k_c) {
  if (n < 1 || n > 3) detail::fail("n_spheres", n, "the equal-sphere cylinder model has 1..3 spheres");
  const double L = kCylinderLengthM;
  Eigen::Matrix3Xd P = Eigen::Matrix3Xd::Zero(3, n);
  for (int i = 0; i < n; ++i) P(2, i) = -L / 2 + (i + 0.5) * L / n;
  const double C_target = cylinder_capacitance_estimate(kCylinderDiameterM, L, k_c);
  // Capacitance grows with the common radius: bisection (n = 1 is the equal-capacitance sphere).
  // An indefinite elastance (spheres overlapping too much) counts as too large.
  auto cap = [&](double R) {
    try {
      return self_capacitance(SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(n, R), P), k_c);
    } catch (const InvalidInput&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  double lo = 0.1, hi = k_c * C_target;  // a single sphere of the full capacitance bounds R
  for (int it = 0; it < 100 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (cap(mid) < C_target ? lo : hi) = mid;
  }
  return SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(n, 0.5 * (lo + hi)), P, "cylinder_equal_sphere_model");
}

SphereSet<Eigen::Dynamic> cylinder_msm_model_from_center(int n) {
  // {radius, x, y, z} [m] from touchless.fields.fit.fit_volume (docs/fields.md); the small
  // off-axis offsets are what the fit found on the faceted mesh, kept so that the engine
  // and the shipped model files agree exactly.
  static const double k1[1][4] = {
      {2.8503749763152335, 0.0, -0.003942508022241228, -0.004610996511071}};
  static const double k2[2][4] = {
      {1.8766775575232315, 0.0, -0.0001277350967904185, -3.033076073870612},
      {1.8741150993233355, 0.0, -8.749819756477739e-05, 3.039620935154932}};
  static const double k3[3][4] = {
      {1.726419234314666, 0.0, -0.0008224787630476523, -3.4108087853365316},
      {1.7315721957865706, 0.0, -0.0008901379591108652, 3.390768351635136},
      {1.7527832496198508, 0.0, 0.0032738799390499428, -0.07265676038368973}};
  static const double k5[5][4] = {
      {0.43865790036150887, 0.0, 0.05695932156832352, -5.097262093096095},
      {1.8829863227885135, 0.0, -0.00816477493375669, -2.8168461938207483},
      {0.205665546186059, 0.0, 0.6669209276350277, 0.6932051278529832},
      {1.8796657011482174, 0.0, 0.011993047628809914, 2.842369950698888},
      {0.3205199003954502, 0.0, -0.1244997447551384, 5.244219067471244}};
  const double(*rows)[4] = n == 1 ? k1 : n == 2 ? k2 : n == 3 ? k3 : n == 5 ? k5 : nullptr;
  if (!rows) detail::fail("n_spheres", n, "the cylinder's fitted models have 1, 2, 3 or 5 spheres");
  Eigen::VectorXd R(n);
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) R[i] = rows[i][0], P.col(i) << rows[i][1], rows[i][2], rows[i][3];
  return SphereSet<Eigen::Dynamic>(R, P, "cylinder_msm_model");
}

SphereSet<Eigen::Dynamic> servicer_surface_model(double radius_m, int n) {
  detail::require_positive("servicer_radius_m", radius_m);
  if (n < 1 || n > 400) detail::fail("servicer_spheres", n, "must be in 1..400");
  if (n == 1) return SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(1, radius_m), Eigen::Matrix3Xd::Zero(3, 1),
                                               "servicer");
  // Fibonacci lattice: near-uniform points, deterministic, no optimisation.
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  Eigen::Matrix3Xd P(3, n);
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / n, rho = std::sqrt(1.0 - z * z), a = golden * i;
    P.col(i) << radius_m * rho * std::cos(a), radius_m * rho * std::sin(a), radius_m * z;
  }
  // Geometric problem: work at k_c = 1 (C k_c has units of length). The capacitance grows
  // with the common radius; an indefinite elastance (overlap) counts as too large.
  auto cap_m = [&](double r) {
    try {
      return self_capacitance(SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(n, r), P), 1.0);
    } catch (const InvalidInput&) {
      return std::numeric_limits<double>::infinity();
    }
  };
  // Bracket the first crossing from below (far overlaps are not monotone), then bisect.
  double lo = 1e-3 * radius_m, hi = lo;
  while (cap_m(hi) < radius_m) {
    lo = hi, hi *= 1.25;
    if (hi > radius_m) detail::fail("servicer_spheres", n, "no common radius matches the sphere's capacitance");
  }
  for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (cap_m(mid) < radius_m ? lo : hi) = mid;
  }
  return SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(n, 0.5 * (lo + hi)), P, "servicer");
}

}  // namespace touchless
