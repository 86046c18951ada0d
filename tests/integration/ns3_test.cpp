// sense-ns3 end to end (docs/simulation.md, "Over a simulated network"): controllers run over
// ns-3 channels of both kinds (CSMA behind an uplink, an 802.11 cell), channels beyond the
// model's bounds reported as such, calibrated bounds giving a controller that runs clean, and
// the co-simulation equal to simulate's run under the same delays.
#include "cli_fixture.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

using nlohmann::json;

const std::string examples = SENSE_EXAMPLES_DIR;
const std::string channels = SENSE_EXAMPLES_DIR "/ns3/";

class Ns3 : public Cli {
 protected:
  Result ns3(const std::string& args) const { return run_program(SENSE_NS3_EXE, args); }

  // The robot example (prolonged, delays (2,2), GF T1 and GF T2) and robot16 under rule
  // information with time-varying delays 1..2 in both channels.
  void make_controllers() const {
    ASSERT_EQ(run("-q run '" + examples + "/robot.toml' -o robot").code, 0);
    ASSERT_EQ(run("-q abstract '" + examples + "/robot16.toml' -o plant16.sense").code, 0);
    ASSERT_EQ(run("-q expand plant16.sense --rule information --sc 1:2 --ca 1:2 --initial-input 1,1 "
                  "--rule-option order=interleaved -o info.sense")
                  .code,
              0);
    ASSERT_EQ(run("-q synthesize info.sense --spec generalized_recurrence --target T1 --target T2 "
                  "--initial-state 0,10 -o info-controller.sense")
                  .code,
              0);
  }

  json run_json(const std::string& args, int expected_code = 0) const {
    const Result r = ns3("run " + args + " --json");
    EXPECT_EQ(r.code, expected_code) << args << "\n" << r.err;
    try {
      return json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << args << ": no JSON summary (" << e.what() << ")\n" << r.out << r.err;
      return json::object();
    }
  }
};

TEST_F(Ns3, ControllersHoldOverBothChannelTypesWithinTheirBounds) {
  make_controllers();
  for (const std::string channel : {"uplink", "wlan"}) {
    const std::string ch = " --channel '" + channels + channel + ".toml' --runs 4";
    for (const std::string controller : {"robot/controller.sense", "info-controller.sense --initial 0,10"}) {
      const json j = run_json(controller + ch + " -o out");
      EXPECT_EQ(j["violations"], 0) << channel << " " << controller;
      EXPECT_EQ(j["reconstruction_mismatches"], 0) << channel << " " << controller;
      EXPECT_EQ(j["network"]["within_bounds"], true) << channel << " " << controller << j["network"].dump(1);
      EXPECT_EQ(j["network"]["sensor"]["sent"], j["network"]["sensor"]["delivered"]) << channel;
      EXPECT_EQ(j["channel"]["type"], channel == "wlan" ? "wifi" : "csma");
      EXPECT_GT(j["network"]["cross_packets"].get<std::size_t>(), 0u) << channel;  // the medium was shared
      for (const std::string file : {"trace.csv", "run.svg", "packets.csv", "summary.json"})
        EXPECT_TRUE(fs::exists(dir / "out" / file)) << file;
      EXPECT_EQ(read(dir / "out" / "run.svg").rfind("<svg", 0), 0u);
    }
  }
  // Over the uplink the delays really vary: both channels see more than one delay.
  const json j = run_json("robot/controller.sense --channel '" + channels + "uplink.toml' --runs 4 -o out");
  EXPECT_GT(j["network"]["sensor"]["periods"].size(), 1u) << j["network"].dump(1);
  EXPECT_GT(j["network"]["actuator"]["periods"].size(), 1u) << j["network"].dump(1);
  // The text summary names both channels.
  const Result text = ns3("run robot/controller.sense --channel '" + channels + "uplink.toml' -o out");
  EXPECT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("sensor to controller:"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("controller to actuator:"), std::string::npos) << text.out;
}

TEST_F(Ns3, AChannelBeyondTheModelsBoundsIsReported) {
  make_controllers();
  // The overloaded uplink loses packets in bursts: beyond both models (the robot's covers no
  // loss, the information model none here either); its runs break the specification.
  for (const std::string controller : {"robot/controller.sense", "info-controller.sense --initial 0,10"}) {
    const Result r =
        ns3("run " + controller + " --channel '" + channels + "uplink-overloaded.toml' --runs 4 -o o --json");
    const json j = json::parse(r.out);
    EXPECT_EQ(j["network"]["within_bounds"], false) << controller;
    EXPECT_GT(j["network"]["sensor"]["lost"].get<std::size_t>() + j["network"]["actuator"]["lost"].get<std::size_t>(),
              0u);
    EXPECT_GT(j["network"]["sensor"]["loss_runs_beyond_bound"].get<std::size_t>() +
                  j["network"]["actuator"]["loss_runs_beyond_bound"].get<std::size_t>(),
              0u);
    EXPECT_EQ(r.code, j["violations"].get<std::size_t>() > 0 ? 1 : 0);
    EXPECT_TRUE(j["replay_trace"].is_null());
  }
  // A deep queue at the uplink: nothing is lost, but packets come later than the bounds allow
  // (the controller drops such measurements, the actuator such actions).
  const json bloat =
      run_json("robot/controller.sense --channel '" + channels + "uplink-bufferbloat.toml' --runs 4 -o b", 1);
  EXPECT_EQ(bloat["network"]["within_bounds"], false);
  EXPECT_GT(bloat["network"]["sensor"]["late"].get<std::size_t>(), 0u) << bloat["network"].dump(1);
  EXPECT_GT(bloat["network"]["actuator"]["late"].get<std::size_t>(), 0u) << bloat["network"].dump(1);
  EXPECT_GT(bloat["violations"].get<std::size_t>(), 0u);
  // The edge of the 802.11 cell: hidden stations, and actions lost after every retry.
  const Result r = ns3("run robot/controller.sense --channel '" + channels + "wlan-edge.toml' --runs 4 -o e");
  EXPECT_NE(r.err.find("went beyond the model's bounds"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.out.find("went beyond the model's bounds"), std::string::npos) << r.out;
}

// The loop the calibration sees is the loop that runs: the bounds it derives from the channel
// (the uplink, 3 runs), given to expand, give a controller that runs clean over the same runs.
TEST_F(Ns3, CalibratedBoundsGiveAControllerThatRunsClean) {
  const Result c = ns3("calibrate --channel '" + channels + "uplink.toml' --problem '" + examples +
                       "/robot16.toml' --steps 400 --runs 3 -o cal --json");
  ASSERT_EQ(c.code, 0) << c.err;
  const json cal = json::parse(c.out);
  EXPECT_TRUE(fs::exists(dir / "cal" / "histogram.csv"));
  EXPECT_TRUE(fs::exists(dir / "cal" / "packets.csv"));
  EXPECT_EQ(cal["sensor"]["sent"], 1200);
  EXPECT_EQ(cal["sensor"]["within_bounds"], true);  // by construction: the bounds cover what it saw
  // The uplink delays measurements by 0..1 periods and actions by 1..2: time-varying bounds.
  EXPECT_GT(cal["bounds"]["sc"][1].get<int>(), cal["bounds"]["sc"][0].get<int>()) << cal["bounds"].dump();
  EXPECT_GT(cal["bounds"]["ca"][1].get<int>(), cal["bounds"]["ca"][0].get<int>()) << cal["bounds"].dump();
  const std::string expand = cal["expand"]["information"].get<std::string>();
  ASSERT_EQ(run("-q abstract '" + examples + "/robot16.toml' -o plant.sense").code, 0);
  const Result e =
      run("-q expand plant.sense " + expand + " --rule-option order=interleaved --initial-input 1,1 -o m.sense");
  ASSERT_EQ(e.code, 0) << expand << e.err;
  const Result s =
      run("synthesize m.sense --spec generalized_recurrence --target T1 --target T2 "
          "--initial-state 0,10 -o c.sense --json");
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(json::parse(s.out)["initial_winning"], true) << s.out;
  const json j = run_json("c.sense --initial 0,10 --channel '" + channels + "uplink.toml' --runs 3 --steps 400 -o run");
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["network"]["within_bounds"], true) << j["network"].dump(1);
  EXPECT_EQ(j["reconstruction_mismatches"], 0);
}

// Given the delays the network produced, sense-ns3's loop is simulate's loop: the same states,
// actions, applied inputs and beliefs, step by step (the last row aside: simulate's controller
// also decides at the final instant, sense-ns3's run is over by then).
TEST_F(Ns3, TheCoSimulationIsSimulatesRunUnderTheSameDelays) {
  make_controllers();
  for (const std::string controller : {"robot/controller.sense", "info-controller.sense --initial 0,10"}) {
    const json j = run_json(controller + " --channel '" + channels + "uplink.toml' --seed 3 -o co");
    ASSERT_FALSE(j["replay_trace"].is_null()) << controller;
    const Result sim = run("simulate " + controller + " --delays trace --trace co/delays.csv --seed 3 -o sim");
    ASSERT_EQ(sim.code, 0) << sim.err;
    auto rows = [](const std::string& csv) {
      std::vector<std::string> out;
      std::istringstream in(csv);
      for (std::string line; std::getline(in, line);) {
        // Without the two delay columns before the last one (seconds in the network, periods in
        // the trace); the NCS state column holds commas, so they are found from the right.
        const std::size_t last = line.rfind(','), actuator = line.rfind(',', last - 1),
                          sensor = line.rfind(',', actuator - 1);
        out.push_back(line.substr(0, sensor) + line.substr(last));
      }
      return out;
    };
    const std::vector<std::string> co = rows(read(dir / "co" / "trace.csv"));
    const std::vector<std::string> replay = rows(read(dir / "sim" / "trace.csv"));
    ASSERT_EQ(co.size(), replay.size()) << controller;
    ASSERT_GT(co.size(), 10u);
    for (std::size_t i = 0; i + 1 < co.size(); ++i) EXPECT_EQ(co[i], replay[i]) << controller << " row " << i;
  }
}

// The plant node runs the problem's ODE with its disturbance: the double integrator with a
// sound growth bound (examples/di-disturbed.toml, rule information) holds over the office LAN
// with the disturbance at the corners of its bound, and each run is reported.
TEST_F(Ns3, TheDisturbedPlantHoldsOverTheNetwork) {
  ASSERT_EQ(run("-q run '" + examples + "/di-disturbed.toml' -o dd").code, 0);
  const json j =
      run_json("dd/controller.sense --channel '" + channels + "office-lan.toml' --runs 10 --disturbance extreme -o o");
  EXPECT_EQ(j["violations"], 0);
  EXPECT_EQ(j["disturbance"]["mode"], "extreme");
  EXPECT_EQ(j["disturbance"]["bound"], json::parse("[0.02, 0.05]"));
  EXPECT_EQ(j["network"]["within_bounds"], true);
  ASSERT_EQ(j["network"]["per_run"].size(), 10u);
  for (const json& r : j["network"]["per_run"]) {
    EXPECT_TRUE(r["violation"].is_null()) << r.dump();
    EXPECT_EQ(r["within_bounds"], true) << r.dump();
  }
  // Beyond the bound the abstraction carries, the same runs may fail; they are still reported.
  const Result beyond = ns3("run dd/controller.sense --channel '" + channels +
                            "office-lan.toml' --runs 10 --disturbance extreme --disturbance-bound 0.3,0.6 -o b --json");
  ASSERT_TRUE(beyond.code == 0 || beyond.code == 1) << beyond.err;
  EXPECT_EQ(json::parse(beyond.out)["disturbance"]["bound"], json::parse("[0.3, 0.6]"));
}

TEST_F(Ns3, BadChannelsAndOptionsGetOneLine) {
  EXPECT_EQ(ns3("--help").code, 0);
  const Result v = ns3("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("sense-ns3 0.", 0), 0u) << v.out;
  for (const std::string command : {"run", "calibrate"}) {
    const Result h = ns3(command + " --help");
    EXPECT_EQ(h.code, 0) << command;
    EXPECT_NE(h.out.find("--channel"), std::string::npos) << command;
  }
  Result r = ns3("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << r.err;
  r = ns3("calibrate --channel csma -o c");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("give --problem P.toml or --tau T"), std::string::npos) << r.err;
  r = ns3("calibrate --channel token-ring --tau 1 -o c");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("expected csma, wifi or a channel file"), std::string::npos) << r.err;
  r = ns3("calibrate --channel csma --tau 1 --phase 1.5 -o c");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--phase 1.5"), std::string::npos) << r.err;
  const std::vector<std::pair<std::string, std::string>> files = {
      {"type = \"csma\"\ndata_rate = \"fast\"\n", "bad.toml:2: data_rate 'fast': expected a data rate"},
      {"type = \"csma\"\nspeed = 3\n", "bad.toml:2: unknown key 'speed' for a csma channel"},
      // ns-3 divides by a zero rate, or loops on one: refused before it starts.
      {"type = \"csma\"\ndata_rate = \"0.5bps\"\n", "bad.toml:2: data_rate '0.5bps': expected a data rate from 1kbps"},
      {"type = \"csma\"\n[cross_traffic]\nstations = 1\nrate = \"0bps\"\n",
       "bad.toml:4: cross_traffic.rate '0bps': expected a data rate from 1kbps"},
      {"type = \"csma\"\n[bottleneck]\ndata_rate = \"0Mbps\"\n", "bad.toml:3: bottleneck.data_rate '0Mbps'"},
      {"type = \"wifi\"\nstandard = \"802.11g\"\nmode = \"DsssRate5_5Mbps\"\n",
       "mode 'DsssRate5_5Mbps' is not a data mode of 802.11g"},
      {"type = \"csma\"\n[cross_traffic]\nstations = -1\n", "bad.toml:3: cross_traffic.stations: expected an integer"},
      {"type = \"csma\"\n[bottleneck]\nqueue = 0\n", "bad.toml:3: bottleneck.queue: expected an integer"},
      {"type = \"csma\"\ndata_rate = \n", "bad.toml:2:"},
      {"data_rate = \"1Mbps\"\n", "no channel type"},
  };
  for (const auto& [text, message] : files) {
    std::ofstream(dir / "bad.toml") << text;
    r = ns3("calibrate --channel bad.toml --tau 1 -o c");
    EXPECT_EQ(r.code, 1) << text;
    EXPECT_NE(r.err.find(message), std::string::npos) << text << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // A controller file that is not one.
  std::ofstream(dir / "junk.sense") << "not a controller";
  r = ns3("run junk.sense --channel csma -o x");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x"));
}

}  // namespace
