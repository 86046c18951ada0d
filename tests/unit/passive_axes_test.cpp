// The plant SDK's passive axes (ode_plant.hpp): a plant that declares the axes its
// right-hand side never reads gets, from the remembered RK4 stages, the same doubles as
// the full integration, whatever order the states come in.
#include <sense/plugin/ode_plant.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace sense {
namespace {

// The kinematic bicycle (f reads the heading x2 and the input) and the aircraft (f reads
// velocity and flight-path angle), with and without the declaration.
template <unsigned Passive>
class Bicycle final : public OdePlant<3, 2, Bicycle<Passive>> {
 public:
  using Base = OdePlant<3, 2, Bicycle<Passive>>;
  using typename Base::Input;
  using typename Base::State;
  static constexpr Growth growth = Growth::none;
  static constexpr unsigned passive_axes = Passive;
  State f(const State& x, const Input& u) const {
    const double alpha = std::atan(std::tan(u[1]) / 2.0);
    return State(u[0] * std::cos(alpha + x[2]) / std::cos(alpha), u[0] * std::sin(alpha + x[2]) / std::cos(alpha),
                 u[0] * std::tan(u[1]));
  }
  std::string describe() const override { return "bicycle"; }
};

template <unsigned Passive>
class Landing final : public OdePlant<3, 2, Landing<Passive>> {
 public:
  using Base = OdePlant<3, 2, Landing<Passive>>;
  using typename Base::Input;
  using typename Base::State;
  static constexpr Growth growth = Growth::none;
  static constexpr unsigned passive_axes = Passive;
  State f(const State& x, const Input& u) const {
    const double c = 1.25 + 4.2 * u[1];
    return State((u[0] * std::cos(u[1]) - (2.7 + 3.08 * c * c) * x[0] * x[0] - 588600 * std::sin(x[1])) / 60000,
                 (u[0] * std::sin(u[1]) + 68.6 * c * x[0] * x[0] - 588600 * std::cos(x[1])) / (60000 * x[0]),
                 x[0] * std::sin(x[1]));
  }
  std::string describe() const override { return "landing"; }
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Posts of `with` and `without` on a grid of points visited plane by plane (as the
// abstraction does: the remembered stages are reused in order), then at random.
template <class With, class Without>
void expect_same_posts(const std::array<double, 3>& lo, const std::array<double, 3>& step,
                       const std::array<double, 2>& u_lo, const std::array<double, 2>& u_step, int nint) {
  With with;
  Without without;
  with.configure({0.25, nint, {}}, Options());
  without.configure({0.25, nint, {}}, Options());
  auto a = with.evaluator();
  auto b = without.evaluator();
  double x[3], u[2], pa[3], pb[3];
  int compared = 0;
  auto compare = [&] {
    a->post(x, u, pa);
    b->post(x, u, pb);
    for (int i = 0; i < 3; ++i)
      ASSERT_TRUE(same_bits(pa[i], pb[i])) << "axis " << i << ": " << pa[i] << " vs " << pb[i];
    ++compared;
  };
  for (int k2 = 0; k2 < 7; ++k2) {
    for (int k1 = 0; k1 < 6; ++k1) {
      for (int k0 = 0; k0 < 6; ++k0) {
        x[0] = lo[0] + step[0] * k0;
        x[1] = lo[1] + step[1] * k1;
        x[2] = lo[2] + step[2] * k2;
        for (int j = 0; j < 6; ++j) {
          u[0] = u_lo[0] + u_step[0] * (j % 2);
          u[1] = u_lo[1] + u_step[1] * (j / 2);
          compare();
        }
      }
    }
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int r = 0; r < 2000; ++r) {
    for (int i = 0; i < 3; ++i) x[i] = lo[i] + step[i] * std::floor(unit(rng) * 6);
    for (int j = 0; j < 2; ++j) u[j] = u_lo[j] + u_step[j] * std::floor(unit(rng) * 3);
    compare();
  }
  EXPECT_EQ(compared, 7 * 6 * 6 * 6 + 2000);
}

TEST(PassiveAxes, RememberedStagesGiveTheIntegrationsDoubles) {
  expect_same_posts<Bicycle<0b011>, Bicycle<0>>({0.1, 0.2, -3.0}, {0.2, 0.2, 0.9}, {-1.0, -1.0}, {0.3, 0.3}, 5);
  expect_same_posts<Landing<0b100>, Landing<0>>({58.0, -0.05, 0.0}, {0.069, 0.0079, 0.17}, {0.0, 0.0},
                                                {32000.0, 0.0155}, 10);
}

}  // namespace
}  // namespace sense
