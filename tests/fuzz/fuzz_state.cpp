// The state text of explore --state and export --reachable-from (docs/fuzzing.md):
// NcsStateCodec::parse on any text, against the models of a few seed files of
// the archive corpus (prolonged, time-varying and information rules, and a
// controller). An accepted state must read back from its canonical text.
#include "fuzz_support.hpp"

#include <sense/archive.hpp>
#include <sense/controller.hpp>
#include <sense/grid.hpp>
#include <sense/ncs_model.hpp>
#include <sense/ncs_state.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

namespace {

struct Model {
  std::string file;
  std::unique_ptr<sense::NcsStateCodec> codec;
};

// Kept to the process's end (never destroyed: their BDDs outlive nothing).
std::vector<Model>* models = nullptr;

void load(const std::string& name) {
  const std::string file = std::string(SENSE_FUZZ_MODELS_DIR) + "/" + name;
  const sense::Archive a = sense::read_archive(file, sense::Context::get());
  Model m{name, nullptr};
  if (a.metadata.kind == sense::ArtifactKind::controller) {
    const sense::Controller c = sense::controller_from(a);
    m.codec = std::make_unique<sense::NcsStateCodec>(c.layout, c.ncs);
  } else {
    const sense::NcsModel n = sense::ncs_model_from(a);
    m.codec = std::make_unique<sense::NcsStateCodec>(n.layout, n);
  }
  models->push_back(std::move(m));
}

// The text parse reads: slot by slot, q or the values as format_value writes them.
std::string canonical(const sense::NcsStateCodec& codec, const sense::Element& state) {
  const nlohmann::json j = codec.to_json(state);
  std::string out;
  for (const std::string& slot : codec.written_slots()) {
    std::string part;
    if (j.at(slot).is_string()) {
      part = j.at(slot).get<std::string>();
    } else {
      for (const auto& v : j.at(slot)) part += (part.empty() ? "" : ",") + sense::format_value(v.get<double>());
    }
    out += (out.empty() ? "" : "/") + part;
  }
  return out;
}

void parse_with(const Model& m, std::string_view text) {
  sense::fuzz::run_input([&] {
    const sense::Element state = m.codec->parse(text);
    (void)m.codec->format(state);
    (void)m.codec->plant_state(state);
    const std::string again = canonical(*m.codec, state);
    bool same = false;
    try {
      same = m.codec->parse(again) == state;
    } catch (const sense::Error& e) {
      std::fprintf(stderr, "sense fuzz: %s\n", e.what());
    }
    if (!same) {
      std::fprintf(stderr, "sense fuzz: state '%s' of %s does not read back from its text '%s'\n",
                   std::string(text).c_str(), m.file.c_str(), again.c_str());
      std::abort();
    }
  });
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  sense::fuzz::init_context();
  models = new std::vector<Model>;
  try {
    for (const char* name : {"ncs-robot16.sense", "ncs-di-tv.sense", "ncs-di-info.sense", "controller-di-gr.sense"})
      load(name);
  } catch (const sense::Error& e) {
    std::fprintf(stderr, "sense fuzz: cannot load the models: %s\n", e.what());
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (const Model& m : *models) parse_with(m, sense::fuzz::text_of(data, size));
  return 0;
}
