// Proof that the fixed-size MSM hot path does not touch the heap. Built with
// EIGEN_RUNTIME_NO_MALLOC and the templates instantiated in this translation unit.
#include <stdexcept>
#define eigen_assert(x) \
  if (!(x)) throw std::runtime_error("eigen_assert failed: " #x)
#include <catch2/catch.hpp>

#include "touchless/mass.hpp"
#include "touchless/msm.hpp"

using namespace touchless;

namespace {
struct NoMalloc {
  NoMalloc() { Eigen::internal::set_is_malloc_allowed(false); }
  ~NoMalloc() { Eigen::internal::set_is_malloc_allowed(true); }
};

template <int N>
void evaluate_without_heap(int n_spheres) {
  const MassProperties mp = box_and_panel();
  const MsmInteraction<N> msm(msm_model<N>(mp.cm_B_m, n_spheres),
                              SphereSet<1>(VectorN<1>::Constant(2.0), Positions<1>::Zero()));
  typename MsmInteraction<N>::Result res;
  msm.resize(res);
  double sum = 0;
  {
    NoMalloc guard;
    for (int k = 0; k < 100; ++k) {
      const Eigen::Vector3d r(17.5 * std::cos(0.1 * k), 17.5 * std::sin(0.1 * k), 1.0);
      msm.evaluate(r, k % 2 ? 2e4 : -2e4, -2e4, res);
      sum += res.L_T_B.norm() + res.torque(2e4, -2e4).norm();
    }
  }
  CHECK(sum > 0);
}
}  // namespace

TEST_CASE("The malloc guard works: a dynamic allocation under it throws", "[no_malloc]") {
  NoMalloc guard;
  CHECK_THROWS(Eigen::VectorXd(100));
}

TEST_CASE("Fixed-size MSM evaluation allocates nothing", "[no_malloc]") {
  CHECK_NOTHROW(evaluate_without_heap<1>(1));
  CHECK_NOTHROW(evaluate_without_heap<2>(2));
  CHECK_NOTHROW(evaluate_without_heap<3>(3));
}

TEST_CASE("Dynamic-size MSM evaluation into a preallocated result allocates nothing", "[no_malloc]") {
  CHECK_NOTHROW(evaluate_without_heap<Eigen::Dynamic>(3));
}
