// sense-engine merge SHARD... -o plant.sense: the shards of `abstract --shard` as one plant model.
#include "cli.hpp"
#include "stages.hpp"

#include <sense/archive.hpp>
#include <sense/context.hpp>
#include <sense/plant_model.hpp>
#include <sense/plant_shards.hpp>

#include <fmt/format.h>

#include <string>
#include <vector>

namespace sense::cli {
namespace {

class MergeCommand final : public Command {
 public:
  std::string_view name() const override { return "merge"; }
  std::string_view summary() const override { return "combine the shards of a plant abstraction into a plant model"; }
  std::string_view usage() const override { return "SHARD.sense... -o plant.sense"; }
  std::string_view description() const override {
    return "Reads the K files that `abstract --shard I/K` wrote for I = 0..K-1 (in any order, each once)\n"
           "and writes the plant model a single `abstract` would have written: the same relation, boxes\n"
           "and sets, byte for byte (only the metadata's timings differ). Refuses shards of different\n"
           "problems, grids or counts, a shard given twice and a missing one, naming the files.";
  }
  void add_options(po::options_description& visible, po::options_description& hidden,
                   po::positional_options_description& positional) override {
    visible.add_options()("output,o", po::value<std::string>()->required()->value_name("FILE"),
                          "the plant model to write");
    hidden.add_options()("shards", po::value<std::vector<std::string>>()->required(), "the shard files");
    positional.add("shards", -1);
  }

  int run(const po::variables_map& vm, const Globals& globals) override {
    const auto files = vm["shards"].as<std::vector<std::string>>();
    const std::string output = vm["output"].as<std::string>();
    const Archive merged = merge_plant_shards(files, Context::get());
    write_archive(output, merged);
    nlohmann::json j = merged.metadata.extra.at("abstraction");
    j["file"] = output;
    j["problem"] = merged.metadata.extra.value("problem", "");
    print_summary(globals, j, [&] {
      return fmt::format("{}: {} shards merged into the plant model {}\n", program, files.size(), output) +
          abstract_table(j);
    });
    return exit_ok;
  }
};

}  // namespace

std::unique_ptr<Command> make_merge_command() { return std::make_unique<MergeCommand>(); }

}  // namespace sense::cli
