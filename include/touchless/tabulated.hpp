// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Tabulated interaction (docs/fields.md "Tabulated interactions"): the servicer is a sphere
// and the target is rigid, so the interaction's potential decomposition
//     F(p) = phi_S^2 F_SS(p) + phi_S phi_T F_ST(p) + phi_T^2 F_TT(p),  L(p) likewise,
// and the capacitance matrix C(p) depend only on the servicer centre p [m] (from the target
// CM, in B). These 21 smooth functions (9 + 9 vector components, C_SS, C_ST, C_TT) are
// sampled once on a shell r_min <= |p| <= r_max and interpolated.
// The samples are kept in double (files, composition); the evaluation interpolates a
// single-precision copy: its rounding (6e-8 relative) is far below the interpolation error
// (1e-4..1e-6, docs/fields.md), and it halves the memory the stencil reads.
//
// Representation: direction on an equiangular cubed sphere (6 faces, n_face cells along an
// edge, one ghost node beyond every face edge so that every stencil stays on one face),
// radius uniform in s = (r_min - a) / (|p| - a), a = radial_focus * r_min (u = r_min / |p| for
// a = 0; n_radial cells, one-sided stencils at the ends), local
// tricubic Lagrange interpolation (64 nodes). The known far-field powers are scaled out
// before sampling: F and L are stored times (r / r_min)^2, C_ST times r / r_min, so the
// stored functions stay bounded as u -> 0 and the decay is exact by construction. The
// potential decomposition (exactly quadratic in the potentials) and the symmetric
// capacitance (one C_ST) hold by construction. Outside the shell evaluate() throws
// InvalidInput naming the position: the table never extrapolates.
//
// The table is immutable and shared (std::shared_ptr) by every interaction built on it,
// so one process holds one copy whatever its number of threads or runs.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "touchless/errors.hpp"
#include "touchless/msm.hpp"

namespace touchless {

struct Scenario;

//! Version 2 adds the source (how the node values were obtained), version 3 the radial focus;
//! versions 1 (MSM tables) and 2 are still read (focus 0).
inline constexpr std::uint32_t kTableFormatVersion = 3;
//! Version of the key's hash layout (unchanged by formats 2 and 3: older files keep their keys;
//! a nonzero radial focus is hashed as an extra field).
inline constexpr std::uint32_t kTableKeySchema = 1;
inline constexpr int kTableChannels = 21;  //!< F_SS, F_ST, F_TT, L_SS, L_ST, L_TT (3 each), C_SS, C_ST, C_TT
inline constexpr int kTableStride = 24;    //!< doubles per node (padded for SIMD pairs)

//! Channel offsets of one node's coefficients.
struct TableChannel {
  static constexpr int F_SS = 0, F_ST = 3, F_TT = 6, L_SS = 9, L_ST = 12, L_TT = 15, C_SS = 18, C_ST = 19,
                       C_TT = 20;
};

//! Domain and resolution of a table.
struct TableGrid {
  double r_min_m = 12.5;  //!< [m] inner radius of the shell (servicer centre from the target CM)
  double r_max_m = 40.0;  //!< [m] outer radius
  int n_face = 48;        //!< cells along a cube-face edge (angular step 90 deg / n_face)
  int n_radial = 24;      //!< cells in s = (r_min - a) / (r - a), a = radial_focus * r_min
  //! Focus of the radial coordinate as a fraction of r_min, in [0, 0.99]: the radial node
  //! spacing grows as (r - a)^2, so a focus crowds the nodes towards r_min, where the functions
  //! vary on the scale of the gap to the target; 0.5 balances that against the outer cells
  //! (docs/fields.md "Error and convergence"). 0 gives u = r_min / r (format versions 1, 2).
  double radial_focus = 0.5;
  int na() const { return n_face + 3; }  //!< nodes along a face edge, ghosts included
  int nr() const { return n_radial + 1; }
  long nodes() const { return 6L * na() * na() * nr(); }
  double focus_m() const { return radial_focus * r_min_m; }  //!< [m] a
  double s_min() const { return (r_min_m - focus_m()) / (r_max_m - focus_m()); }  //!< s at r_max (node 0)
};

//! Error of a table against the model it replaces on points that were not nodes.
struct TableAccuracy {
  long n_points = 0;         //!< held-out points (random, uniform in direction and in r)
  double phi_S_V = 0;        //!< [V] |phi_S| of the force/torque comparison (both signs)
  double phi_T_V = 0;        //!< [V] phi_T of the comparison
  double F_rel_max = 0;      //!< max |F_tab - F| / |F|
  double L_rel_max = 0;      //!< max |L_tab - L| / max(|L|, 1 % of the median |L|)
  double L_ST_rel_max = 0;   //!< the same for the switching-function term L_ST
  double C_rel_max = 0;      //!< max |C_tab - C|_ij / max |C|_ij
};

//! The node values in single precision: the copy the evaluation reads (half the memory
//! traffic of doubles; docs/fields.md "Speed and memory"). Built once, on first use, and shared
//! by every interaction on the table. A copy of a TableData starts without it, and an assigned
//! one drops it, so changed values are never evaluated stale (interactions already built keep
//! the copy they share).
class TableFloatValues {
 public:
  TableFloatValues() = default;
  TableFloatValues(const TableFloatValues&) {}
  TableFloatValues& operator=(const TableFloatValues&) {  // the values change: drop the copy
    std::lock_guard<std::mutex> lock(mutex_);
    f_.reset();
    return *this;
  }
  //! The float copy of `values` (built under a lock on first call). InvalidInput naming the
  //! channel when a channel's largest |value| is outside [1e-30, 1e30] (and not 0): single
  //! precision would lose it.
  std::shared_ptr<const std::vector<float>> get(const std::vector<double>& values) const;

 private:
  mutable std::mutex mutex_;
  mutable std::shared_ptr<const std::vector<float>> f_;
};

//! The stored table: grid, key, provenance, the node values.
struct TableData {
  std::uint64_t key = 0;           //!< hash of everything that defines the table (table_key)
  TableGrid grid;
  double servicer_radius_m = 0;    //!< [m] outer radius of the servicer model
  double contact_m = 0;            //!< [m] conservative contact distance (any direction)
  double k_c = kCoulomb;
  std::string description;         //!< model, servicer, source (text)
  //! How the values were obtained: "msm" (sampled from the MSM truth; the key hashes its
  //! spheres), or a self-describing source such as "bem-corrected;..." (fields.md: the key
  //! hashes this string with the scenario's target, true CM, servicer radius, k_c and grid).
  std::string source = "msm";
  TableAccuracy accuracy;
  std::vector<double> values;      //!< nodes() * kTableStride, node order (face, a, b, radial)
  std::string path;                //!< file it was loaded from (for messages); empty: in memory
  //! The evaluation's single-precision copy of `values` (do not change `values` once an
  //! interaction uses the table).
  TableFloatValues float_values;
  long index(int face, int ia, int ib, int ir) const {
    return (((long(face) * grid.na() + ia) * grid.na() + ib) * grid.nr() + ir) * kTableStride;
  }
  //! [m] position of a node (servicer centre from the target CM, in B).
  Eigen::Vector3d node_position(int face, int ia, int ib, int ir) const;
};

//! Throws InvalidInput naming `field` (e.g. "table.r_min_m") for a bad grid; contact_m is the
//! contact distance of the model (the inner radius must exceed it).
void validate_grid(const TableGrid& g, double contact_m, const std::string& field = "table");

//! Result of a tabulated evaluation (frame B, torque about the target CM). q_S, q_T are the
//! bodies' charges, so the charging loop takes the table's capacitance (has_body_charges).
struct TabulatedResult {
  Eigen::Vector3d F_T_B, L_T_B, F_S_B;     //!< [N], [N m], [N]
  Eigen::Vector3d L_SS_B, L_ST_B, L_TT_B;  //!< [N m / V^2]
  Eigen::Vector3d F_SS_B, F_ST_B, F_TT_B;  //!< [N / V^2] on the target
  Eigen::Matrix<double, 1, 1> q_S, q_T;    //!< [C] body charges
  Eigen::Matrix2d C_F;                     //!< [F] capacitance matrix (servicer, target)
  Eigen::Vector3d torque(double phi_S, double phi_T) const {
    return phi_S * phi_S * L_SS_B + phi_S * phi_T * L_ST_B + phi_T * phi_T * L_TT_B;
  }
  Eigen::Vector3d force_target(double phi_S, double phi_T) const {
    return phi_S * phi_S * F_SS_B + phi_S * phi_T * F_ST_B + phi_T * phi_T * F_TT_B;
  }
  //! Fills every member from the 21 coefficients c (TableChannel order, physical units) at the
  //! potentials [V].
  void set(const double* c, double phi_S, double phi_T) {
    using V = Eigen::Map<const Eigen::Vector3d>;
    F_SS_B = V(c + TableChannel::F_SS);
    F_ST_B = V(c + TableChannel::F_ST);
    F_TT_B = V(c + TableChannel::F_TT);
    L_SS_B = V(c + TableChannel::L_SS);
    L_ST_B = V(c + TableChannel::L_ST);
    L_TT_B = V(c + TableChannel::L_TT);
    C_F << c[TableChannel::C_SS], c[TableChannel::C_ST], c[TableChannel::C_ST], c[TableChannel::C_TT];
    q_S[0] = c[TableChannel::C_SS] * phi_S + c[TableChannel::C_ST] * phi_T;
    q_T[0] = c[TableChannel::C_ST] * phi_S + c[TableChannel::C_TT] * phi_T;
    F_T_B = force_target(phi_S, phi_T);
    L_T_B = torque(phi_S, phi_T);
    F_S_B = -F_T_B;
  }
};

//! The interaction concept (interaction.hpp), truth and control, on a shared table.
class TabulatedInteraction {
 public:
  using Result = TabulatedResult;
  TabulatedInteraction() = default;
  explicit TabulatedInteraction(std::shared_ptr<const TableData> table);
  void resize(Result&) const {}
  //! Throws InvalidInput naming r_ST_B when the position leaves the table's shell (or is not
  //! finite) and for potentials beyond 1e9 V. No heap allocation.
  void evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T, Result& out) const;
  Result evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T) const {
    Result out;
    evaluate(r_ST_B, phi_S, phi_T, out);
    return out;
  }
  //! The 21 coefficients (TableChannel order, physical units) at r_ST_B.
  void coefficients(const Eigen::Vector3d& r_ST_B, double* out21) const;
  const TableData& table() const { return *table_; }
  const std::shared_ptr<const TableData>& shared() const { return table_; }

 private:
  std::shared_ptr<const TableData> table_;
  std::shared_ptr<const std::vector<float>> f_;  // table_->float_values
  double h_ = 1, inv_h_ = 1, s_min_ = 1, inv_k_ = 1, r_min2_ = 0, r_max2_ = 0, focus_ = 0, s_num_ = 1;
};

// --- Building ---
//! The 21 coefficients (TableChannel order, physical units) of a model at r_ST_B. One per
//! thread: it may keep scratch.
using CoefficientFn = std::function<void(const Eigen::Vector3d& r_ST_B, double* out21)>;
using SamplerFactory = std::function<CoefficientFn()>;
//! The coefficients at several points (3 x K) into out (kTableStride doubles per point): a
//! model may batch its solves (the MSM sampler does: one blocked solve for a radial line).
using LineFn = std::function<void(const Eigen::Matrix3Xd& points, double* out)>;
using LineSamplerFactory = std::function<LineFn()>;
//! A pointwise sampler as a line sampler.
LineSamplerFactory lines_of(const SamplerFactory& points);
//! Called from the building thread only: (nodes done, nodes in all).
using BuildProgress = std::function<void(long done, long total)>;

//! Samples the model on the grid's nodes with `threads` threads (<= 0: hardware threads);
//! the first error of any thread is rethrown. key, description, radii are left to the caller.
TableData build_table(const LineSamplerFactory& sampler, const TableGrid& grid, int threads = 0,
                      const BuildProgress& progress = {});
TableData build_table(const SamplerFactory& sampler, const TableGrid& grid, int threads = 0,
                      const BuildProgress& progress = {});
//! Per-point errors of a table against reference coefficients, the held-out measures:
//! F: |F_tab - F| / |F| at (phi_S, phi_T) and (-phi_S, phi_T), two per point in that order;
//! L likewise, relative to max(|L|, 1 % of the median |L| over all of them); L_ST: the same
//! for the switching-function term (one per point); C: the largest entry error relative to
//! the largest entry (one per point).
struct TablePointErrors {
  std::vector<double> F, L, L_ST, C;
};
//! The errors at points (3 x n) [m] against reference coefficients: row k (TableChannel order,
//! physical units) at reference + k * stride.
TablePointErrors table_point_errors(const TabulatedInteraction& table, const Eigen::Matrix3Xd& points,
                                    const double* reference, long stride, double phi_S_V, double phi_T_V);
//! The record of per-point errors: their largest values.
TableAccuracy summarize_accuracy(const TablePointErrors& e, double phi_S_V, double phi_T_V);
//! Held-out comparison: n_points random points (seeded), potentials (+-phi_S, phi_T).
TableAccuracy measure_accuracy(const TabulatedInteraction& table, const CoefficientFn& model, long n_points,
                               std::uint64_t seed, double phi_S_V, double phi_T_V);

//! The coefficients of an MSM model (target spheres from the target CM, any servicer sphere
//! set from the servicer centre): one block elimination per point gives the decomposition
//! and the capacitance together (MsmInteraction needs two evaluations for the latter).
SamplerFactory msm_sampler(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer,
                           double k_c);
LineSamplerFactory msm_line_sampler(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer,
                                    double k_c);
//! [m] Distance from the target CM beyond which no servicer sphere touches a target sphere
//! in any direction: max(|rho_i| + R_i) + max(|s_j| + R_j).
double contact_distance_m(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer);
//! 64-bit FNV-1a hash of the model (radii, centres of both sphere sets), k_c, the source kind
//! and the grid: the cache key.
std::uint64_t table_key(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer,
                        double k_c, const TableGrid& grid, const std::string& source = "msm");

//! [m] The grid's node positions (3 x nodes, node order of TableData::values).
Eigen::Matrix3Xd table_node_positions(const TableGrid& grid);
//! A table from the 21 physical coefficients at every node (nodes x 21, row-major, the order of
//! table_node_positions); NumericalError naming the node for a value that is not finite.
TableData table_from_values(const TableGrid& grid, const double* values21, long n_rows);
//! base + correction at base's nodes: the correction (a coarser table of a difference, same
//! domain) interpolated there and added, channel by channel. Key and provenance are the caller's.
TableData corrected_table(const TableData& base, const TableData& correction);

// --- Files (format version kTableFormatVersion, docs/fields.md) ---
//! The bytes of a table file.
std::string serialize_table(const TableData& t);
//! Writes atomically (a temporary file renamed into place).
void save_table(const TableData& t, const std::string& path);
//! Reads and checks a table file; InvalidInput("truth_table", path, fault) for a missing,
//! truncated, corrupted or other-version file.
TableData load_table(const std::string& path);
//! load_table through a process-wide cache (path, size, mtime): one copy per process.
std::shared_ptr<const TableData> load_table_shared(const std::string& path);
//! Parses a table from memory (the loader's core; the fuzz target calls it).
TableData parse_table(const std::string& bytes, const std::string& path);

// --- The scenario's tabulated truth ---
//! The scenario's truth model (spheres from the true CM) and servicer model.
SphereSet<Eigen::Dynamic> scenario_truth_target(const Scenario& s);
SphereSet<Eigen::Dynamic> scenario_truth_servicer(const Scenario& s);
std::uint64_t scenario_table_key(const Scenario& s, const TableGrid& grid);
//! The key of a table of another source (TableData::source != "msm", e.g. the boundary-element
//! table): source, target kind, true CM, servicer radius, k_c and grid.
std::uint64_t source_table_key(const Scenario& s, const TableGrid& grid, const std::string& source);
//! Builds the scenario truth's table (with the held-out accuracy on 2,000 points).
TableData build_scenario_table(const Scenario& s, const TableGrid& grid, int threads = 0,
                               const BuildProgress& progress = {}, long heldout = 2000);
//! Fraction of the radii a reference motion (orbit, hold point) must keep inside the shell.
inline constexpr double kTableDomainMargin = 0.01;
//! Refuses up front (OutsideTable naming the field) a run whose fixed offset leaves the
//! table's shell, or whose reference motion (reference orbit X_r over the run, the hold point)
//! comes within kTableDomainMargin of its radii.
void check_table_domain(const Scenario& s, const TableData& t, const Eigen::Matrix<double, 6, 1>& X_r);
//! The table of Scenario::truth_table, checked against the scenario (InvalidInput
//! "truth_table" when it was built for another model, servicer or k_c).
TabulatedInteraction scenario_tabulated_truth(const Scenario& s);

}  // namespace touchless
