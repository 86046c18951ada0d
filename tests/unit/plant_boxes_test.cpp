// The successor boxes (the explicit side of a growth-bound abstraction): the
// plant graph computed from boxes against the graph enumerated from the BDD,
// on random box plants (chains, non-chains, repeats, several dimensions); NCS
// counts from boxes against the symbolic counts; the file section's round trip
// and its corruption errors.
#include <sense/abstraction.hpp>
#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/error.hpp>
#include <sense/ncs_model.hpp>
#include <sense/plant_boxes.hpp>
#include <sense/plant_graph.hpp>
#include <sense/plant_model.hpp>
#include <sense/problem.hpp>

#include "detail/box_terms.hpp"
#include "ncs_util.hpp"
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <random>

namespace sense {
namespace {

using test::constant;
using test::expand;
using test::message_of;

struct BoxPlant {
  std::shared_ptr<PlantBoxes> boxes;
  PlantModel with_boxes, without_boxes;
};

// Random boxes per state. Kind 0: a chain (each axis moves one way as the
// input grows, boxes sometimes repeat); kind 1: independent boxes (rarely a
// chain); states without pairs and removed states in between.
BoxPlant random_box_plant(std::mt19937_64& rng, const std::vector<std::uint64_t>& axes, std::uint64_t inputs) {
  const Grid xg = test::box_grid(axes), ug = test::box_grid({inputs});
  const std::size_t d = axes.size();
  auto b = std::make_shared<PlantBoxes>();
  b->extent = axes;
  b->inputs = inputs;
  b->offsets.push_back(0);
  std::vector<bool> in_set(xg.points(), true);
  std::vector<Transition> t;
  auto pick = [&](std::uint64_t n) { return static_cast<std::uint32_t>(rng() % n); };
  std::vector<std::uint32_t> width(d);  // as a constant growth bound gives: mostly one shape
  for (std::size_t i = 0; i < d; ++i) width[i] = 1 + pick(std::min<std::uint64_t>(3, axes[i]));
  for (std::uint64_t s = 0; s < xg.points(); ++s) {
    in_set[s] = rng() % 8 != 0;
    const int kind = static_cast<int>(rng() % 3);
    if (!in_set[s] || kind == 2) {
      b->offsets.push_back(b->input.size());
      continue;
    }
    std::vector<std::uint32_t> lo(d), hi(d);
    std::vector<int> direction(d);
    for (std::size_t i = 0; i < d; ++i) {
      lo[i] = pick(static_cast<std::uint64_t>(axes[i] - width[i] + 1));
      hi[i] = lo[i] + width[i] - 1;
      direction[i] = rng() % 2 ? 1 : -1;
    }
    for (std::uint64_t a = 0; a < inputs; ++a) {
      if (rng() % 4 == 0) continue;  // this input leaves the grid
      if (kind == 1) {
        for (std::size_t i = 0; i < d; ++i) {
          lo[i] = pick(static_cast<std::uint64_t>(axes[i]));
          hi[i] = std::min<std::uint32_t>(static_cast<std::uint32_t>(axes[i] - 1), lo[i] + pick(3));
        }
      } else if (rng() % 3 != 0) {  // else the same box again
        for (std::size_t i = 0; i < d; ++i) {
          // Move both bounds the same way (or keep one): still monotone.
          const std::uint32_t dl = pick(2), dh = rng() % 3 ? dl : pick(2);
          if (direction[i] > 0) {
            hi[i] = std::min<std::uint32_t>(static_cast<std::uint32_t>(axes[i] - 1), hi[i] + dh);
            lo[i] = std::min(hi[i], lo[i] + dl);
          } else {
            lo[i] = lo[i] >= dl ? lo[i] - dl : 0;
            hi[i] = std::max(lo[i], hi[i] >= dh ? hi[i] - dh : 0);
          }
        }
      }
      b->input.push_back(static_cast<std::uint32_t>(a));
      b->bounds.insert(b->bounds.end(), lo.begin(), lo.end());
      b->bounds.insert(b->bounds.end(), hi.begin(), hi.end());
      std::vector<std::uint64_t> cell(lo.begin(), lo.end());
      while (true) {
        t.push_back({s, a, xg.flat(cell)});
        std::size_t i = 0;
        while (i < d && cell[i] == hi[i]) cell[i] = lo[i], ++i;
        if (i == d) break;
        ++cell[i];
      }
    }
    b->offsets.push_back(b->input.size());
  }
  const ExplicitSystem sys = ExplicitSystem::from_transitions(xg.points(), inputs, t);
  const auto layout = plant_layout(xg, ug, Context::get());
  Set states = Set::empty(layout, {{0, Copy::current}});
  std::vector<std::uint64_t> idx(d);
  for (std::uint64_t s = 0; s < xg.points(); ++s) {
    if (!in_set[s]) continue;
    xg.unflat(s, idx);
    states = states | Set::point(layout, {{0, Copy::current}}, idx);
  }
  const PlantModel plain{layout, sys.to_relation(layout, 0, 1, 0), states, {}, 1.0, nullptr, nullptr, nullptr};
  PlantModel boxed = plain;
  boxed.boxes = b;
  return {b, boxed, plain};
}

using Weight = PlantGraph::Weight;

std::vector<Weight> random_vector(std::mt19937_64& rng, std::uint64_t n) {
  std::vector<Weight> v(n);
  for (Weight& w : v) w = rng() % 1000;
  return v;
}

TEST(PlantBoxes, TheBoxGraphAgreesWithTheEnumeratedGraph) {
  std::mt19937_64 rng(71);
  int chains = 0, others = 0, groups = 0;
  const std::vector<std::vector<std::uint64_t>> shapes = {{9},  {5, 4},   {4, 3, 3},    {3, 2, 3, 2},
                                                          {60}, {12, 10}, {12, 4, 5, 4}};
  for (int round = 0; round < 49; ++round) {
    const std::vector<std::uint64_t>& axes = shapes[static_cast<std::size_t>(round) % shapes.size()];
    const BoxPlant p = random_box_plant(rng, axes, 2 + rng() % 5);
    const auto boxed = plant_graph(p.with_boxes), plain = plant_graph(p.without_boxes);
    ASSERT_TRUE(boxed && plain);
    ASSERT_TRUE(boxed->boxes) << "the graph of a plant with boxes uses them";
    ASSERT_FALSE(plain->boxes);
    EXPECT_EQ(boxed->degree, plain->degree);
    EXPECT_EQ(boxed->in_state_set, plain->in_state_set);
    EXPECT_EQ(p.boxes->transitions(), p.with_boxes.transitions.count());
    for (std::uint64_t x = 0; x < boxed->states; ++x) {
      if (p.boxes->offsets[x + 1] - p.boxes->offsets[x] < 2) continue;
      const bool chain = boxed->terms->union_offsets[x + 1] == boxed->terms->union_offsets[x];
      (chain ? chains : others)++;
    }
    groups += static_cast<int>(boxed->terms->groups.size());
    // Every group by window sums, then every group by corners.
    BoxTerms windows = *boxed->terms, corners = *boxed->terms;
    windows.window_cost = 0;
    corners.window_cost = 1e300;
    for (int k = 0; k < 3; ++k) {
      const auto v = random_vector(rng, boxed->states), w = random_vector(rng, boxed->states);
      const auto a = boxed->forward(v), b = plain->forward(v);
      ASSERT_TRUE(a && b);
      EXPECT_EQ(*a, *b) << "round " << round;
      const auto both = boxed->forward(v, w);
      ASSERT_TRUE(both);
      EXPECT_EQ(both->first, *b);
      EXPECT_EQ(both->second, *plain->forward(w));
      for (const BoxTerms* t : {&windows, &corners}) {
        std::vector<std::vector<Weight>> out;
        forward_terms(*t, {&v, &w}, out);
        EXPECT_EQ(out[0], *b) << "round " << round << (t == &windows ? " windows" : " corners");
        EXPECT_EQ(out[1], both->second) << "round " << round << (t == &windows ? " windows" : " corners");
      }
    }
    // Aᵀ (the push of the chain sums) against the enumerated edges, in 64 and
    // 128 bits, by window passes and by corners; and the chain sums themselves.
    for (int k = 0; k < 2; ++k) {
      std::vector<std::uint64_t> p(boxed->states);
      std::vector<Weight> big(boxed->states), expected(boxed->states, 0), expected_big(boxed->states, 0);
      for (std::uint64_t x = 0; x < boxed->states; ++x) {
        p[x] = rng() % 1000;
        big[x] = (Weight(1) << 80) + rng();
      }
      for (std::uint64_t x = 0; x < plain->states; ++x) {
        for (std::uint64_t i = plain->offsets[x]; i < plain->offsets[x + 1]; ++i) {
          expected[plain->targets[i]] += p[x];
          expected_big[plain->targets[i]] += big[x];
        }
      }
      for (const BoxTerms* t : std::initializer_list<const BoxTerms*>{boxed->terms.get(), &windows, &corners}) {
        const std::string how = t == &windows ? " windows" : t == &corners ? " corners" : "";
        std::vector<std::uint64_t> out;
        backward_terms<std::uint64_t>(*t, &p, out);
        EXPECT_EQ(std::vector<Weight>(out.begin(), out.end()), expected) << "round " << round << how;
        std::vector<Weight> out_big;
        backward_terms<Weight>(*t, &big, out_big);
        EXPECT_EQ(out_big, expected_big) << "round " << round << how;
        std::vector<std::uint64_t> ones;
        backward_terms<std::uint64_t>(*t, nullptr, ones);
        for (std::uint64_t y = 0; y < boxed->states; ++y) {
          std::uint64_t in = 0;
          for (std::uint64_t x = 0; x < plain->states; ++x) in += plain->has_edge(x, y) ? 1 : 0;
          ASSERT_EQ(ones[y], in) << "round " << round << how << " in-degree of " << y;
        }
      }
    }
    EXPECT_EQ(*boxed->chain_sums(4), *plain->chain_sums(4)) << "round " << round;
    EXPECT_EQ(boxed->transitions, plain->transitions);
    for (std::uint64_t to = 0; to < boxed->states; ++to) EXPECT_EQ(boxed->has_edge(0, to), plain->has_edge(0, to));
  }
  EXPECT_GT(chains, 100) << "too few states of several boxes in a chain";
  EXPECT_GT(others, 20) << "too few states whose boxes are no chain";
  EXPECT_GT(groups, 100) << "too few shapes";
}

TEST(PlantBoxes, NcsCountsFromBoxesEqualTheSymbolicCounts) {
  std::mt19937_64 rng(72);
  for (const auto& [n, m] : std::vector<std::pair<int, int>>{{1, 1}, {2, 1}, {2, 2}, {3, 2}, {4, 1}}) {
    const BoxPlant p = random_box_plant(rng, {4, 3}, 3);
    for (const std::string compat : {"none", "sense"}) {
      const NcsModel boxed = expand(p.with_boxes, "prolonged", constant(n, m), std::nullopt, {{"compat", compat}});
      const NcsModel plain = expand(p.without_boxes, "prolonged", constant(n, m), std::nullopt, {{"compat", compat}});
      ASSERT_TRUE(boxed.transition_count.has_value());
      EXPECT_EQ(boxed.transitions(), plain.transitions()) << n << "," << m << " " << compat;
      EXPECT_EQ(boxed.transitions(), boxed.transitions_symbolic()) << n << "," << m << " " << compat;
      EXPECT_EQ(boxed.valid_transitions(), Set(boxed.layout, boxed.step_space(), boxed.valid() & boxed.step).count());
      if (compat == "none") {
        EXPECT_EQ(boxed.states(), boxed.states_symbolic());
      }
    }
  }
}

TEST(PlantBoxes, TheAbstractionGivesBoxesThatMakeItsRelation) {
  const Problem problem = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/di.toml");
  const auto plant = make_plant(problem, test::registry());
  const PlantAbstraction a =
      abstract_plant(*plant, problem.states, problem.inputs, removed_cells(problem), {}, Context::get());
  ASSERT_TRUE(a.boxes);
  EXPECT_EQ(a.boxes->pairs(), a.stats.pairs);
  EXPECT_EQ(a.boxes->transitions(), a.stats.transitions);
  PlantModel plain = plant_model_of(a, 1.0);
  plain.boxes = nullptr;
  const auto boxed = plant_graph(plant_model_of(a, 1.0)), enumerated = plant_graph(plain);
  EXPECT_EQ(boxed->degree, enumerated->degree);
  std::mt19937_64 rng(73);
  const auto v = random_vector(rng, boxed->states);
  EXPECT_EQ(*boxed->forward(v), *enumerated->forward(v));
}

TEST(PlantBoxes, TheSectionRoundTripsAndRefusesDamage) {
  std::mt19937_64 rng(74);
  const BoxPlant p = random_box_plant(rng, {5, 4}, 4);
  const Grid& xg = p.with_boxes.layout->slot(0).grid;
  const Grid& ug = p.with_boxes.layout->slot(1).grid;
  const std::string bytes = encode_boxes(*p.boxes);
  const PlantBoxes back = materialize(encoded_boxes(bytes, xg, ug, "p.sense"));
  EXPECT_EQ(back.extent, p.boxes->extent);
  EXPECT_EQ(back.offsets, p.boxes->offsets);
  EXPECT_EQ(back.input, p.boxes->input);
  EXPECT_EQ(back.bounds, p.boxes->bounds);

  auto walk = [&](std::string damaged) { materialize(encoded_boxes(std::move(damaged), xg, ug, "p.sense")); };
  EXPECT_NE(message_of([&] {
              walk(bytes.substr(0, bytes.size() - 5));
            }).find("'p.sense' is corrupted: the boxes section has"),
            std::string::npos);
  EXPECT_NE(message_of([&] { walk(bytes.substr(0, 20)); }).find("ended early"), std::string::npos);
  EXPECT_NE(message_of([&] { walk("JUNK" + bytes.substr(4)); }).find("unknown header"), std::string::npos);
  std::string flipped = bytes;
  flipped[flipped.size() / 2] ^= 0x5A;
  EXPECT_NE(message_of([&] { walk(flipped); }).find("'p.sense' is corrupted: the boxes section has"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              encoded_boxes(bytes, test::box_grid({5, 5}), ug, "p.sense");
            }).find("axis 1 of 4 points"),
            std::string::npos);
  EXPECT_NE(message_of([&] { encoded_boxes(bytes, xg, test::box_grid({3}), "p.sense"); }).find("4 inputs"),
            std::string::npos);
}

// Found reading the code while fuzzing (issue 19): a block size near 2^64 made the block count
// wrap to 0, so a header with no blocks was accepted and walking it read past an empty vector.
TEST(PlantBoxes, ABlockSizeThatWrapsTheBlockCountIsRefused) {
  std::string bytes = "BOX1";
  for (const std::uint64_t v : {2ULL, 16ULL, 16ULL, 9ULL, 256ULL, 0ULL, ~0ULL, 0ULL})
    for (int i = 0; i < 8; ++i) bytes += static_cast<char>(v >> (8 * i));
  const Grid xg = test::box_grid({16, 16}), ug = test::box_grid({9});
  EXPECT_THROW(materialize(encoded_boxes(bytes, xg, ug, "p.sense")), Error);
}

TEST(PlantBoxes, LargePlantsDecodeInBlocksOnThreads) {
  std::mt19937_64 rng(75);
  const BoxPlant p = random_box_plant(rng, {100, 90}, 3);  // 9,000 states: 3 blocks, 2 ranges
  const Grid& xg = p.with_boxes.layout->slot(0).grid;
  const Grid& ug = p.with_boxes.layout->slot(1).grid;
  PlantModel encoded = p.without_boxes;
  encoded.boxes = std::make_shared<const PlantBoxes>(encoded_boxes(encode_boxes(*p.boxes), xg, ug, "big.sense"));
  ASSERT_GT(encoded.boxes->blocks.size(), 2u);
  EXPECT_EQ(materialize(*encoded.boxes).bounds, p.boxes->bounds);
  const auto from_file = plant_graph(encoded), in_memory = plant_graph(p.with_boxes),
             plain = plant_graph(p.without_boxes);
  EXPECT_EQ(from_file->degree, plain->degree);
  EXPECT_EQ(in_memory->degree, plain->degree);
  const auto v = random_vector(rng, plain->states);
  EXPECT_EQ(*from_file->forward(v), *plain->forward(v));
  EXPECT_EQ(*in_memory->forward(v), *plain->forward(v));
  // A range that starts inside a block decodes from the block's start.
  std::uint64_t visited = 0;
  encoded.boxes->for_each_state(
      [&](std::uint64_t s, const std::uint32_t*, const std::uint32_t*, std::size_t n) {
        EXPECT_EQ(n, p.boxes->offsets[s + 1] - p.boxes->offsets[s]);
        ++visited;
        return true;
      },
      5000, 5100);
  EXPECT_EQ(visited, 100u);
}

TEST(PlantBoxes, PlantFilesCarryTheBoxes) {
  const Problem problem = load_problem(std::string(SENSE_EXAMPLES_DIR) + "/di.toml");
  const auto plant = make_plant(problem, test::registry());
  const PlantAbstraction a =
      abstract_plant(*plant, problem.states, problem.inputs, removed_cells(problem), {}, Context::get());
  const Archive archive = plant_archive(problem, *plant, a);
  const std::string bytes = encode_archive(archive);
  const Archive back = decode_archive(bytes, "di.sense", Context::get());
  EXPECT_EQ(back.format_version, 2u);
  const PlantModel pm = plant_model_from(back);
  ASSERT_TRUE(pm.boxes);
  EXPECT_TRUE(pm.boxes->is_encoded());
  EXPECT_EQ(materialize(*pm.boxes).bounds, a.boxes->bounds);
  const NcsModel model = expand(pm, "prolonged", constant(2, 2), std::nullopt, {{"compat", std::string("sense")}});
  EXPECT_EQ(model.transitions(), 14096u);

  // Boxes that do not make the relation are refused when the file is read.
  Archive wrong = archive;
  PlantBoxes fewer = *a.boxes;
  fewer.input.pop_back();  // the last pair is lost
  fewer.bounds.resize(fewer.bounds.size() - 2 * fewer.dimension());
  for (std::uint64_t& o : fewer.offsets) o = std::min<std::uint64_t>(o, fewer.pairs());
  wrong.sections = {{"boxes", encode_boxes(fewer)}};
  const Archive read = decode_archive(encode_archive(wrong), "di.sense", Context::get());
  const PlantModel damaged = plant_model_from(read);
  EXPECT_NE(message_of([&] {
              expand(damaged, "prolonged", constant(2, 2));
            }).find("'di.sense' is corrupted: its successor boxes hold"),
            std::string::npos);
}

}  // namespace
}  // namespace sense
