#pragma once
// What a closed-loop run leaves for a person to open: the trace of a run as
// CSV and the picture of the runs as SVG (sense-engine simulate and sense-ns3
// write the same files, docs/simulation.md).
#include <sense/controller.hpp>
#include <sense/grid.hpp>
#include <sense/ncs_state.hpp>
#include <sense/simulation.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sense::cli {

// One row per step: time, true state, the measurement used, the NCS state believed, the mode,
// the action issued and the input applied, the delays of the packets sent (lost: "lost").
void write_trace(const std::filesystem::path& file, const SimulationRun& run, const NcsStateCodec& codec,
                 const Grid& ugrid, std::size_t dims);

// The runs (up to 20; the first in black) over the obstacles and targets, projected onto
// state axes ax, ay.
std::string run_svg(const Controller& c, std::size_t ax, std::size_t ay, const std::vector<SimulationRun>& runs,
                    const std::string& title);

// The state axes of the picture: --project I,J (default 0,1; a 1-D plant: 0,0). Throws
// sense::Error (usage) for axes the plant does not have.
std::pair<std::size_t, std::size_t> picture_axes(const std::optional<std::string>& project, const Grid& xgrid);

}  // namespace sense::cli
