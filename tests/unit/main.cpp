// One BuDDy session per process (ctest runs every test in its own process;
// running the binary directly runs them all in one).
#include <sense/context.hpp>

#include <gtest/gtest.h>

namespace {
class BddEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    sense::ContextOptions options;
    options.initial_nodes = 1 << 16;  // small, so that node-limit tests are cheap
    options.cache_size = 1 << 14;
    sense::Context::init(options);
  }
};
}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::AddGlobalTestEnvironment(new BddEnvironment);
  return RUN_ALL_TESTS();
}
