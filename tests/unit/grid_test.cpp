#include <sense/error.hpp>
#include <sense/grid.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace sense {
namespace {

Grid grid(std::vector<double> lb, std::vector<double> ub, std::vector<double> eta, std::vector<double> z = {}) {
  return Grid::from_bounds(lb, ub, eta, z);
}

TEST(Grid, DoubleIntegratorMatchesScotsBitForBit) {
  const Grid g = grid({0.6, 0.3}, {3.4, 3.3}, {0.2, 0.3});
  EXPECT_EQ(g.axis(0).points, 15u);
  EXPECT_EQ(g.axis(0).bits, 4);
  EXPECT_EQ(g.axis(0).first, 0.6000000000000001);  // 3 * 0.2 in IEEE, not 0.6
  EXPECT_NE(g.axis(0).first, 0.6);
  EXPECT_EQ(g.axis(0).last(), 3.4000000000000004);
  EXPECT_EQ(g.axis(1).points, 11u);
  EXPECT_EQ(g.axis(1).first, 0.3);
  EXPECT_EQ(g.axis(1).last(), 3.3);
  EXPECT_EQ(g.points(), 165u);
  EXPECT_EQ(g.total_bits(), 8);

  const Grid u = grid({0}, {1}, {0.3});
  ASSERT_EQ(u.axis(0).points, 4u);
  EXPECT_EQ(u.axis(0).bits, 2);
  EXPECT_EQ(u.axis(0).value(0), 0.0);
  EXPECT_EQ(u.axis(0).value(1), 0.3);
  EXPECT_EQ(u.axis(0).value(2), 0.6);
  EXPECT_EQ(u.axis(0).value(3), 0.8999999999999999);
}

TEST(Grid, FloatingPointDivisionLosesPointsAsInScots) {
  // Jet: -1.9/0.025 = -75.99999999999999, so 151 points, not 153.
  const Grid jet = grid({-1.9, -1.9}, {1.9, 1.9}, {0.025, 0.025});
  EXPECT_EQ(jet.axis(0).points, 151u);
  EXPECT_EQ(jet.axis(0).bits, 8);
  EXPECT_EQ(jet.axis(0).first, -1.875);
  EXPECT_EQ(jet.axis(0).last(), 1.875);
  // DC-DC: 5.85/0.0005 = 11699.999999999998, so 800 points on axis 1.
  const double eta = 2 / 4e3;
  const Grid dcdc = grid({1.15, 5.45}, {1.55, 5.85}, {eta, eta});
  EXPECT_EQ(dcdc.axis(0).points, 801u);
  EXPECT_EQ(dcdc.axis(0).first, 1.1500000000000001);
  EXPECT_EQ(dcdc.axis(1).points, 800u);
  EXPECT_EQ(dcdc.axis(1).last(), 5.8495);
  EXPECT_EQ(dcdc.axis(0).bits, 10);
  EXPECT_EQ(dcdc.points(), 640800u);
  // onedim: -4.1/0.1 = -40.99999999999999, so 81 points starting at -4.
  const Grid onedim = grid({-4.1}, {4.1}, {0.1});
  EXPECT_EQ(onedim.axis(0).points, 81u);
  EXPECT_EQ(onedim.axis(0).first, -4.0);
  EXPECT_EQ(onedim.axis(0).bits, 7);
}

TEST(Grid, SinglePointAxisHasOneBit) {
  const Grid g = grid({0}, {1.5}, {1});
  EXPECT_EQ(g.axis(0).points, 2u);
  const Grid one = grid({0.5}, {1.5}, {1});
  EXPECT_EQ(one.axis(0).points, 1u);
  EXPECT_EQ(one.axis(0).bits, 1);
  EXPECT_EQ(Grid::discrete(1).axis(0).bits, 1);
  EXPECT_EQ(Grid::discrete(5).axis(0).bits, 3);
  EXPECT_EQ(Grid::discrete(8).axis(0).bits, 3);
  EXPECT_EQ(Grid::discrete(9).axis(0).bits, 4);
}

TEST(Grid, IndexOfRoundsHalfAwayFromZeroAndRejectsOutside) {
  const Grid g = grid({0}, {15}, {1});
  const Axis& a = g.axis(0);
  EXPECT_EQ(a.index_of(2.5), 3u);  // lround rounds half away from zero
  EXPECT_EQ(a.index_of(2.49), 2u);
  EXPECT_EQ(a.index_of(-0.49), 0u);
  EXPECT_EQ(a.index_of(-0.5), std::nullopt);  // lround(-0.5) = -1: SCOTS would compute an invalid code
  EXPECT_EQ(a.index_of(15.5), std::nullopt);  // lround(15.5) = 16 is no grid point
  EXPECT_EQ(a.index_of(-0.51), std::nullopt);
  EXPECT_EQ(a.index_of(std::nan("")), std::nullopt);
  const Grid di = grid({0.6}, {3.4}, {0.2});
  EXPECT_EQ(di.axis(0).index_of(0.6), 0u);
  EXPECT_EQ(di.axis(0).index_of(3.4), 14u);
}

TEST(Grid, FlatIndexRoundTripsWithAxisZeroFastest) {
  const Grid g = grid({0, 0, 0}, {2, 3, 4}, {1, 1, 1});
  std::vector<std::uint64_t> idx(3);
  for (std::uint64_t id = 0; id < g.points(); ++id) {
    g.unflat(id, idx);
    EXPECT_EQ(g.flat(idx), id);
  }
  const std::uint64_t first[] = {1, 0, 0};
  EXPECT_EQ(g.flat(first), 1u);
  const std::uint64_t second[] = {0, 1, 0};
  EXPECT_EQ(g.flat(second), 3u);
}

TEST(Grid, BadBoundsAreRefusedWithAClearMessage) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([] { grid({1}, {0}, {0.1}); }).find("upper bound 0 is below lower bound 1"), std::string::npos);
  EXPECT_NE(message([] { grid({0}, {1}, {0}); }).find("eta must be positive"), std::string::npos);
  EXPECT_NE(message([] { grid({0}, {1}, {-0.5}); }).find("eta must be positive"), std::string::npos);
  EXPECT_NE(message([] { grid({0}, {0.05}, {0.1}); }).find("shorter than eta"), std::string::npos);
  EXPECT_NE(message([] { grid({0}, {INFINITY}, {0.1}); }).find("finite"), std::string::npos);
  EXPECT_NE(message([] { grid({0, 0}, {1}, {0.1}); }).find("disagree"), std::string::npos);
  EXPECT_NE(message([] { grid({0}, {1e6}, {1e-15}); }).find("2^62"), std::string::npos);
  EXPECT_THROW(grid({0}, {1}, {0.1}, {-1}), Error);
}

TEST(Grid, PointCountOverflowIsAnError) {
  const Grid g = grid({0, 0, 0, 0}, {1e5, 1e5, 1e5, 1e5}, {1e-1, 1e-1, 1e-1, 1e-1});
  EXPECT_THROW(g.points(), Error);
  EXPECT_GT(g.points_approx(), 1e23);
}

// Cell ranges of sets from CASES.md (each one checked there against SCOTS).
TEST(Grid, CellRangesMatchScotsPolytopeSets) {
  const Grid di = grid({0.6, 0.3}, {3.4, 3.3}, {0.2, 0.3});
  EXPECT_EQ(di.cell_range(0, 2.4, 3.4, BoxMode::inner), std::make_pair(std::uint64_t{10}, std::uint64_t{13}));
  EXPECT_EQ(di.cell_range(1, 1.5, 3.3, BoxMode::inner), std::make_pair(std::uint64_t{5}, std::uint64_t{9}));

  const Grid robot = grid({0, 0}, {63, 63}, {1, 1});
  EXPECT_EQ(robot.cell_range(0, 5, 15, BoxMode::outer), std::make_pair(std::uint64_t{5}, std::uint64_t{15}));
  EXPECT_EQ(robot.cell_range(1, 20, 22, BoxMode::outer), std::make_pair(std::uint64_t{20}, std::uint64_t{22}));

  // vehi_h1: edges at 2.5 coincide with cell edges; INNER excludes those cells.
  const Grid vehi = grid({0, 0}, {5, 5}, {0.2, 0.2});
  EXPECT_EQ(vehi.cell_range(0, 2.5, 5, BoxMode::inner), std::make_pair(std::uint64_t{14}, std::uint64_t{24}));
  EXPECT_EQ(vehi.cell_range(1, 0, 2.5, BoxMode::inner), std::make_pair(std::uint64_t{1}, std::uint64_t{11}));
  EXPECT_EQ(vehi.cell_range(0, 2.2, 2.4, BoxMode::outer), std::make_pair(std::uint64_t{11}, std::uint64_t{12}));

  // SCOTS DC-DC safe set: codes 1..799 on both axes.
  const double eta = 2 / 4e3;
  const Grid dcdc = grid({1.15, 5.45}, {1.55, 5.85}, {eta, eta});
  EXPECT_EQ(dcdc.cell_range(0, 1.15, 1.55, BoxMode::inner), std::make_pair(std::uint64_t{1}, std::uint64_t{799}));
  EXPECT_EQ(dcdc.cell_range(1, 5.45, 5.85, BoxMode::inner), std::make_pair(std::uint64_t{1}, std::uint64_t{799}));

  // vehi_h3_overapprox: the cell radius includes z.
  const Grid over = grid({0, 0}, {6, 5}, {0.05, 0.05}, {0.015, 0.015});
  EXPECT_EQ(over.cell_range(0, 1.2, 1.4, BoxMode::outer), std::make_pair(std::uint64_t{24}, std::uint64_t{28}));
  EXPECT_EQ(over.cell_range(1, 2.4, 5, BoxMode::outer), std::make_pair(std::uint64_t{48}, std::uint64_t{100}));
  EXPECT_EQ(over.cell_range(0, 4.8, 6, BoxMode::inner), std::make_pair(std::uint64_t{97}, std::uint64_t{119}));
  EXPECT_EQ(over.cell_range(1, 2.9, 5, BoxMode::inner), std::make_pair(std::uint64_t{59}, std::uint64_t{99}));

  // Nothing inside or touching.
  EXPECT_EQ(robot.cell_range(0, 70, 80, BoxMode::outer), std::nullopt);
  EXPECT_EQ(robot.cell_range(0, 3.2, 3.4, BoxMode::inner), std::nullopt);
}

// Regression (issue 19, finding 13): `dump` printed 1.1500000000000001. Values are shown to 12
// significant digits, and a value so written still names its grid point.
TEST(Grid, FormatValueIsShortAndNamesItsGridPoint) {
  EXPECT_EQ(format_value(0.6000000000000001), "0.6");
  EXPECT_EQ(format_value(1.1500000000000001), "1.15");
  EXPECT_EQ(format_value(0.3), "0.3");
  EXPECT_EQ(format_value(-2), "-2");
  EXPECT_EQ(format_value(1e-7), "1e-07");
  const Grid g = grid({0.6, -1.0}, {3.4, 1.0}, {0.2, 0.1});
  for (std::uint64_t i = 0; i < g.axis(0).points; ++i) {
    for (std::uint64_t j = 0; j < g.axis(1).points; ++j) {
      const std::vector<double> v = g.values_of(std::vector<std::uint64_t>{i, j});
      const std::vector<double> read{std::stod(format_value(v[0])), std::stod(format_value(v[1]))};
      EXPECT_EQ(g.indices_of(read), (std::vector<std::uint64_t>{i, j}));
    }
  }
}

}  // namespace
}  // namespace sense
