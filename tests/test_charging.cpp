// SPDX-License-Identifier: BSD-3-Clause
// Charging dynamics (docs/charging.md): the current laws against their closed forms, the
// implicit propagation against exact solutions, conservation, the MSM capacitance, equilibria
// against an independent root, stability at large output steps, the tracking loop, validation.
#include <catch2/catch.hpp>
#include <cmath>

#include "touchless/charging.hpp"
#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

using namespace touchless;
using namespace touchless::charging;

namespace {

constexpr double q = 1.602176634e-19, me = 9.1093837015e-31, mp = 1.6726219e-27, pi = 3.141592653589793;

//! The example: quiet GEO plasma, sunlit, both craft at GEO speed.
System example(bool sunlit = true, bool beam = false) {
  System s;
  s.servicer = Craft{2.2253e-10, 50.27, sunlit ? 12.57 : 0.0, 3074.66};
  s.target = Craft{2.78e-10, 64.0, sunlit ? 24.0 : 0.0, 3074.66};
  if (beam) s.beam = Beam{20e3, 250e-6, 0.9};
  return s;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

}  // namespace

TEST_CASE("plasma, photo and beam currents equal their closed forms") {
  const Plasma p;
  const double A = 50.27;
  const double Ie0 = 0.25 * A * q * p.n_e_m3 * std::sqrt(8 * q * p.T_e_eV / (pi * me));
  CHECK(rel(plasma_electron_current_A(p, A, 0.0), -Ie0) < 1e-14);
  CHECK(rel(plasma_electron_current_A(p, A, -p.T_e_eV), -Ie0 / std::exp(1.0)) < 1e-14);
  CHECK(rel(plasma_electron_current_A(p, A, p.T_e_eV), -2 * Ie0) < 1e-14);  // OML attraction doubles at phi = T
  // Continuous at phi = 0 from both sides.
  CHECK(rel(plasma_electron_current_A(p, A, 1e-9), plasma_electron_current_A(p, A, -1e-9)) < 1e-11);

  const Craft c{2e-10, A, 10.0, 3074.66};
  const double wi = std::sqrt(8 * q * p.T_i_eV / (pi * mp));
  REQUIRE(wi > c.speed_m_s);  // thermal regime at GEO
  const double Ii0 = 0.25 * A * q * p.n_i_m3 * wi;
  CHECK(rel(plasma_ion_current_A(p, c, -p.T_i_eV), 2 * Ii0) < 1e-14);
  CHECK(rel(plasma_ion_current_A(p, c, p.T_i_eV), Ii0 / std::exp(1.0)) < 1e-14);
  // Ram regime of the reference: the sunlit area times q n u, whatever the potential.
  Plasma ram = p;
  ram.T_i_eV = 1e-3;  // w_i = 490 m/s < u
  const double u = 3074.66;
  CHECK(rel(plasma_ion_current_A(ram, c, -5e3), 10.0 * q * ram.n_i_m3 * u) < 1e-14);
  CHECK(plasma_ion_current_A(ram, Craft{2e-10, A, 0.0, u}, -5e3) == 0.0);  // eclipse: no ram ions at all

  CHECK(rel(photoelectric_current_A(p, 10.0, -100.0), 10.0 * p.photo_current_A_m2) < 1e-15);
  CHECK(rel(photoelectric_current_A(p, 10.0, 2 * p.T_photo_eV), 10.0 * p.photo_current_A_m2 * std::exp(-2.0)) < 1e-14);

  // Beam: blocked at and past the cut-off, 1 - e^-1 one scale above it.
  CHECK(beam_gate(20e3, 10e3, -10e3) == 0.0);
  CHECK(beam_gate(20e3, 15e3, -5e3 + 1e-9) > 0.0);
  CHECK(rel(beam_gate(20e3, 5e3, -(15e3 - 20.0)), 1 - std::exp(-1.0)) < 1e-9);
  System s = example(false, true);
  const CurrentSet cs = currents(s, 0.0, 0.0);
  CHECK(rel(cs.servicer.electron_beam_A, 250e-6 * (1 - std::exp(-1e3))) < 1e-15);
  CHECK(rel(cs.target.electron_beam_A, -0.9 * cs.servicer.electron_beam_A) < 1e-15);
}

TEST_CASE("the drifting ion law reaches the thermal and ram limits continuously") {
  Plasma p;
  Craft c{2e-10, 40.0, 0.0, 0.0};
  // No drift: exactly the thermal OML flux (A/4 q n w), attracting as 1 - phi/T_i.
  const double thermal = plasma_ion_current_A(p, c, -300.0, IonLaw::Reference);
  CHECK(rel(plasma_ion_current_A(p, c, -300.0, IonLaw::Drifting), thermal) < 1e-12);
  // Fast drift: the ram flux onto the cross-section A/4, sunlit or not (the reference uses the sunlit area).
  p.T_i_eV = 1e-4;
  c.speed_m_s = 3e5;
  CHECK(rel(plasma_ion_current_A(p, c, 0.0, IonLaw::Drifting), 0.25 * 40.0 * q * p.n_i_m3 * 3e5) < 1e-6);
  CHECK(plasma_ion_current_A(p, c, 0.0, IonLaw::Reference) == 0.0);
  // Continuous in the drift across the series switch and the reference's thermal/ram boundary.
  p.T_i_eV = 5e2;
  const double vt = std::sqrt(2 * q * p.T_i_eV / mp);
  c.speed_m_s = vt * (1e-4 - 1e-12);
  const double a = plasma_ion_current_A(p, c, -10.0, IonLaw::Drifting);
  c.speed_m_s = vt * (1e-4 + 1e-12);
  CHECK(rel(plasma_ion_current_A(p, c, -10.0, IonLaw::Drifting), a) < 1e-12);
  double prev = 0;
  for (double s = 0.5; s <= 3.0; s += 0.01) {  // monotone in the drift, no jump
    c.speed_m_s = s * vt;
    const double I = plasma_ion_current_A(p, c, 0.0, IonLaw::Drifting);
    CHECK(I > prev);
    prev = I;
  }
}

TEST_CASE("propagation matches exact solutions, stiff or not, at any output spacing") {
  // Ions only, phi < 0: dphi/dt = I0 (1 - phi/T)/C, exponential approach towards +T.
  System s;
  s.plasma.n_e_m3 = 0, s.plasma.photo_current_A_m2 = 0;
  s.servicer = Craft{2e-10, 50.0, 0.0, 0.0};
  s.target = Craft{3e-10, 60.0, 0.0, 0.0};
  const double T = s.plasma.T_i_eV;
  const double I0S = 0.25 * 50.0 * q * s.plasma.n_i_m3 * std::sqrt(8 * q * T / (pi * mp));
  const double k = I0S / (2e-10 * T);
  Eigen::VectorXd t(4);
  t << 1e-6, 1e-3, 1e-2, 0.5 * std::log((T + 2e4) / T) / k;  // the last still below zero
  const auto phi = propagate(s, -2e4, -2e4, t);
  for (int i = 0; i < t.size(); ++i) CHECK(rel(phi(i, 0), T - (T + 2e4) * std::exp(-k * t(i))) < 1e-7);

  // Photoemission only, phi > 0 (time constant ~1 us at the start): e^{phi/T} = 1 + I0 t/(C T).
  System ph;
  ph.plasma.n_e_m3 = 0, ph.plasma.n_i_m3 = 0;
  ph.servicer = Craft{2.2253e-10, 50.27, 12.57, 0.0};
  ph.target = ph.servicer;
  const double I0 = 12.57 * ph.plasma.photo_current_A_m2, Tp = ph.plasma.T_photo_eV;
  Eigen::VectorXd tt(7);
  tt << 1e-6, 1e-5, 1e-4, 1e-3, 1.0, 10.0, 100.0;
  PropagationStats st;
  const auto phiP = propagate(ph, 1e-3, 1e-3, tt, {}, &st);
  for (int i = 0; i < tt.size(); ++i) {
    const double exact = Tp * std::log(std::exp(1e-3 / Tp) + I0 * tt(i) / (2.2253e-10 * Tp));
    CHECK(rel(phiP(i, 0), exact) < 1e-7);
  }
  CHECK(st.steps < 20000);  // tol^(1/3) step growth: not a step per microsecond
}

TEST_CASE("beam only with alpha = 1 conserves Q_S + Q_T, self- and mutual capacitance") {
  System s = example(false, true);
  s.plasma.n_e_m3 = 0, s.plasma.n_i_m3 = 0, s.plasma.photo_current_A_m2 = 0;
  s.beam.alpha = 1.0;
  Eigen::VectorXd t(5);
  t << 1e-6, 1e-4, 1e-2, 1.0, 100.0;
  for (int mutual = 0; mutual < 2; ++mutual) {
    if (mutual) {
      const MsmInteraction<3> msm(msm_model<3>(box_and_panel().cm_B_m, 3),
                                  SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
      s.C_F = msm_capacitance_F(msm, Eigen::Vector3d(0, 17.5, 0));
    }
    const Eigen::Matrix2d C = capacitance_matrix(s);
    const double Q0 = (C * Eigen::Vector2d(-1e3, 2e3)).sum();
    const auto phi = propagate(s, -1e3, 2e3, t);
    double moved = 0;
    for (int i = 0; i < t.size(); ++i) {
      const Eigen::Vector2d Q = C * phi.row(i).transpose();
      CHECK(std::abs(Q.sum() - Q0) <= 1e-12 * Q.cwiseAbs().sum());
      moved = std::max(moved, std::abs(phi(i, 1) - 2e3));
    }
    CHECK(moved > 5e3);  // the beam did move the charge (the test is not vacuous)
    // It throttles itself at its cut-off: E_b - (phi_S - phi_T) of a few scales.
    CHECK(phi(t.size() - 1, 0) - phi(t.size() - 1, 1) > 20e3 - 10 * kBeamCutoffScale_V);
  }
}

TEST_CASE("mutual-capacitance potentials equal the MSM solution at the same charges") {
  const MassProperties mp_ = box_and_panel();
  const MsmInteraction<3> msm(msm_model<3>(mp_.cm_B_m, 3), SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  for (const Eigen::Vector3d& r : {Eigen::Vector3d(17.5, 0, 0), Eigen::Vector3d(3, -12, 9), Eigen::Vector3d(0, 0, 30)}) {
    const Eigen::Matrix2d C = msm_capacitance_F(msm, r);
    CHECK(C(0, 1) < 0);
    CHECK(std::abs(C(0, 1) - C(1, 0)) < 1e-12 * C(0, 0));  // reciprocity
    const Eigen::Vector2d Q(3e-6, -5e-6);
    const Eigen::Vector2d phi = C.inverse() * Q;
    const auto res = msm.evaluate(r, phi(0), phi(1));
    CHECK(std::abs(res.q_S.sum() - Q(0)) < 1e-12 * Q.norm());
    CHECK(std::abs(res.q_T.sum() - Q(1)) < 1e-12 * Q.norm());
    // Self-capacitance of the servicer sphere is R / k_c; the mutual term raises it.
    CHECK(C(0, 0) > 2.0 / kCoulomb);
  }
}

TEST_CASE("equilibria: independent root in eclipse, the same for both craft; none with ram ions in eclipse") {
  System s = example(false);
  s.plasma.T_e_eV = 1.2e4, s.plasma.T_i_eV = 6e3;
  const Equilibrium eq = equilibrium(s);
  REQUIRE(eq.found);
  // Independent Newton on I_e0 e^{x/T_e} = I_i0 (1 - x/T_i) (areas cancel: the same for both craft).
  const Plasma& p = s.plasma;
  const double a = p.n_e_m3 * std::sqrt(8 * q * p.T_e_eV / (pi * me)), b = p.n_i_m3 * std::sqrt(8 * q * p.T_i_eV / (pi * mp));
  double x = -1e4;
  for (int i = 0; i < 100; ++i) {
    const double f = a * std::exp(x / p.T_e_eV) - b * (1 - x / p.T_i_eV);
    const double d = a * std::exp(x / p.T_e_eV) / p.T_e_eV + b / p.T_i_eV;
    x -= f / d;
  }
  CHECK(rel(eq.phi_V(0), x) < 1e-12);
  CHECK(rel(eq.phi_V(1), x) < 1e-12);
  CHECK(x < -2.5e4);  // about -28 kV in this plasma
  // The propagated potentials settle there too.
  Eigen::VectorXd t(1);
  t << 200.0;
  CHECK(rel(propagate(s, 0, 0, t)(0, 0), x) < 1e-8);

  System ram = example(false);
  ram.plasma.T_i_eV = 1.0, ram.plasma.ion_bulk_speed_m_s = 4e5;
  const Equilibrium none = equilibrium(ram);
  CHECK_FALSE(none.found);
  CHECK(none.reason.find("no potential") != std::string::npos);
  ram.laws.ion = IonLaw::Drifting;  // the corrected law has ram ions in eclipse: an equilibrium exists
  CHECK(equilibrium(ram).found);
}

TEST_CASE("sunlit case at 0.1 s output steps gives the converged equilibrium") {
  const System s = example(true);
  const Equilibrium eq = equilibrium(s);
  REQUIRE(eq.found);
  CHECK(eq.phi_V(0) > 3.0);
  CHECK(eq.phi_V(0) < 4.0);  // a few volts positive
  const CurrentSet c = currents(s, eq.phi_V(0), eq.phi_V(1));
  CHECK(std::abs(c.servicer.total_A()) < 1e-12 * std::abs(c.servicer.photoelectric_A));
  CHECK(std::abs(c.target.total_A()) < 1e-12 * std::abs(c.target.photoelectric_A));
  Eigen::VectorXd t(20);
  for (int i = 0; i < 20; ++i) t(i) = 0.1 * (i + 1);
  const auto phi = propagate(s, 0.0, 0.0, t);
  for (int i = 0; i < 20; ++i) {
    CHECK(rel(phi(i, 0), eq.phi_V(0)) < 1e-9);
    CHECK(rel(phi(i, 1), eq.phi_V(1)) < 1e-9);
  }
}

TEST_CASE("tracking loop: reaches phi_S = phi_T = -20 kV with the emitter; saturates with a weak beam in sunlight") {
  System s = example(true);
  s.tracking.on = true;
  s.tracking.phi_S_cmd_V = -20e3, s.tracking.phi_T_cmd_V = -20e3;
  s.tracking.beam_current_max_A = 2e-3, s.tracking.emitter_current_max_A = 2e-3;
  Equilibrium eq = equilibrium(s);
  REQUIRE(eq.found);
  CHECK(std::abs(eq.phi_V(0) + 20e3) < 1e-6);
  CHECK(std::abs(eq.phi_V(1) + 20e3) < 1e-6);
  Eigen::VectorXd t(1);
  t << 0.05;
  const auto phi = propagate(s, 0.0, 0.0, t);
  CHECK(std::abs(phi(0, 0) + 20e3) < 1e-3);
  CHECK(std::abs(phi(0, 1) + 20e3) < 1e-3);
  // The sunlit target emits 480 uA of photoelectrons at phi < 0: 100 uA cannot hold -20 kV.
  s.tracking.beam_current_max_A = 1e-4;
  eq = equilibrium(s);
  REQUIRE(eq.found);
  CHECK(eq.phi_V(1) > -1e3);
  // ... while the servicer still reaches its own command, also through the mutual capacitance.
  const MsmInteraction<3> msm(msm_model<3>(box_and_panel().cm_B_m, 3),
                              SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  s.C_F = msm_capacitance_F(msm, Eigen::Vector3d(0, 17.5, 0));
  for (const double cmd : {20e3, -20e3}) {
    s.tracking.phi_S_cmd_V = cmd;
    eq = equilibrium(s);
    REQUIRE(eq.found);
    CHECK(std::abs(eq.phi_V(0) - cmd) < 1e-6);
    CHECK(eq.phi_V(1) > -1e3);
  }
}

TEST_CASE("invalid inputs name the field and value") {
  auto throws_with = [](System s, const std::string& text) {
    try {
      validate(s);
    } catch (const InvalidInput& e) {
      CHECK(std::string(e.what()).find(text) != std::string::npos);
      return;
    }
    FAIL("no InvalidInput for " << text);
  };
  System s;
  s.plasma.n_e_m3 = -1;
  throws_with(s, "plasma.n_e_m3 = -1");
  s = System{};
  s.plasma.T_i_eV = 0;
  throws_with(s, "plasma.T_i_eV = 0");
  s = System{};
  s.beam.alpha = 1.5;
  throws_with(s, "beam.alpha = 1.5");
  s = System{};
  s.target.capacitance_F = -2e-10;
  throws_with(s, "target.capacitance_F");
  s = System{};
  s.servicer.sunlit_area_m2 = 60;
  throws_with(s, "servicer.sunlit_area_m2 = 60");
  Eigen::VectorXd t(1);
  t << 1.0;
  CHECK_THROWS_AS(propagate(System{}, std::nan(""), 0.0, t), InvalidInput);
}
