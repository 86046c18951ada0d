// The actuator (sense/actuator.hpp): the newest action that has arrived among those sent
// ca_min..ca_max instants ago, the input held otherwise, u0 while the channel initialises.
#include <sense/actuator.hpp>

#include <gtest/gtest.h>

namespace {

const sense::Element u0{0}, a{1}, b{2}, c{3};

TEST(Actuator, OnePeriodOfDelayAppliesEachActionAtTheNextInstant) {
  sense::Actuator act({1, 1, 1, 1}, u0);
  EXPECT_EQ(act.apply(0), u0);  // nothing can have been sent one instant before 0
  act.arrived(0, a);
  EXPECT_EQ(act.apply(1), a);
  EXPECT_EQ(act.apply(2), a);  // the action sent at 1 was lost: hold
  act.arrived(2, b);
  EXPECT_EQ(act.apply(3), b);
}

TEST(Actuator, TheNewestArrivedActionWinsAndOldOnesExpire) {
  sense::Actuator act({1, 1, 1, 3}, u0);
  EXPECT_EQ(act.apply(0), u0);
  EXPECT_EQ(act.apply(1), u0);  // the window reaches before step 0: u0
  act.arrived(0, a);
  EXPECT_EQ(act.apply(2), a);
  EXPECT_EQ(act.apply(3), a);
  EXPECT_EQ(act.apply(4), a);  // nothing new: hold
  // Out of order: the action sent at 5 overtakes the one sent at 4.
  act.arrived(5, c);
  act.arrived(4, b);
  EXPECT_EQ(act.apply(6), c);
  EXPECT_TRUE(act.still_applicable(4, 7));
  EXPECT_FALSE(act.still_applicable(4, 8));
  // One sent at 6 that arrives by 9 is too old then (ca_max = 3 allows 9): it acts; one sent
  // at 6 offered at 10 never does.
  sense::Actuator late({1, 1, 1, 3}, u0);
  for (std::size_t k = 0; k < 10; ++k) late.apply(k);
  late.arrived(6, b);
  EXPECT_EQ(late.apply(10), u0);  // held: the packet is beyond ca_max
}

TEST(Actuator, AnEarlyActionWaitsForTheMinimumDelay) {
  sense::Actuator act({1, 1, 2, 2}, u0);
  act.arrived(0, a);  // arrives within a period, but the model applies it two instants after sending
  EXPECT_EQ(act.apply(0), u0);
  EXPECT_EQ(act.apply(1), u0);
  EXPECT_EQ(act.apply(2), a);
  act.arrived(2, b);
  act.arrived(3, c);
  EXPECT_EQ(act.apply(3), a);  // b is due at 4, c at 5
  EXPECT_EQ(act.apply(4), b);
  EXPECT_EQ(act.apply(5), c);
}

}  // namespace
