// SPDX-License-Identifier: BSD-3-Clause
// Tabulated interactions (tabulated.hpp, docs/fields.md "Tabulated interactions"): the
// sampler against the engine's MSM, the table against the sampler on held-out points and its
// convergence order, the physics built in, the domain guard, the file checks, the key, and a
// run with a tabulated truth against the direct one.
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "touchless/mass.hpp"
#include "touchless/scenario.hpp"
#include "touchless/simulator.hpp"
#include "touchless/tabulated.hpp"

using namespace touchless;

namespace {

//! Table 3's 3-sphere model from the box-and-panel CM and the paper's one-sphere servicer.
SphereSet<Eigen::Dynamic> table3() { return msm_model<Eigen::Dynamic>(box_and_panel().cm_B_m, 3); }
SphereSet<Eigen::Dynamic> one_sphere(double R = 2.0) {
  return SphereSet<Eigen::Dynamic>(Eigen::VectorXd::Constant(1, R), Eigen::Matrix3Xd::Zero(3, 1));
}

std::shared_ptr<const TableData> make_table(const SphereSet<Eigen::Dynamic>& target,
                                            const SphereSet<Eigen::Dynamic>& servicer, const TableGrid& g) {
  TableData t = build_table(msm_sampler(target, servicer, kCoulomb), g, 2);
  t.key = table_key(target, servicer, kCoulomb, g);
  return std::make_shared<const TableData>(std::move(t));
}

TableGrid grid(int n_face, int n_radial, double r_min = 13.0, double r_max = 40.0, double focus = 0.5) {
  TableGrid g;
  g.r_min_m = r_min, g.r_max_m = r_max, g.n_face = n_face, g.n_radial = n_radial, g.radial_focus = focus;
  return g;
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("touchless_test_" + name)).string();
}

std::string read_bytes(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  std::ostringstream ss;
  ss << is.rdbuf();
  return ss.str();
}
void write_bytes(const std::string& path, const std::string& b) {
  std::ofstream os(path, std::ios::binary | std::ios::trunc);
  os.write(b.data(), std::streamsize(b.size()));
}

template <class E>
std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST_CASE("The table's sampler equals the engine's MSM (decomposition and capacitance)", "[tabulated]") {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int n_s : {1, 8}) {
    const SphereSet<Eigen::Dynamic> servicer = n_s == 1 ? one_sphere() : servicer_surface_model(2.0, n_s);
    const MsmInteraction<Eigen::Dynamic, Eigen::Dynamic> msm(table3(), servicer);
    const CoefficientFn f = msm_sampler(table3(), servicer, kCoulomb)();
    for (int k = 0; k < 20; ++k) {
      const Eigen::Vector3d p = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * (14.0 + k);
      double c[kTableStride];
      f(p, c);
      const auto a = msm.evaluate(p, 1.0, 0.0), b = msm.evaluate(p, 0.0, 1.0);
      using V = Eigen::Map<const Eigen::Vector3d>;
      const double Fs = a.F_ST_B.norm(), Ls = a.L_ST_B.norm();
      CHECK((V(c + TableChannel::F_SS) - a.F_SS_B).norm() <= 1e-12 * Fs);
      CHECK((V(c + TableChannel::F_ST) - a.F_ST_B).norm() <= 1e-12 * Fs);
      CHECK((V(c + TableChannel::F_TT) - a.F_TT_B).norm() <= 1e-12 * Fs);
      CHECK((V(c + TableChannel::L_SS) - a.L_SS_B).norm() <= 1e-12 * Ls);
      CHECK((V(c + TableChannel::L_ST) - a.L_ST_B).norm() <= 1e-12 * Ls);
      CHECK((V(c + TableChannel::L_TT) - a.L_TT_B).norm() <= 1e-12 * Ls);
      // Capacitance: charges at unit potentials; reciprocity C_ST = C_TS holds in the MSM too.
      const double C = a.q_S.sum();
      CHECK(c[TableChannel::C_SS] == Approx(a.q_S.sum()).epsilon(1e-12));
      CHECK(c[TableChannel::C_ST] == Approx(a.q_T.sum()).epsilon(1e-10));
      CHECK(c[TableChannel::C_ST] == Approx(b.q_S.sum()).epsilon(1e-10));
      CHECK(c[TableChannel::C_TT] == Approx(b.q_T.sum()).epsilon(1e-12));
      CHECK(std::abs(a.q_T.sum() - b.q_S.sum()) <= 1e-12 * C);
    }
  }
}

TEST_CASE("A table reproduces its nodes and converges at fourth order on held-out points", "[tabulated]") {
  const auto coarse = make_table(table3(), one_sphere(), grid(6, 6));
  const auto fine = make_table(table3(), one_sphere(), grid(12, 12));
  const CoefficientFn f = msm_sampler(table3(), one_sphere(), kCoulomb)();
  // At a node the interpolant is the sample (the Lagrange weights are 1 and 0 there), rounded
  // to single precision (2^-24 relative): the evaluation reads the float copy.
  const TabulatedInteraction ti(fine);
  for (const auto& [face, ia, ib, ir] : {std::array<int, 4>{0, 5, 7, 3}, {3, 1, 12, 9}, {5, 13, 2, 6}}) {
    const Eigen::Vector3d p = fine->node_position(face, ia, ib, ir);
    double c[kTableStride], ref[kTableStride];
    ti.coefficients(p, c);
    f(p, ref);
    for (int k = 0; k < kTableChannels; ++k) CHECK(std::abs(c[k] - ref[k]) <= 0x1p-24 * std::abs(ref[k]) * (1 + 1e-9));
  }
  const TableAccuracy a = measure_accuracy(TabulatedInteraction(coarse), f, 400, 7, 20e3, -20e3);
  const TableAccuracy b = measure_accuracy(TabulatedInteraction(fine), f, 400, 7, 20e3, -20e3);
  INFO("F " << a.F_rel_max << " -> " << b.F_rel_max << ", L " << a.L_rel_max << " -> " << b.L_rel_max << ", C "
            << a.C_rel_max << " -> " << b.C_rel_max);
  // Halving the steps in all three directions: fourth order divides the error by 16; allow 8.
  CHECK(a.F_rel_max / b.F_rel_max > 8);
  CHECK(a.L_rel_max / b.L_rel_max > 8);
  CHECK(a.C_rel_max / b.C_rel_max > 8);
  CHECK(b.F_rel_max < 1e-2);
}

TEST_CASE("The radial focus crowds the nodes towards r_min, where the error was largest", "[tabulated]") {
  // Nodes uniform in s = (r_min - a) / (r - a): the end nodes on the radii, the spacing growing
  // as (r - a)^2; focus 0 is u = r_min / r.
  const TableGrid g0 = grid(12, 12, 13.0, 40.0, 0.0), g5 = grid(12, 12, 13.0, 40.0, 0.5);
  TableData t0, t5;
  t0.grid = g0, t5.grid = g5;
  const double a = 0.5 * 13.0, s_min = (13.0 - a) / (40.0 - a);
  for (int ir : {0, 1, 5, 11, 12}) {
    const double s = s_min + ir * (1 - s_min) / 12;
    CHECK(t5.node_position(0, 4, 6, ir).norm() == Approx(a + (13.0 - a) / s).epsilon(1e-14));
    CHECK(t0.node_position(0, 4, 6, ir).norm() ==
          Approx(13.0 / (13.0 / 40.0 + ir * (1 - 13.0 / 40.0) / 12)).epsilon(1e-14));
  }
  CHECK(t5.node_position(0, 4, 6, 12).norm() == Approx(13.0).epsilon(1e-15));
  CHECK(t5.node_position(0, 4, 6, 0).norm() == Approx(40.0).epsilon(1e-15));
  // The innermost cell (node n_radial is r_min): 0.47 m against 0.78 m.
  const double inner0 = t0.node_position(0, 4, 6, 11).norm() - 13.0;
  const double inner5 = t5.node_position(0, 4, 6, 11).norm() - 13.0;
  CHECK(inner5 < 0.65 * inner0);
  // On the same nodes, the focused grid is more accurate next to r_min, where the error peaks
  // (the servicer 1.8 m from the panel tip); held-out points in 13-15 m.
  const CoefficientFn f = msm_sampler(table3(), one_sphere(), kCoulomb)();
  const TabulatedInteraction i0(make_table(table3(), one_sphere(), grid(24, 8, 13.0, 40.0, 0.0)));
  const TabulatedInteraction i5(make_table(table3(), one_sphere(), grid(24, 8, 13.0, 40.0, 0.5)));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01;
  std::uniform_real_distribution<double> r01(13.0, 15.0);
  double e0 = 0, e5 = 0, ref[kTableStride], c[kTableStride];
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p = Eigen::Vector3d(n01(rng), n01(rng), n01(rng)).normalized() * r01(rng);
    f(p, ref);
    const Eigen::Map<const Eigen::Vector3d> F_ref(ref + TableChannel::F_SS);
    i0.coefficients(p, c);
    e0 = std::max(e0, (Eigen::Map<const Eigen::Vector3d>(c + TableChannel::F_SS) - F_ref).norm() / F_ref.norm());
    i5.coefficients(p, c);
    e5 = std::max(e5, (Eigen::Map<const Eigen::Vector3d>(c + TableChannel::F_SS) - F_ref).norm() / F_ref.norm());
  }
  INFO("F_SS error in 13-15 m: focus 0 " << e0 << ", focus 0.5 " << e5);
  CHECK(e5 < 0.4 * e0);  // measured 2.6e-4 against 1.4e-3
  // Out of range: named.
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, 13.0, 40.0, 0.995), 11.0); })
            .find("table.radial_focus = 0.995") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, 13.0, 40.0, -0.1), 11.0); })
            .find("table.radial_focus = -0.1") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, 13.0, 40.0, std::nan("")), 11.0); })
            .find("table.radial_focus") == 0);
}

TEST_CASE("Exact physics of a table: quadratic in the potentials, symmetric capacitance, far-field decay",
          "[tabulated]") {
  const auto t = make_table(table3(), one_sphere(), grid(8, 8, 13.0, 200.0));
  const TabulatedInteraction ti(t);
  const Eigen::Vector3d p(3.0, 16.0, -5.0);
  const auto r1 = ti.evaluate(p, 2e4, -2e4), r2 = ti.evaluate(p, -1.3e4, 7e3);
  // Same decomposition whatever the potentials; force and torque are its quadratic forms.
  CHECK(r1.L_ST_B == r2.L_ST_B);
  CHECK((r2.L_T_B - r2.torque(-1.3e4, 7e3)).norm() <= 1e-15 * r2.L_T_B.norm());
  CHECK(r1.F_S_B == -r1.F_T_B);
  CHECK(r1.C_F(0, 1) == r1.C_F(1, 0));
  CHECK(r1.q_S[0] == Approx(r1.C_F(0, 0) * 2e4 - r1.C_F(0, 1) * 2e4));
  // Far field: F_ST r^2 tends to the point-charge limit -C_S C_T / (k_c ... ) scaled: its
  // magnitude times r^2 is nearly constant between 150 m and 200 m (monopole decay).
  const Eigen::Vector3d d = p.normalized();
  const auto a = ti.evaluate(150.0 * d, 1, 1), b = ti.evaluate(199.0 * d, 1, 1);
  CHECK(a.F_ST_B.norm() * 150.0 * 150.0 == Approx(b.F_ST_B.norm() * 199.0 * 199.0).epsilon(0.02));
  // Coulomb: k_c F_ST r^2 = k_c^2 C_S C_T (isolated capacitances C = R / k_c) in the far field.
  const double C_S = 2.0 / kCoulomb;
  CHECK(b.C_F(0, 0) == Approx(C_S).epsilon(0.02));
  CHECK(b.F_ST_B.norm() * 199.0 * 199.0 == Approx(kCoulomb * b.C_F(0, 0) * b.C_F(1, 1)).epsilon(0.03));
}

TEST_CASE("A table never extrapolates: positions outside the shell are refused, naming the position",
          "[tabulated]") {
  const TabulatedInteraction ti(make_table(table3(), one_sphere(), grid(4, 3)));
  TabulatedResult r;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 12.9, 0), Eigen::Vector3d(30, 30, 0), Eigen::Vector3d(0, 0, 0)}) {
    const std::string m = message_of<OutsideTable>([&] { ti.evaluate(p, 1e4, -1e4, r); });
    CHECK(m.find("r_ST_B = ") == 0);
    CHECK(m.find("outside the table's domain [13, 40] m") != std::string::npos);
  }
  CHECK(message_of<InvalidInput>([&] { ti.evaluate(Eigen::Vector3d(NAN, 20, 0), 1e4, -1e4, r); })
            .find("r_ST_B[0] = nan") == 0);
  CHECK(message_of<InvalidInput>([&] { ti.evaluate(Eigen::Vector3d(0, 20, 0), 2e9, -1e4, r); }).find("phi_S") == 0);
  ti.evaluate(Eigen::Vector3d(0, 13.0, 0), 1e4, -1e4, r);  // the radii themselves are inside
  ti.evaluate(Eigen::Vector3d(0, 0, -40.0), 1e4, -1e4, r);
  // ... up to rounding (found by fuzz_table: a direction scaled to r_min came out 1 ulp short),
  // but not a nanometre beyond.
  ti.evaluate(Eigen::Vector3d(0, 13.0 * (1 - 1e-15), 0), 1e4, -1e4, r);
  ti.evaluate(Eigen::Vector3d(40.0 * (1 + 1e-15), 0, 0), 1e4, -1e4, r);
  CHECK_THROWS_AS(ti.evaluate(Eigen::Vector3d(0, 13.0 - 1e-9, 0), 1e4, -1e4, r), OutsideTable);
  CHECK_THROWS_AS(ti.evaluate(Eigen::Vector3d(0, 0, 40.0 + 1e-9), 1e4, -1e4, r), OutsideTable);
}

TEST_CASE("Bad domains and resolutions are refused, naming the field", "[tabulated]") {
  const double contact = contact_distance_m(table3(), one_sphere());
  CHECK(contact > 11.0);
  CHECK(contact < 13.0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, contact - 0.1), contact); })
            .find("table.r_min_m = ") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, contact - 0.1), contact); }).find("inside contact") !=
        std::string::npos);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(3, 8), contact); }).find("table.n_face = 3") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 2), contact); }).find("table.n_radial = 2") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(8, 8, 20.0, 15.0), contact); }).find("table.r_max_m") == 0);
  CHECK(message_of<InvalidInput>([&] { validate_grid(grid(256, 1024), contact); }).find("4 GiB") != std::string::npos);
}

TEST_CASE("Table files: round trip, and truncated, corrupted or other-version files named with their fault",
          "[tabulated]") {
  auto t = std::make_shared<TableData>(*make_table(table3(), one_sphere(), grid(4, 3)));
  t->description = "test table";
  t->accuracy.F_rel_max = 1.5e-6;
  const std::string path = temp_path("roundtrip.tltab");
  save_table(*t, path);
  const TableData back = load_table(path);
  CHECK(back.values == t->values);
  CHECK(back.key == t->key);
  CHECK(back.description == "test table");
  CHECK(back.accuracy.F_rel_max == 1.5e-6);
  CHECK(back.path == path);
  const std::string bytes = read_bytes(path);
  const auto fault = [&](const std::string& b) {
    write_bytes(path, b);
    return message_of<InvalidInput>([&] { load_table(path); });
  };
  CHECK(fault(bytes.substr(0, bytes.size() - 100)).find("truth_table = " + path + ": truncated") == 0);
  CHECK(fault(bytes.substr(0, 30)).find("truncated") != std::string::npos);
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x10;
  CHECK(fault(flipped).find(path + ": corrupted: the checksum") != std::string::npos);
  CHECK(back.grid.radial_focus == t->grid.radial_focus);
  std::string v4 = bytes;
  v4[8] = 4;  // the format version field follows the 8-byte magic
  CHECK(fault(v4).find("format version 4; this build reads versions 1 to 3") != std::string::npos);
  CHECK(fault("hello world, not a table").find("not a touchless table file") != std::string::npos);
  CHECK(fault(bytes + "x").find("trailing bytes") != std::string::npos);
  std::filesystem::remove(path);
  CHECK(message_of<InvalidInput>([&] { load_table(path); }).find("cannot open") != std::string::npos);
}

TEST_CASE("The evaluation's single-precision copy: shared, not copied with the table, and range-checked",
          "[tabulated]") {
  const auto t = make_table(table3(), one_sphere(), grid(4, 3));
  const TabulatedInteraction a(t), b(t);
  // One float copy per table, whatever the number of interactions on it.
  CHECK(t->float_values.get(t->values) == t->float_values.get(t->values));
  const Eigen::Vector3d p(5.0, -14.0, 9.0);
  double ca[kTableStride], cb[kTableStride];
  a.coefficients(p, ca);
  b.coefficients(p, cb);
  for (int k = 0; k < kTableChannels; ++k) CHECK(ca[k] == cb[k]);
  // A copy starts without the float copy: its changed values are the ones evaluated.
  auto doubled = std::make_shared<TableData>(*t);
  for (double& v : doubled->values) v *= 2.0;
  double cd[kTableStride];
  TabulatedInteraction(doubled).coefficients(p, cd);
  for (int k = 0; k < kTableChannels; ++k) CHECK(cd[k] == 2.0 * ca[k]);  // exact: scaling by 2 commutes with rounding
  // Assigned over a table whose float copy exists: the new values are the ones evaluated.
  auto reassigned = std::make_shared<TableData>(*t);
  TabulatedInteraction before(reassigned);
  *reassigned = *doubled;
  double cr[kTableStride];
  TabulatedInteraction(reassigned).coefficients(p, cr);
  for (int k = 0; k < kTableChannels; ++k) CHECK(cr[k] == cd[k]);
  // A channel single precision would lose is refused, naming it; in a file, as a fault.
  auto tiny = std::make_shared<TableData>(*t);
  for (std::size_t i = TableChannel::L_TT; i < tiny->values.size(); i += kTableStride) tiny->values[i] *= 1e-30;
  CHECK(message_of<InvalidInput>([&] { TabulatedInteraction x(tiny); }).find("table.values[channel 15]") == 0);
  const std::string path = temp_path("tiny.tltab");
  save_table(*tiny, path);
  CHECK(message_of<InvalidInput>([&] { load_table(path); }).find(path + ": corrupted: channel 15") !=
        std::string::npos);
  std::filesystem::remove(path);
}

namespace {
std::uint64_t fnv1a(const std::string& b) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : b) h = (h ^ c) * 1099511628211ULL;
  return h;
}
}  // namespace

TEST_CASE("Version 1 and 2 files (no focus; version 1 no source) still load, with their keys", "[tabulated]") {
  // Versions 1 and 2 had no radial focus: their grids are u = r_min / r (focus 0).
  TableData t = *make_table(table3(), one_sphere(), grid(4, 3, 13.0, 40.0, 0.0));
  t.description = "v1";
  const std::string b = serialize_table(t);
  // Version 2 inserts u32 length + the source after the description, version 3 the f64 focus
  // after the source; version 1 has neither.
  const std::size_t desc_at = 8 + 4 + 4 + 8 + 5 * 8 + 4 * 4 + 8 + 6 * 8;
  REQUIRE(b.substr(desc_at + 4, 2) == "v1");
  const std::size_t src_at = desc_at + 4 + 2;
  REQUIRE(b.substr(src_at + 4, 3) == "msm");
  const std::size_t focus_at = src_at + 4 + 3;
  const std::size_t body_end = b.size() - 8;  // before the checksum
  const auto finish = [](std::string f, char version) {
    f[8] = version;
    const std::uint64_t sum = fnv1a(f);
    f.append(reinterpret_cast<const char*>(&sum), 8);
    return f;
  };
  const std::string v2 = finish(b.substr(0, focus_at) + b.substr(focus_at + 8, body_end - focus_at - 8), 2);
  const std::string v1 = finish(b.substr(0, src_at) + b.substr(focus_at + 8, body_end - focus_at - 8), 1);
  for (const auto& [bytes, name] : {std::pair{v1, "v1.tltab"}, std::pair{v2, "v2.tltab"}}) {
    INFO(name);
    const TableData back = parse_table(bytes, name);
    CHECK(back.source == "msm");
    CHECK(back.grid.radial_focus == 0.0);
    CHECK(back.key == t.key);
    CHECK(back.values == t.values);
    const Eigen::Vector3d p(3.0, -14.0, 9.0);
    double c1[kTableStride], c2[kTableStride];
    TabulatedInteraction(std::make_shared<const TableData>(back)).coefficients(p, c1);
    TabulatedInteraction(std::make_shared<const TableData>(t)).coefficients(p, c2);
    for (int k = 0; k < kTableChannels; ++k) CHECK(c1[k] == c2[k]);
  }
}

TEST_CASE("Tables from node values, and a fine table corrected by a coarse one", "[tabulated]") {
  const TableGrid fine = grid(16, 8), coarse = grid(12, 6);
  const auto A = make_table(table3(), one_sphere(), fine);
  // table_from_values at the nodes gives the sampler's table exactly.
  const Eigen::Matrix3Xd P = table_node_positions(coarse);
  REQUIRE(P.cols() == coarse.nodes());
  const CoefficientFn fA = msm_sampler(table3(), one_sphere(), kCoulomb)();
  const SphereSet<Eigen::Dynamic> two = msm_model<Eigen::Dynamic>(box_and_panel().cm_B_m, 2);
  const CoefficientFn fB = msm_sampler(two, one_sphere(), kCoulomb)();
  std::vector<double> a_vals(P.cols() * kTableChannels), d_vals(P.cols() * kTableChannels);
  double a[kTableStride], b[kTableStride];
  for (Eigen::Index k = 0; k < P.cols(); ++k) {
    fA(P.col(k), a);
    fB(P.col(k), b);
    for (int c = 0; c < kTableChannels; ++c) {
      a_vals[k * kTableChannels + c] = a[c];
      d_vals[k * kTableChannels + c] = b[c] - a[c];
    }
  }
  CHECK(table_from_values(coarse, a_vals.data(), P.cols()).values == make_table(table3(), one_sphere(), coarse)->values);
  CHECK_THROWS_AS(table_from_values(coarse, a_vals.data(), P.cols() - 1), InvalidInput);
  a_vals[5] = std::nan("");
  CHECK_THROWS_AS(table_from_values(coarse, a_vals.data(), P.cols()), NumericalError);
  // A zero correction leaves the base as it is.
  const std::vector<double> zero(P.cols() * kTableChannels, 0.0);
  CHECK(corrected_table(*A, table_from_values(coarse, zero.data(), P.cols())).values == A->values);
  // Table 3 (3 spheres) + the coarse (2-sphere - 3-sphere) difference is close to the
  // 2-sphere model itself: far closer than the 3-sphere table is.
  const TabulatedInteraction AB(
      std::make_shared<const TableData>(corrected_table(*A, table_from_values(coarse, d_vals.data(), P.cols()))));
  const TabulatedInteraction A_only(A);
  const TableAccuracy e_corrected = measure_accuracy(AB, fB, 300, 7, 20e3, -20e3);
  const TableAccuracy e_base = measure_accuracy(A_only, fB, 300, 7, 20e3, -20e3);
  INFO("F: corrected " << e_corrected.F_rel_max << ", uncorrected " << e_base.F_rel_max);
  CHECK(e_corrected.F_rel_max < 0.05 * e_base.F_rel_max);
  CHECK(e_corrected.L_rel_max < 0.2 * e_base.L_rel_max);
  // The correction must cover the base's domain.
  CHECK_THROWS_AS(corrected_table(*A, table_from_values(grid(12, 6, 13.0, 39.0), zero.data(), P.cols())), InvalidInput);
}

TEST_CASE("A table of another source is keyed by the scenario's target, CM, servicer and grid", "[tabulated]") {
  Scenario s = preset("fig8");
  const TableGrid g = grid(8, 8);
  const std::uint64_t k = source_table_key(s, g, "bem-corrected;x");
  CHECK(k == source_table_key(s, g, "bem-corrected;x"));
  CHECK(k != source_table_key(s, g, "bem-corrected;y"));
  CHECK(k != source_table_key(s, grid(8, 9), "bem-corrected;x"));
  Scenario o = s;
  o.offset_mass = OffsetMass::XEdge;
  CHECK(k != source_table_key(o, g, "bem-corrected;x"));
  o = s;
  o.servicer_radius_m = 2.5;
  CHECK(k != source_table_key(o, g, "bem-corrected;x"));
  o = s;
  o.k_c = 9e9;
  CHECK(k != source_table_key(o, g, "bem-corrected;x"));
  o = s;
  o.target = TargetKind::Cylinder;
  CHECK(k != source_table_key(o, g, "bem-corrected;x"));
  // The truth model does not enter: the source replaces it.
  o = s;
  o.truth_spheres = 2;
  CHECK(k == source_table_key(o, g, "bem-corrected;x"));
  // The run checks a source table's key against its scenario.
  TableData t = *make_table(scenario_truth_target(s), scenario_truth_servicer(s), grid(8, 8, 13.0, 40.0));
  t.source = "bem-corrected;x";
  t.key = source_table_key(s, t.grid, t.source);
  const std::string path = temp_path("source.tltab");
  save_table(t, path);
  s.truth_table = path;
  s.hours = 0.05;
  CHECK_NOTHROW(scenario_tabulated_truth(s));
  s.offset_mass = OffsetMass::XEdge;
  CHECK(message_of<InvalidInput>([&] { scenario_tabulated_truth(s); }).find("built for another target") !=
        std::string::npos);
  std::filesystem::remove(path);
}

TEST_CASE("The key changes with everything that defines a table", "[tabulated]") {
  const TableGrid g = grid(8, 8);
  const std::uint64_t k = table_key(table3(), one_sphere(), kCoulomb, g);
  CHECK(k == table_key(table3(), one_sphere(), kCoulomb, g));
  CHECK(k != table_key(table3(), one_sphere(2.5), kCoulomb, g));
  CHECK(k != table_key(table3(), servicer_surface_model(2.0, 8), kCoulomb, g));
  CHECK(k != table_key(msm_model<Eigen::Dynamic>(box_and_panel().cm_B_m, 2), one_sphere(), kCoulomb, g));
  CHECK(k != table_key(msm_model<Eigen::Dynamic>(box_and_panel(OffsetMass::XEdge).cm_B_m, 3), one_sphere(), kCoulomb, g));
  CHECK(k != table_key(table3(), one_sphere(), 9e9, g));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(8, 9)));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(9, 8)));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(8, 8, 13.5)));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(8, 8, 13.0, 41.0)));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(8, 8, 13.0, 40.0, 0.4)));
  CHECK(k != table_key(table3(), one_sphere(), kCoulomb, grid(8, 8, 13.0, 40.0, 0.0)));
}

TEST_CASE("fig8 with a tabulated truth follows the direct truth; a mismatched table is refused", "[tabulated]") {
  Scenario s = preset("fig8");
  s.hours = 6;
  // The default resolution (48 x 48 per face, 24 radial): docs/fields.md measures its error.
  const TableGrid g = grid(48, 24, 13.0, 40.0);
  TableData t = build_scenario_table(s, g, 2, {}, 500);
  INFO("held-out F " << t.accuracy.F_rel_max << ", L " << t.accuracy.L_rel_max << ", C " << t.accuracy.C_rel_max);
  CHECK(t.accuracy.F_rel_max < 2e-4);
  CHECK(t.accuracy.L_rel_max < 2e-4);
  CHECK(t.accuracy.C_rel_max < 5e-6);
  const std::string path = temp_path("fig8.tltab");
  save_table(t, path);
  const Result direct = simulate(s);
  Scenario st = s;
  st.truth_table = path;
  const Result tab = simulate(st);
  REQUIRE(tab.completed);
  REQUIRE(tab.size() == direct.size());
  const Eigen::Index n = direct.size() - 1;
  INFO("T direct " << direct.T_J[n] << ", tabulated " << tab.T_J[n]);
  CHECK(std::abs(tab.T_J[n] - direct.T_J[n]) <= 1e-6 * direct.T_J[n]);
  CHECK(tab.stats.switches == direct.stats.switches);
  // Another offset mass moves the CM: the table does not describe that truth.
  Scenario other = st;
  other.offset_mass = OffsetMass::XEdge;
  const std::string m = message_of<InvalidInput>([&] { simulate(other); });
  CHECK(m.find("truth_table = " + path + ": built for another") == 0);
  other = st;
  other.servicer_spheres = 8;
  CHECK(message_of<InvalidInput>([&] { simulate(other); }).find("built for another") != std::string::npos);
  // validate() does not read the file: a scenario (a saved result's) stays valid without it.
  CHECK_NOTHROW(validate(other));
  std::filesystem::remove(path);
}
