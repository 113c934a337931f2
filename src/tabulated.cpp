// SPDX-License-Identifier: BSD-3-Clause
// Tabulated interaction: evaluation, building, files and the scenario's tabulated truth
// (tabulated.hpp, docs/fields.md "Tabulated interactions").
#include "touchless/tabulated.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>
#include <tuple>


namespace touchless {

namespace {

constexpr double kQuarterPi = 0.78539816339744831;
constexpr double kHalfPi = 1.5707963267948966;
constexpr char kMagic[8] = {'T', 'L', 'T', 'A', 'B', 'L', 'E', '\0'};
constexpr long kMaxTableBytes = 4L << 30;  // 4 GiB: far beyond any useful resolution

//! Cubic Lagrange weights at t for the nodes 0, 1, 2, 3.
inline void lagrange4(double t, double* w) {
  const double t1 = t - 1, t2 = t - 2, t3 = t - 3;
  w[0] = -t1 * t2 * t3 * (1.0 / 6.0);
  w[1] = t * t2 * t3 * 0.5;
  w[2] = -t * t1 * t3 * 0.5;
  w[3] = t * t1 * t2 * (1.0 / 6.0);
}

//! Stored value = physical value / scale(u): F, L times (r / r_min)^2, C_ST times r / r_min.
inline void scale_out(double u, double* v) {
  const double s2 = 1.0 / (u * u);
  for (int k = 0; k < 18; ++k) v[k] *= s2;
  v[TableChannel::C_ST] /= u;
}

[[noreturn]] [[gnu::cold]] [[gnu::noinline]] void throw_outside(const Eigen::Vector3d& r, const TableData& t) {
  detail::require_finite_vec("r_ST_B", r);
  throw OutsideTable("r_ST_B", detail::to_str(r.transpose()),
                     "servicer centre at |r| = " + detail::to_str(r.norm()) + " m is outside the table's domain [" +
                         detail::to_str(t.grid.r_min_m) + ", " + detail::to_str(t.grid.r_max_m) + "] m" +
                         (t.path.empty() ? std::string() : " (table " + t.path + ")") +
                         "; a table never extrapolates: build one with a wider domain");
}

[[noreturn]] [[gnu::cold]] [[gnu::noinline]] void throw_phi(double phi_S, double phi_T) {
  if (!(std::abs(phi_S) <= kPhiMaxAbs)) detail::fail("phi_S", phi_S, "must be finite with |phi| <= 1e9 V");
  detail::fail("phi_T", phi_T, "must be finite with |phi| <= 1e9 V");
}

// FNV-1a, 64 bit.
struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  void str(const std::string& s) {
    pod(std::uint64_t(s.size()));
    bytes(s.data(), s.size());
  }
};

}  // namespace

Eigen::Vector3d TableData::node_position(int face, int ia, int ib, int ir) const {
  const int ax = face / 2, b = (ax + 1) % 3, c = (ax + 2) % 3;
  const double h = kHalfPi / grid.n_face;
  Eigen::Vector3d d;
  d[ax] = face % 2 ? -1.0 : 1.0;
  d[b] = std::tan(-kQuarterPi + (ia - 1) * h);
  d[c] = std::tan(-kQuarterPi + (ib - 1) * h);
  // s = (r_min - a) / (r - a) uniform from s_min (node 0, r_max) to 1 (node n_radial, r_min);
  // the end nodes exactly on the radii. For a = 0 this is u = r_min / r, bit for bit.
  const double s_min = grid.s_min(), a = grid.focus_m();
  const double r = ir == grid.n_radial ? grid.r_min_m
                   : ir == 0          ? grid.r_max_m
                                      : a + (grid.r_min_m - a) / (s_min + ir * ((1.0 - s_min) / grid.n_radial));
  return d.normalized() * r;
}

void validate_grid(const TableGrid& g, double contact_m, const std::string& field) {
  detail::require_positive(field + ".r_min_m", g.r_min_m);
  // A millimetre at least: the direction of a position is then well defined in double.
  if (!(g.r_min_m >= 1e-3)) detail::fail(field + ".r_min_m", g.r_min_m, "must be >= 1e-3 m");
  if (!(g.r_max_m > g.r_min_m * (1 + 1e-9) && std::isfinite(g.r_max_m)))
    detail::fail(field + ".r_max_m", g.r_max_m, "must be finite and > r_min_m (" + detail::to_str(g.r_min_m) + " m)");
  if (g.r_max_m > 1e6) detail::fail(field + ".r_max_m", g.r_max_m, "must be <= 1e6 m");
  // At most 0.99: closer to r_min, the outer cells would span most of the shell.
  if (!(g.radial_focus >= 0 && g.radial_focus <= 0.99))
    detail::fail(field + ".radial_focus", g.radial_focus,
                 "must be in [0, 0.99] (the focus as a fraction of r_min_m)");
  if (g.n_face < 4 || g.n_face > 256) detail::fail(field + ".n_face", g.n_face, "must be in 4..256 (cells along a cube-face edge)");
  if (g.n_radial < 3 || g.n_radial > 1024) detail::fail(field + ".n_radial", g.n_radial, "must be in 3..1024 (radial cells)");
  if (double(g.nodes()) * kTableStride * 8.0 > double(kMaxTableBytes))
    detail::fail(field + ".n_face", g.n_face, "the table would exceed 4 GiB: lower n_face or n_radial");
  if (!(g.r_min_m > contact_m))
    detail::fail(field + ".r_min_m", g.r_min_m,
                 "inside contact: a servicer sphere can touch a target sphere at |r| <= " + detail::to_str(contact_m) +
                     " m (the largest target reach plus the servicer radius); need r_min_m > that");
}

// --- Evaluation ---

TabulatedInteraction::TabulatedInteraction(std::shared_ptr<const TableData> table) : table_(std::move(table)) {
  if (!table_) throw InvalidInput("table", "null", "a tabulated interaction needs a table");
  const TableGrid& g = table_->grid;
  validate_grid(g, -1.0);
  if (long(table_->values.size()) != g.nodes() * kTableStride)
    detail::fail("table.values.size", double(table_->values.size()),
                 "must be nodes * " + std::to_string(kTableStride) + " = " + std::to_string(g.nodes() * kTableStride));
  h_ = kHalfPi / g.n_face;
  inv_h_ = 1.0 / h_;
  s_min_ = g.s_min();
  inv_k_ = g.n_radial / (1.0 - s_min_);
  focus_ = g.focus_m();
  s_num_ = g.r_min_m - focus_;
  // The radii themselves are inside up to rounding (found by fuzz_table: a direction scaled to
  // r_min came out 1 ulp short); beyond 1e-12 relative the position is refused.
  r_min2_ = g.r_min_m * g.r_min_m * (1 - 2e-12);
  r_max2_ = g.r_max_m * g.r_max_m * (1 + 2e-12);
  f_ = table_->float_values.get(table_->values);
}

namespace {
// Per channel, the largest |value| must be 0 or within float's range with margin (the
// coefficients are ~1e-12 N/V^2 and ~1e-10 F; 0 for an empty channel and the padding): the
// channel and its largest |value| when one is not, else -1.
std::pair<int, double> float_range_fault(const std::vector<double>& values) {
  double big[kTableStride] = {};
  for (std::size_t i = 0; i + kTableStride <= values.size(); i += kTableStride)
    for (int c = 0; c < kTableStride; ++c) big[c] = std::max(big[c], std::abs(values[i + c]));
  for (int c = 0; c < kTableStride; ++c)
    if (big[c] != 0 && !(big[c] >= 1e-30 && big[c] <= 1e30)) return {c, big[c]};
  return {-1, 0.0};
}
constexpr const char* kFloatRange =
    "the largest |value| of a channel must be 0 or in [1e-30, 1e30]: the evaluation reads the table in single "
    "precision";
}  // namespace

std::shared_ptr<const std::vector<float>> TableFloatValues::get(const std::vector<double>& values) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (f_) return f_;
  const auto [channel, big] = float_range_fault(values);
  if (channel >= 0) detail::fail("table.values[channel " + std::to_string(channel) + "]", big, kFloatRange);
  f_ = std::make_shared<const std::vector<float>>(values.begin(), values.end());
  return f_;
}

namespace {
// The 64-node stencil sum, the cost of an evaluation, in single precision (tabulated.hpp).
// Plain loops over the 24 channels so that
// the compiler vectorises them; on x86-64 a second, AVX2 version is chosen at load time (GCC
// function multiversioning: the portable wheel keeps SSE2 and still uses AVX2 where there is
// one). The arithmetic and its order are the same in both (no FMA contraction in ISO C++
// mode), so the results are bit-identical across the two.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("avx2", "default")))
#endif
void accumulate_stencil(const float* base, long step_a, long step_b, const float* wa, const float* wb,
                        const float* wr, float* acc) {
  for (int c = 0; c < kTableStride; ++c) acc[c] = 0.0f;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      // The radial stencil first (one contiguous run of 4 nodes), then the angular weight.
      const float* p = base + i * step_a + j * step_b;
      const float w = wa[i] * wb[j];
      for (int c = 0; c < kTableStride; ++c) {
        const float col = wr[0] * p[c] + wr[1] * p[c + kTableStride] + wr[2] * p[c + 2 * kTableStride] +
                          wr[3] * p[c + 3 * kTableStride];
        acc[c] += w * col;
      }
    }
}
}  // namespace

void TabulatedInteraction::coefficients(const Eigen::Vector3d& r, double* out) const {
  const TableData& t = *table_;
  const double r2 = r.squaredNorm();
  if (!(r2 >= r_min2_ && r2 <= r_max2_)) throw_outside(r, t);  // NaN fails too
  const TableGrid& g = t.grid;
  const Eigen::Vector3d a = r.cwiseAbs();
  int ax = 0;
  if (a[1] > a[ax]) ax = 1;
  if (a[2] > a[ax]) ax = 2;
  const int face = 2 * ax + (r[ax] < 0 ? 1 : 0);
  const int b = (ax + 1) % 3, c = (ax + 2) % 3;
  const double inv = 1.0 / a[ax];
  const double rn = std::sqrt(r2);
  const double u = g.r_min_m / rn;  // the far-field scaling's variable
  const double s = s_num_ / (rn - focus_);  // the radial coordinate (= u for focus 0)
  // Stencil starts (array indices; the ghost node -1 is index 0) and local coordinates.
  const double ta = (std::atan(r[b] * inv) + kQuarterPi) * inv_h_;
  const double tb = (std::atan(r[c] * inv) + kQuarterPi) * inv_h_;
  const int ia = std::min(std::max(int(ta), 0), g.n_face - 1);
  const int ib = std::min(std::max(int(tb), 0), g.n_face - 1);
  const double tr = (s - s_min_) * inv_k_;
  const int jr = std::min(std::max(int(tr), 0), g.n_radial - 1);
  const int ir = std::min(std::max(jr - 1, 0), g.n_radial - 3);
  double wa[4], wb[4], wr[4];
  lagrange4(ta - ia + 1, wa);
  lagrange4(tb - ib + 1, wb);
  lagrange4(tr - ir, wr);
  float fa[4], fb[4], fr[4], acc[kTableStride];
  for (int k = 0; k < 4; ++k) {
    fa[k] = float(wa[k]);
    fb[k] = float(wb[k]);
    fr[k] = float(wr[k]);
  }
  const long step_b = long(g.nr()) * kTableStride, step_a = long(g.na()) * step_b;
  accumulate_stencil(f_->data() + t.index(face, ia, ib, ir), step_a, step_b, fa, fb, fr, acc);
  const double s2 = u * u;
  for (int k = 0; k < 18; ++k) out[k] = double(acc[k]) * s2;
  out[TableChannel::C_SS] = acc[TableChannel::C_SS];
  out[TableChannel::C_ST] = double(acc[TableChannel::C_ST]) * u;
  out[TableChannel::C_TT] = acc[TableChannel::C_TT];
}

void TabulatedInteraction::evaluate(const Eigen::Vector3d& r_ST_B, double phi_S, double phi_T, Result& out) const {
  if (!(std::abs(phi_S) <= kPhiMaxAbs && std::abs(phi_T) <= kPhiMaxAbs)) throw_phi(phi_S, phi_T);
  double c[kTableStride];
  coefficients(r_ST_B, c);
  out.set(c, phi_S, phi_T);
}

// --- Building ---

TableData build_table(const SamplerFactory& sampler, const TableGrid& grid, int threads,
                      const BuildProgress& progress) {
  return build_table(lines_of(sampler), grid, threads, progress);
}

TableData build_table(const LineSamplerFactory& sampler, const TableGrid& grid, int threads,
                      const BuildProgress& progress) {
  validate_grid(grid, -1.0);
  TableData t;
  t.grid = grid;
  const long n = grid.nodes();
  t.values.assign(std::size_t(n) * kTableStride, 0.0);
  const int na = grid.na(), nr = grid.nr();
  const long lines = n / nr;  // one work item: the nr nodes along one direction
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  threads = int(std::min<long>(threads, lines));
  std::atomic<long> next{0}, done{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    try {
      const LineFn f = sampler();
      Eigen::Matrix3Xd P(3, nr);
      std::vector<double> buf(std::size_t(nr) * kTableStride);
      for (;;) {
        const long line = next.fetch_add(1);
        if (line >= lines || failed.load()) return;
        const int ib = int(line % na), ia = int((line / na) % na), face = int(line / (long(na) * na));
        for (int ir = 0; ir < nr; ++ir) P.col(ir) = t.node_position(face, ia, ib, ir);
        std::fill(buf.begin(), buf.end(), 0.0);
        f(P, buf.data());
        for (int ir = 0; ir < nr; ++ir) {
          double* v = buf.data() + ir * kTableStride;
          scale_out(grid.r_min_m / P.col(ir).norm(), v);
          for (int c = 0; c < kTableStride; ++c)
            if (!std::isfinite(v[c]))
              throw NumericalError("table build: non-finite coefficient " + std::to_string(c) + " at node r = [" +
                                   detail::to_str(P.col(ir).transpose()) + "] m");
        }
        std::copy(buf.begin(), buf.end(), t.values.begin() + line * nr * kTableStride);
        done.fetch_add(nr);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      failed = true;
    }
  };
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i) pool.emplace_back(work);
  while (done.load() < n && !failed.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (progress) progress(std::min(done.load(), n), n);
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  if (progress) progress(n, n);
  return t;
}

TablePointErrors table_point_errors(const TabulatedInteraction& table, const Eigen::Matrix3Xd& points,
                                    const double* reference, long stride, double phi_S_V, double phi_T_V) {
  if (stride < kTableChannels) detail::fail("reference.stride", double(stride), "must be >= 21 (the coefficients)");
  TablePointErrors e;
  const long n = points.cols();
  e.F.reserve(2 * n), e.L.reserve(2 * n), e.L_ST.reserve(n), e.C.reserve(n);
  std::vector<double> L_norm, LST_norm;
  double tab[kTableStride];
  using V = Eigen::Map<const Eigen::Vector3d>;
  for (long k = 0; k < n; ++k) {
    const double* ref = reference + k * stride;
    table.coefficients(points.col(k), tab);
    for (double sS : {phi_S_V, -phi_S_V}) {
      const double a = sS * sS, b = sS * phi_T_V, c = phi_T_V * phi_T_V;
      const auto comb = [&](const double* x, int o) {
        return Eigen::Vector3d(a * V(x + o) + b * V(x + o + 3) + c * V(x + o + 6));
      };
      const Eigen::Vector3d F_ref = comb(ref, TableChannel::F_SS), F_tab = comb(tab, TableChannel::F_SS);
      const Eigen::Vector3d L_ref = comb(ref, TableChannel::L_SS), L_tab = comb(tab, TableChannel::L_SS);
      e.F.push_back((F_tab - F_ref).norm() / F_ref.norm());
      e.L.push_back((L_tab - L_ref).norm());
      L_norm.push_back(L_ref.norm());
    }
    e.L_ST.push_back((V(tab + TableChannel::L_ST) - V(ref + TableChannel::L_ST)).norm());
    LST_norm.push_back(V(ref + TableChannel::L_ST).norm());
    double cmax = 0, cerr = 0;
    for (int i = TableChannel::C_SS; i <= TableChannel::C_TT; ++i) {
      cmax = std::max(cmax, std::abs(ref[i]));
      cerr = std::max(cerr, std::abs(tab[i] - ref[i]));
    }
    e.C.push_back(cerr / cmax);
  }
  // Relative to max(|x|, 1 % of the median |x|): a torque that passes through zero does not
  // make the measure blow up.
  const auto relative = [](std::vector<double>& err, const std::vector<double>& norm) {
    if (norm.empty()) return;
    std::vector<double> sorted = norm;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double floor = 0.01 * sorted[sorted.size() / 2];
    for (std::size_t i = 0; i < err.size(); ++i) err[i] /= std::max(norm[i], floor);
  };
  relative(e.L, L_norm);
  relative(e.L_ST, LST_norm);
  return e;
}

TableAccuracy summarize_accuracy(const TablePointErrors& e, double phi_S_V, double phi_T_V) {
  TableAccuracy acc;
  acc.n_points = long(e.C.size());
  acc.phi_S_V = phi_S_V, acc.phi_T_V = phi_T_V;
  const auto max_of = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
  acc.F_rel_max = max_of(e.F);
  acc.L_rel_max = max_of(e.L);
  acc.L_ST_rel_max = max_of(e.L_ST);
  acc.C_rel_max = max_of(e.C);
  return acc;
}

TableAccuracy measure_accuracy(const TabulatedInteraction& table, const CoefficientFn& model, long n_points,
                               std::uint64_t seed, double phi_S_V, double phi_T_V) {
  const TableGrid& g = table.table().grid;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(g.r_min_m, g.r_max_m);
  Eigen::Matrix3Xd P(3, n_points);
  std::vector<double> ref(std::size_t(n_points) * kTableStride, 0.0);
  for (long k = 0; k < n_points; ++k) {
    Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    P.col(k) = d.normalized() * uniform(rng);
    model(P.col(k), ref.data() + k * kTableStride);
  }
  return summarize_accuracy(table_point_errors(table, P, ref.data(), kTableStride, phi_S_V, phi_T_V), phi_S_V,
                            phi_T_V);
}

namespace {
struct MsmModel {
  Eigen::Matrix3Xd rho, s;  // target sphere centres (from the CM), servicer offsets
  Eigen::VectorXd R_T, R_S;
  Eigen::MatrixXd M, S_SS;  // S_TT^-1, servicer self-elastance
  Eigen::MatrixXd L_TT;     // Cholesky factor of S_TT (lower)
  Eigen::VectorXd w;        // S_TT^-1 1
  double k_c = kCoulomb;
};
}  // namespace

LineSamplerFactory msm_line_sampler(const SphereSet<Eigen::Dynamic>& target,
                                    const SphereSet<Eigen::Dynamic>& servicer, double k_c) {
  // The constant blocks once, validated as the engine's MSM does.
  const MsmInteraction<Eigen::Dynamic, Eigen::Dynamic> check(target, servicer, k_c);
  auto m = std::make_shared<MsmModel>();
  m->rho = target.r_B();
  m->s = servicer.r_B();
  m->R_T = target.radius();
  m->R_S = servicer.radius();
  m->k_c = k_c;
  const Eigen::Index nT = target.size(), nS = servicer.size();
  Eigen::MatrixXd S_TT(nT, nT);
  for (Eigen::Index i = 0; i < nT; ++i)
    for (Eigen::Index j = 0; j < nT; ++j)
      S_TT(i, j) = i == j ? 1.0 / m->R_T[i] : 1.0 / (m->rho.col(i) - m->rho.col(j)).norm();
  const Eigen::LLT<Eigen::MatrixXd> llt_TT(S_TT);
  m->L_TT = llt_TT.matrixL();
  m->M = llt_TT.solve(Eigen::MatrixXd::Identity(nT, nT));
  m->w = m->M * Eigen::VectorXd::Ones(nT);
  m->S_SS.resize(nS, nS);
  for (Eigen::Index i = 0; i < nS; ++i)
    for (Eigen::Index j = 0; j < nS; ++j)
      m->S_SS(i, j) = i == j ? 1.0 / m->R_S[i] : 1.0 / (m->s.col(i) - m->s.col(j)).norm();
  std::shared_ptr<const MsmModel> shared = m;
  return [shared]() -> LineFn {
    // Scratch per thread.
    auto C = std::make_shared<Eigen::MatrixXd>(), Y = std::make_shared<Eigen::MatrixXd>();
    auto Z = std::make_shared<Eigen::MatrixXd>(), X_T = std::make_shared<Eigen::MatrixXd>();
    auto X_S = std::make_shared<Eigen::MatrixXd>();
    return [shared, C, Y, Z, X_T, X_S](const Eigen::Matrix3Xd& P, double* out_all) {
      const MsmModel& mm = *shared;
      const Eigen::Index nT = mm.rho.cols(), nS = mm.s.cols(), K = P.cols();
      const double inv_k = 1.0 / mm.k_c;
      // The coupling blocks of all K points side by side: the solves below then run as one
      // blocked triangular solve and one product, several times faster than K small ones.
      C->resize(nT, K * nS);
      for (Eigen::Index k = 0; k < K; ++k)
        for (Eigen::Index j = 0; j < nS; ++j) {
          const Eigen::Vector3d p = P.col(k) + mm.s.col(j);
          for (Eigen::Index i = 0; i < nT; ++i) {
            const double d = (mm.rho.col(i) - p).norm();
            if (!(d > mm.R_T[i] + mm.R_S[j]))
              throw InvalidInput("r_ST_B", detail::to_str(P.col(k).transpose()),
                                 "servicer sphere " + std::to_string(j) + " overlaps target sphere " + std::to_string(i));
            (*C)(i, k * nS + j) = 1.0 / d;
          }
        }
      // Sigma = S_SS - C^T S_TT^-1 C = S_SS - Y^T Y with Y = L^-1 C: one triangular solve, half
      // the flops of forming S_TT^-1 C (the target charges need S_TT^-1 only on two vectors).
      *Y = mm.L_TT.triangularView<Eigen::Lower>().solve(*C);
      X_S->resize(nS, 2 * K);
      Z->resize(nT, 2 * K);
      for (Eigen::Index k = 0; k < K; ++k) {
        Eigen::MatrixXd Sigma = mm.S_SS;
        Sigma.selfadjointView<Eigen::Lower>().rankUpdate(Y->middleCols(k * nS, nS).transpose(), -1.0);
        const Eigen::LLT<Eigen::MatrixXd> llt(Sigma);  // reads the lower half
        double ratio = 0;
        if (llt.info() == Eigen::Success)
          ratio = (llt.matrixLLT().diagonal().array().square() * mm.R_S.array()).minCoeff();
        if (!(ratio > kRcondMin))
          throw NumericalError("table build: MSM elastance ill-conditioned at r_ST_B = [" +
                               detail::to_str(P.col(k).transpose()) + "] m");
        Eigen::MatrixXd rhs(nS, 2);
        rhs.col(0).setOnes();
        rhs.col(1) = -C->middleCols(k * nS, nS).transpose() * mm.w;
        X_S->middleCols(2 * k, 2) = llt.solve(rhs);  // [xa_S, xb_S]
        Z->middleCols(2 * k, 2).noalias() = C->middleCols(k * nS, nS) * X_S->middleCols(2 * k, 2);
      }
      X_T->noalias() = -mm.M * (*Z);  // [xa_T, xb_T] = [0, w] - S_TT^-1 C X_S
      for (Eigen::Index k = 0; k < K; ++k) {
        double* out = out_all + k * kTableStride;
        const Eigen::Vector3d r = P.col(k);
        X_T->col(2 * k + 1) += mm.w;
        Eigen::Vector3d F[3], L[3];
        for (auto& v : F) v.setZero();
        for (auto& v : L) v.setZero();
        for (Eigen::Index i = 0; i < nT; ++i) {
          const double xa_i = (*X_T)(i, 2 * k), xb_i = (*X_T)(i, 2 * k + 1);
          Eigen::Vector3d f[3] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
          for (Eigen::Index j = 0; j < nS; ++j) {
            // Eq (4a) per pair, on target sphere i: x_j x_i d / (k |d|^3), d = rho_i - p_j.
            const double c = (*C)(i, k * nS + j);
            const Eigen::Vector3d e = (mm.rho.col(i) - r - mm.s.col(j)) * (c * c * c * inv_k);
            const double xa_j = (*X_S)(j, 2 * k), xb_j = (*X_S)(j, 2 * k + 1);
            f[0] += (xa_j * xa_i) * e;
            f[1] += (xa_j * xb_i + xb_j * xa_i) * e;
            f[2] += (xb_j * xb_i) * e;
          }
          for (int q = 0; q < 3; ++q) {
            F[q] += f[q];
            L[q] += mm.rho.col(i).cross(f[q]);  // eq (4b): about the target CM
          }
        }
        for (int q = 0; q < 3; ++q)
          for (int d = 0; d < 3; ++d) {
            out[TableChannel::F_SS + 3 * q + d] = F[q][d];
            out[TableChannel::L_SS + 3 * q + d] = L[q][d];
          }
        out[TableChannel::C_SS] = X_S->col(2 * k).sum() * inv_k;
        // C_TS = C_ST (reciprocity): their mean keeps the stored matrix symmetric exactly.
        out[TableChannel::C_ST] = 0.5 * (X_T->col(2 * k).sum() + X_S->col(2 * k + 1).sum()) * inv_k;
        out[TableChannel::C_TT] = X_T->col(2 * k + 1).sum() * inv_k;
      }
    };
  };
}

SamplerFactory msm_sampler(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer,
                           double k_c) {
  const LineSamplerFactory lines = msm_line_sampler(target, servicer, k_c);
  return [lines]() -> CoefficientFn {
    const LineFn f = lines();
    return [f](const Eigen::Vector3d& r, double* out) { f(Eigen::Matrix3Xd(r), out); };
  };
}

LineSamplerFactory lines_of(const SamplerFactory& points) {
  return [points]() -> LineFn {
    const CoefficientFn f = points();
    return [f](const Eigen::Matrix3Xd& P, double* out) {
      for (Eigen::Index k = 0; k < P.cols(); ++k) f(P.col(k), out + k * kTableStride);
    };
  };
}

double contact_distance_m(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer) {
  double t = 0, s = 0;
  for (Eigen::Index i = 0; i < target.size(); ++i) t = std::max(t, target.r_B().col(i).norm() + target.radius()[i]);
  for (Eigen::Index j = 0; j < servicer.size(); ++j)
    s = std::max(s, servicer.r_B().col(j).norm() + servicer.radius()[j]);
  return t + s;
}

std::uint64_t table_key(const SphereSet<Eigen::Dynamic>& target, const SphereSet<Eigen::Dynamic>& servicer,
                        double k_c, const TableGrid& grid, const std::string& source) {
  Fnv f;
  f.str("touchless-table");
  f.pod(kTableKeySchema);
  f.str(source);
  for (const SphereSet<Eigen::Dynamic>* set : {&target, &servicer}) {
    f.pod(std::int64_t(set->size()));
    for (Eigen::Index i = 0; i < set->size(); ++i) {
      f.pod(set->radius()[i]);
      for (int d = 0; d < 3; ++d) f.pod(set->r_B()(d, i));
    }
  }
  f.pod(k_c);
  f.pod(grid.r_min_m);
  f.pod(grid.r_max_m);
  f.pod(std::int32_t(grid.n_face));
  f.pod(std::int32_t(grid.n_radial));
  if (grid.radial_focus != 0) {  // focus 0 hashes as before the focus existed: those files keep their keys
    f.str("radial_focus");
    f.pod(grid.radial_focus);
  }
  return f.h;
}

Eigen::Matrix3Xd table_node_positions(const TableGrid& grid) {
  validate_grid(grid, -1.0);
  TableData t;
  t.grid = grid;
  Eigen::Matrix3Xd P(3, grid.nodes());
  long k = 0;
  for (int face = 0; face < 6; ++face)
    for (int ia = 0; ia < grid.na(); ++ia)
      for (int ib = 0; ib < grid.na(); ++ib)
        for (int ir = 0; ir < grid.nr(); ++ir) P.col(k++) = t.node_position(face, ia, ib, ir);
  return P;
}

TableData table_from_values(const TableGrid& grid, const double* values21, long n_rows) {
  validate_grid(grid, -1.0);
  if (n_rows != grid.nodes())
    detail::fail("values.rows", double(n_rows), "must be the grid's node count " + std::to_string(grid.nodes()));
  TableData t;
  t.grid = grid;
  t.values.assign(std::size_t(n_rows) * kTableStride, 0.0);
  const Eigen::Matrix3Xd P = table_node_positions(grid);
  for (long k = 0; k < n_rows; ++k) {
    double* v = t.values.data() + k * kTableStride;
    std::copy(values21 + k * kTableChannels, values21 + (k + 1) * kTableChannels, v);
    scale_out(grid.r_min_m / P.col(k).norm(), v);
    for (int c = 0; c < kTableChannels; ++c)
      if (!std::isfinite(v[c]))
        throw NumericalError("table values: non-finite coefficient " + std::to_string(c) + " at node " +
                             std::to_string(k) + ", r = [" + detail::to_str(P.col(k).transpose()) + "] m");
  }
  return t;
}

TableData corrected_table(const TableData& base, const TableData& correction) {
  const TableGrid &g = base.grid, &gc = correction.grid;
  if (g.r_min_m != gc.r_min_m || g.r_max_m != gc.r_max_m)
    detail::fail("correction.r_min_m", gc.r_min_m,
                 "the correction's domain [" + detail::to_str(gc.r_min_m) + ", " + detail::to_str(gc.r_max_m) +
                     "] m must be the base's [" + detail::to_str(g.r_min_m) + ", " + detail::to_str(g.r_max_m) + "] m");
  const TabulatedInteraction corr(std::make_shared<const TableData>(correction));
  TableData t = base;
  t.path.clear();
  const Eigen::Matrix3Xd P = table_node_positions(g);
  double d[kTableStride];
  for (long k = 0; k < P.cols(); ++k) {
    corr.coefficients(P.col(k), d);
    scale_out(g.r_min_m / P.col(k).norm(), d);  // the stored (scaled) form, as the base's values
    double* v = t.values.data() + k * kTableStride;
    for (int c = 0; c < kTableChannels; ++c) v[c] += d[c];
  }
  return t;
}

// --- Files ---
// Layout (little-endian, as written by this machine): magic "TLTABLE\0", u32 version, u32 0,
// u64 key, f64 r_min, r_max, servicer radius, contact, k_c, i32 n_face, n_radial, channels,
// stride, i64 held-out points, f64 phi_S, phi_T, F, L, L_ST, C errors, u32 description
// length, description, [version >= 2: u32 source length, source,] [version 3: f64 radial focus,]
// u64 value count, f64 values, u64 FNV-1a of every byte before it.

namespace {
struct Writer {
  std::string b;
  template <class T>
  void pod(const T& v) {
    b.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
};
struct Reader {
  const std::string& b;
  const std::string& path;
  std::size_t at = 0;
  [[noreturn]] void fault(const std::string& why) const { throw InvalidInput("truth_table", path, why); }
  template <class T>
  T pod(const char* what) {
    T v;
    if (b.size() - at < sizeof v)
      fault("truncated: the file ends at byte " + std::to_string(b.size()) + " while reading " + what);
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
};
}  // namespace

std::string serialize_table(const TableData& t) {
  Writer w;
  w.b.append(kMagic, 8);
  w.pod(kTableFormatVersion);
  w.pod(std::uint32_t(0));
  w.pod(t.key);
  for (double v : {t.grid.r_min_m, t.grid.r_max_m, t.servicer_radius_m, t.contact_m, t.k_c}) w.pod(v);
  for (std::int32_t v : {std::int32_t(t.grid.n_face), std::int32_t(t.grid.n_radial), std::int32_t(kTableChannels),
                         std::int32_t(kTableStride)})
    w.pod(v);
  const TableAccuracy& a = t.accuracy;
  w.pod(std::int64_t(a.n_points));
  for (double v : {a.phi_S_V, a.phi_T_V, a.F_rel_max, a.L_rel_max, a.L_ST_rel_max, a.C_rel_max}) w.pod(v);
  w.pod(std::uint32_t(t.description.size()));
  w.b += t.description;
  w.pod(std::uint32_t(t.source.size()));
  w.b += t.source;
  w.pod(t.grid.radial_focus);
  w.pod(std::uint64_t(t.values.size()));
  w.b.append(reinterpret_cast<const char*>(t.values.data()), t.values.size() * sizeof(double));
  Fnv f;
  f.bytes(w.b.data(), w.b.size());
  w.pod(f.h);
  return w.b;
}

void save_table(const TableData& t, const std::string& path) {
  const std::string bytes = serialize_table(t);
  const std::string tmp = path + ".tmp" + std::to_string(std::hash<std::thread::id>()(std::this_thread::get_id()));
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw InvalidInput("table path", path, "cannot write the table file");
    os.write(bytes.data(), std::streamsize(bytes.size()));
    if (!os) throw InvalidInput("table path", path, "writing the table file failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InvalidInput("table path", path, "cannot move the table file into place");
  }
}

TableData parse_table(const std::string& bytes, const std::string& path) {
  Reader r{bytes, path};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    r.fault("not a touchless table file (its first bytes are not \"TLTABLE\")");
  r.at = 8;
  const auto version = r.pod<std::uint32_t>("the format version");
  if (version < 1 || version > kTableFormatVersion)
    r.fault("format version " + std::to_string(version) + "; this build reads versions 1 to " +
            std::to_string(kTableFormatVersion) + ": rebuild the table");
  r.pod<std::uint32_t>("the header");
  TableData t;
  t.path = path;
  t.key = r.pod<std::uint64_t>("the key");
  t.grid.r_min_m = r.pod<double>("r_min_m");
  t.grid.r_max_m = r.pod<double>("r_max_m");
  t.servicer_radius_m = r.pod<double>("the servicer radius");
  t.contact_m = r.pod<double>("the contact distance");
  t.k_c = r.pod<double>("k_c");
  t.grid.n_face = r.pod<std::int32_t>("n_face");
  t.grid.n_radial = r.pod<std::int32_t>("n_radial");
  const auto channels = r.pod<std::int32_t>("the channel count");
  const auto stride = r.pod<std::int32_t>("the node stride");
  t.accuracy.n_points = r.pod<std::int64_t>("the accuracy record");
  for (double* v : {&t.accuracy.phi_S_V, &t.accuracy.phi_T_V, &t.accuracy.F_rel_max, &t.accuracy.L_rel_max,
                    &t.accuracy.L_ST_rel_max, &t.accuracy.C_rel_max})
    *v = r.pod<double>("the accuracy record");
  const auto desc = r.pod<std::uint32_t>("the description length");
  if (desc > bytes.size() - r.at)
    r.fault("truncated: the description of " + std::to_string(desc) + " bytes runs past the end of the file");
  t.description = bytes.substr(r.at, desc);
  r.at += desc;
  if (version >= 2) {
    const auto src = r.pod<std::uint32_t>("the source length");
    if (src > bytes.size() - r.at)
      r.fault("truncated: the source of " + std::to_string(src) + " bytes runs past the end of the file");
    t.source = bytes.substr(r.at, src);
    r.at += src;
  }
  t.grid.radial_focus = version >= 3 ? r.pod<double>("the radial focus") : 0.0;
  const auto n_values = r.pod<std::uint64_t>("the value count");
  // The checksum before the contents' meaning: a flipped bit anywhere is "corrupted".
  if (n_values > (bytes.size() - r.at) / sizeof(double))
    r.fault("truncated: " + std::to_string(bytes.size()) + " bytes hold fewer than the " + std::to_string(n_values) +
            " values the header announces");
  const std::size_t values_at = r.at;
  r.at += n_values * sizeof(double);
  const std::size_t end = r.at;
  const auto sum = r.pod<std::uint64_t>("the checksum");
  if (r.at != bytes.size())
    r.fault("corrupted: " + std::to_string(bytes.size() - r.at) + " trailing bytes after the checksum");
  Fnv f;
  f.bytes(bytes.data(), end);
  if (f.h != sum) r.fault("corrupted: the checksum does not match the contents");
  if (channels != kTableChannels || stride != kTableStride)
    r.fault("corrupted: " + std::to_string(channels) + " channels with stride " + std::to_string(stride) + ", expected " +
            std::to_string(kTableChannels) + " and " + std::to_string(kTableStride));
  try {
    validate_grid(t.grid, -1.0);
  } catch (const InvalidInput& e) {
    r.fault(std::string("corrupted grid: ") + e.what());
  }
  if (long(n_values) != t.grid.nodes() * kTableStride)
    r.fault("corrupted: " + std::to_string(n_values) + " values for a grid of " + std::to_string(t.grid.nodes()) +
            " nodes");
  t.values.resize(n_values);
  std::memcpy(t.values.data(), bytes.data() + values_at, n_values * sizeof(double));
  // Coefficients are ~1e-10 F and ~1e-12 N/V^2; far larger ones would overflow the result.
  for (double v : t.values)
    if (!(std::abs(v) <= 1e30)) r.fault("corrupted: a node value that is not finite or beyond 1e30");
  const auto [channel, big] = float_range_fault(t.values);
  if (channel >= 0)
    r.fault("corrupted: channel " + std::to_string(channel) + " has largest |value| " + detail::to_str(big) + "; " +
            kFloatRange);
  return t;
}

TableData load_table(const std::string& path) {
  std::ifstream is(path, std::ios::binary);
  if (!is) throw InvalidInput("truth_table", path, "cannot open the table file");
  std::ostringstream ss;
  ss << is.rdbuf();
  return parse_table(ss.str(), path);
}

std::shared_ptr<const TableData> load_table_shared(const std::string& path) {
  static std::mutex mutex;
  static std::map<std::string, std::tuple<std::uintmax_t, std::filesystem::file_time_type,
                                          std::shared_ptr<const TableData>>>
      cache;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw InvalidInput("truth_table", path, "cannot open the table file");
  const auto mtime = std::filesystem::last_write_time(path, ec);
  std::lock_guard<std::mutex> lock(mutex);
  auto it = cache.find(path);
  if (it != cache.end() && std::get<0>(it->second) == size && std::get<1>(it->second) == mtime)
    return std::get<2>(it->second);
  auto t = std::make_shared<const TableData>(load_table(path));
  if (cache.size() >= 8) cache.clear();  // a few tables per process; more is a misuse
  cache[path] = {size, mtime, t};
  return t;
}

}  // namespace touchless
