// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Mass properties of the box-and-panel target, docs/model.md §1 (paper Tables 1-2, eqs 5-6),
// and the MSM sphere tables of paper Table 3.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "touchless/msm.hpp"

namespace touchless {

//! Uniform rectangular box, edges along the body axes.
struct Box {
  double mass_kg;
  Eigen::Vector3d center_B_m;  //!< [m] from the body origin O
  Eigen::Vector3d size_m;      //!< [m] edge lengths along x, y, z
};

//! Point mass.
struct PointMass {
  double mass_kg;
  Eigen::Vector3d position_B_m;  //!< [m] from the body origin O
};

//! Mass, CM and inertia about the CM, in body axes.
struct MassProperties {
  double mass_kg = 0;
  Eigen::Vector3d cm_B_m = Eigen::Vector3d::Zero();              //!< [m] from O
  Eigen::Matrix3d inertia_cm_B = Eigen::Matrix3d::Zero();        //!< [kg m^2] about the CM
};

//! Composes uniform boxes and point masses (parallel-axis theorem). Validates each part.
MassProperties compose(const std::vector<Box>& boxes, const std::vector<PointMass>& points = {});

//! Throws InvalidInput (naming `field`) unless I is finite, symmetric, positive definite
//! and satisfies the triangle inequality of principal moments.
void validate_inertia(const Eigen::Matrix3d& I, const std::string& field = "inertia");

//! Where the 1000 kg offset mass sits (docs/model.md §1): concentric with the bus (eq 5) or a
//! point mass at the +x edge (1.5, 0, 0) m (eq 6).
enum class OffsetMass { Bus, XEdge };

//! The box-and-panel target's parts (docs/model.md §1, FIX of the paper's prose).
std::vector<Box> box_and_panel_boxes(OffsetMass where);
std::vector<PointMass> box_and_panel_points(OffsetMass where);
MassProperties box_and_panel(OffsetMass where = OffsetMass::Bus);

//! Paper Table 3: MSM sphere models of the box-and-panel, positions from the bus centre O.
//! n_spheres in {1, 2, 3}.
SphereSet<Eigen::Dynamic> msm_model_from_bus(int n_spheres);

//! A generated n-sphere model of the box-and-panel (10 <= n <= 400), positions from O: spheres on
//! lattices filling the bus cube and the panel plate, one radius per part, scaled so the
//! model's self-capacitance equals that of the 3-sphere Table 3 model. A heuristic
//! stand-in for a high-fidelity truth model (for cost and convergence studies), not an
//! electric-field-matched MSM fit.
SphereSet<Eigen::Dynamic> generated_msm_model_from_bus(int n_spheres, double k_c = kCoulomb);

//! Self-capacitance [F] of a sphere set held at one potential: 1^T (k_c S)^-1 1.
double self_capacitance(const SphereSet<Eigen::Dynamic>& s, double k_c = kCoulomb);

//! A servicer sphere of radius R [m] as n >= 2 equal spheres centred on its surface
//! (Fibonacci lattice, positions from the servicer centre, frame B), their common radius
//! matched so the set's self-capacitance equals the sphere's, R / k_c. Unlike one sphere,
//! such a set polarises in the target's field: it removes the mutual-polarisation error of
//! MSM's one-sphere servicer (docs/fields.md; 12 spheres: 2.1 % -> 0.2 % in the force
//! between two spheres 15 m apart). n = 1 is the single sphere itself.
SphereSet<Eigen::Dynamic> servicer_surface_model(double radius_m, int n_spheres);

//! A sphere set given from the body origin O, as the fixed- or dynamic-size set of N spheres
//! relative to a CM c_B (docs/model.md §1: rho_i = p_i - c). `name` labels errors.
template <int N>
SphereSet<N> shifted_to(const SphereSet<Eigen::Dynamic>& from_O, const Eigen::Vector3d& cm_B_m,
                        const std::string& name = "msm_model") {
  if (N != Eigen::Dynamic && from_O.size() != N)
    detail::fail(name + ".size", double(from_O.size()),
                 "does not match the template sphere count " + std::to_string(N));
  Positions<N> p = from_O.r_B();
  p.colwise() -= cm_B_m;
  return SphereSet<N>(VectorN<N>(from_O.radius()), p, name);
}

//! The same model with positions relative to a CM c_B (docs/model.md §1: rho_i = p_i - c).
template <int N>
SphereSet<N> msm_model(const Eigen::Vector3d& cm_B_m, int n_spheres = N) {
  static_assert(N == Eigen::Dynamic || (N >= 1 && N <= 3), "Table 3 has 1, 2 and 3 sphere models");
  const SphereSet<Eigen::Dynamic> d =
      n_spheres > 3 && N == Eigen::Dynamic ? generated_msm_model_from_bus(n_spheres) : msm_model_from_bus(n_spheres);
  if (N != Eigen::Dynamic && d.size() != N)
    detail::fail("n_spheres", n_spheres, "does not match the template sphere count " + std::to_string(N));
  return shifted_to<N>(d, cm_B_m, "msm_model");
}

// --- The cylindrical rocket body (issue 9's second target) ---
// Frame B: origin O at the cylinder's centre (which is its CM), axis along body z.

//! Dimensions of the rocket body: a uniform thin shell with end caps of the same areal density.
inline constexpr double kCylinderMassKg = 2000.0;
inline constexpr double kCylinderDiameterM = 3.0;
inline constexpr double kCylinderLengthM = 9.0;

//! Mass properties of a closed thin cylindrical shell (lateral surface and two end discs of
//! one areal density), CM at O, axis along z. Throws InvalidInput for non-positive sizes.
MassProperties cylinder_shell(double mass_kg = kCylinderMassKg, double diameter_m = kCylinderDiameterM,
                              double length_m = kCylinderLengthM);

//! Self-capacitance [F] of a closed conducting cylinder (radius a = D/2, length L) from the
//! empirical fit C = eps0 a [8 + 4.1 (L/a)^0.76] (see mass.cpp), eps0 = 1 / (4 pi k_c).
double cylinder_capacitance_estimate(double diameter_m, double length_m, double k_c = kCoulomb);

//! Equal-sphere MSM model of the cylinder, positions from O: n (1..3) equal spheres on the
//! axis at the centres of n equal segments (n = 3: z = -3, 0, +3 m), the common radius
//! chosen so that the model's self-capacitance equals cylinder_capacitance_estimate().
//! Exactly axisymmetric (no torque about the axis); the field-fitted models below are better.
SphereSet<Eigen::Dynamic> cylinder_equal_sphere_model_from_center(int n_spheres, double k_c = kCoulomb);

//! The cylinder's default MSM model, positions from O: the volume MSM with n = 1, 2, 3 or 5
//! spheres least-squares fitted to the boundary-element force and torque (docs/fields.md;
//! the same numbers as python/touchless/data/models/cylinder-vmsm-N.toml, which carry the
//! provenance; a test checks they agree). Fitted at k_c = 8.99e9: the radii and positions
//! are geometric and do not depend on k_c.
SphereSet<Eigen::Dynamic> cylinder_msm_model_from_center(int n_spheres);

}  // namespace touchless
