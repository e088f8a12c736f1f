// The declared bindings of the shipped flight-node charts agree with the real FlightNode: the same
// host functions, and the same signals with the same types (mission.* are the parameters each host
// configures, taken from the declaration and handed to the node, which must then load the chart).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/declared_bindings.hpp"
#include "kestrel/kernel/flight_node.hpp"
#include "kestrel/kernel/sim/point_mass.hpp"

namespace kestrel {
namespace {

const std::string kSrc = KESTREL_SOURCE_DIR;

hcsm::SignalType type_of(const hcsm::HostBindings::Signal& s) {
  if (std::holds_alternative<const double*>(s)) return hcsm::SignalType::Double;
  if (std::holds_alternative<const bool*>(s)) return hcsm::SignalType::Bool;
  return hcsm::SignalType::Int;
}

void expect_agreement(const std::string& chart) {
  auto decl = hcsm::load_bindings_decl(hcsm::bindings_file_for(chart));
  kernel::FlightNodeConfig fc;
  fc.chart = chart;
  const std::string prefix = "mission.";
  for (const auto& [name, sd] : decl.signals)
    if (name.rfind(prefix, 0) == 0) fc.parameters[name.substr(prefix.size())] = sd.initial.as_double();
  kernel::PointMassVehicle vehicle;  // the bindings do not depend on the vehicle
  kernel::FlightNode node(fc, vehicle, nullptr);  // loads the chart against the real bindings
  const auto& real = node.host_bindings();

  std::set<std::string> declared_fns, real_fns;
  for (const auto& [name, fd] : decl.functions) declared_fns.insert(name);
  for (const auto& [name, fn] : real.functions()) real_fns.insert(name);
  EXPECT_EQ(declared_fns, real_fns) << decl.source << ": functions differ from the FlightNode's";

  std::set<std::string> declared_sigs, real_sigs;
  for (const auto& [name, sd] : decl.signals) declared_sigs.insert(name);
  for (const auto& [name, sig] : real.signals()) {
    real_sigs.insert(name);
    auto it = decl.signals.find(name);
    if (it != decl.signals.end())
      EXPECT_EQ(static_cast<int>(it->second.type), static_cast<int>(type_of(sig))) << name << ": type differs";
  }
  EXPECT_EQ(declared_sigs, real_sigs) << decl.source << ": signals differ from the FlightNode's";
}

TEST(FlightNodeBindings, FlightModesChartDeclaresWhatTheNodeOffers) {
  expect_agreement(kSrc + "/kernel/charts/flight_modes.scxml");
}

TEST(FlightNodeBindings, MissionChartDeclaresWhatTheNodeOffers) {
  expect_agreement(kSrc + "/tasks/charts/push_button_mission.scxml");
}

}  // namespace
}  // namespace kestrel
