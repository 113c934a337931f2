// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target: the table file loader (tabulated.hpp parse_table). Input byte 0 picks
// the mode: raw bytes as a file, or a valid small table file with the input's edits (byte
// overwrites, a truncation), its checksum then optionally recomputed so that the checks
// behind the checksum are reached too. Whenever the loader accepts a file: the table
// constructs and evaluates to finite numbers inside its domain, and outside it throws
// InvalidInput. Only InvalidInput may be thrown by the loader, naming the file.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>

#include "fuzz_common.hpp"
#include "touchless/errors.hpp"
#include "touchless/tabulated.hpp"

using namespace touchless;
using touchless::fuzz::violated;

namespace {

std::string valid_file() {
  const SphereSet<Eigen::Dynamic> target(Eigen::VectorXd::Constant(2, 1.0),
                                         (Eigen::Matrix3Xd(3, 2) << 0, 0, 0, 0, 0, 3).finished());
  const SphereSet<Eigen::Dynamic> servicer(Eigen::VectorXd::Constant(1, 1.0), Eigen::Matrix3Xd::Zero(3, 1));
  TableGrid g;
  g.r_min_m = 6.0, g.r_max_m = 20.0, g.n_face = 4, g.n_radial = 3, g.radial_focus = 0.3;
  TableData t = build_table(msm_sampler(target, servicer, kCoulomb), g, 1);
  t.key = table_key(target, servicer, kCoulomb, g);
  t.description = "fuzz seed";
  return serialize_table(t);
}

// FNV-1a 64 as the format defines its checksum (tabulated.cpp).
std::uint64_t fnv(const std::string& b, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(b[i])) * 1099511628211ULL;
  return h;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string seed = valid_file();
  FuzzedDataProvider p(data, size);
  const unsigned mode = p.ConsumeIntegral<unsigned char>();
  std::string bytes;
  if (mode % 2 == 0) {
    bytes = p.ConsumeRemainingBytesAsString();
  } else {
    bytes = seed;
    const int edits = p.ConsumeIntegralInRange(0, 8);
    for (int k = 0; k < edits && !bytes.empty(); ++k) {
      const std::size_t at = p.ConsumeIntegralInRange<std::size_t>(0, bytes.size() - 1);
      bytes[at] = char(p.ConsumeIntegral<unsigned char>());
    }
    if (p.ConsumeBool()) bytes.resize(p.ConsumeIntegralInRange<std::size_t>(0, bytes.size()));
    if (mode & 2 && bytes.size() >= 8) {  // a consistent checksum over the edited contents
      const std::uint64_t h = fnv(bytes, bytes.size() - 8);
      std::memcpy(&bytes[bytes.size() - 8], &h, 8);
    }
  }
  std::shared_ptr<const TableData> t;
  try {
    t = std::make_shared<const TableData>(parse_table(bytes, "fuzz.tltab"));
  } catch (const InvalidInput& e) {
    if (std::string(e.what()).rfind("truth_table = fuzz.tltab: ", 0) != 0) violated("loader message without the file");
    return 0;
  }
  const TabulatedInteraction ti(t);  // an accepted table must construct
  const TableGrid& g = t->grid;
  TabulatedResult r;
  for (double f : {0.0, 0.3, 0.999}) {
    const double rad = g.r_min_m + f * (g.r_max_m - g.r_min_m);
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(1, 0.2, -0.3), Eigen::Vector3d(-0.1, -1, 0.7),
                                      Eigen::Vector3d(0.5, 0.5, -1)}) {
      ti.evaluate(d.normalized() * rad, 2e4, -2e4, r);
      if (!(r.F_S_B.allFinite() && r.L_T_B.allFinite() && r.C_F.allFinite() && r.q_S.allFinite()))
        violated("non-finite evaluation of an accepted table");
    }
  }
  try {
    ti.evaluate(Eigen::Vector3d(0, 0, g.r_max_m * 1.5), 1.0, 1.0, r);
    violated("a position outside the domain was evaluated");
  } catch (const InvalidInput&) {
  }
  return 0;
}
