// The primitive events of the traffic pipeline (pipeline.hpp): names, argument names, which arguments
// are cars — the vocabulary chronicles over traffic are written in.
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::traffic {

const std::vector<PrimitiveSpec>& traffic_primitives() {
  static const std::vector<PrimitiveSpec> specs = [] {
    std::vector<PrimitiveSpec> s;
    auto add = [&](std::string name, std::vector<std::string> args) {
      std::vector<bool> car;
      for (auto& a : args) car.push_back(a == "car" || a == "other");
      s.push_back({std::move(name), std::move(args), std::move(car)});
    };
    add("anchored", {"car", "track"});
    add("unlinked", {"car", "track"});
    for (auto se : {"_start", "_end"}) {
      std::string e = se;
      add("on_road" + e, {"car", "road", "direction"});
      add("lane" + e, {"car", "road", "lane"});
      add("opposite_lane" + e, {"car", "road"});
      add("in_crossing" + e, {"car", "crossing"});
      add("near_crossing" + e, {"car", "crossing"});
      add("behind" + e, {"car", "other", "road"});
      add("beside" + e, {"car", "other", "road"});
      add("in_front" + e, {"car", "other", "road"});
      add("oncoming_near" + e, {"car", "other", "road"});
      add("stopped" + e, {"car"});
      add("over_limit" + e, {"car", "road"});
    }
    add("turned", {"car", "crossing", "direction"});
    return s;
  }();
  return specs;
}

Vocabulary traffic_vocabulary() {
  Vocabulary v;
  for (const auto& s : traffic_primitives()) v[s.name] = static_cast<int>(s.args.size());
  return v;
}

}  // namespace kestrel::traffic
