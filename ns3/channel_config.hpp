#pragma once
// The channel of a co-simulation as a user writes it: `csma` or `wifi` (the
// built-in set-ups, docs/simulation.md) or a TOML file (examples/ns3/*.toml).
#include "channel_simulation.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace sense::ns3cosim {

// Throws sense::Error naming the file, the line and the key for a malformed or unknown setting.
ns3net::ChannelConfig read_channel(const std::string& name_or_file);
// The channel as the summaries report it.
nlohmann::json to_json(const ns3net::ChannelConfig& channel);

}  // namespace sense::ns3cosim
