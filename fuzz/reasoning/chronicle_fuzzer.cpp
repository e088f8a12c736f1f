// Fuzzes the chronicle parser and, for inputs that load, runs the engine on a short event stream.
#include <cstdint>
#include <string>

#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/reasoning/chronicle_engine.hpp"
#include "kestrel/traffic/pipeline.hpp"

using namespace kestrel::reasoning;
using kestrel::traffic::traffic_vocabulary;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Vocabulary vocab = traffic_vocabulary();
  SymbolTable sym;
  ChronicleSet set;
  try {
    parse_chronicles(std::string(reinterpret_cast<const char*>(data), size), "fuzz.chron", vocab, sym, set);
    finalize_chronicles(set, vocab);
  } catch (const ChronicleError&) {
    return 0;
  }
  ChronicleEngine engine(set);
  std::vector<Event> out;
  const char* names[] = {"behind_end", "in_front_start", "behind_start", "in_crossing_start", "in_crossing_end",
                         "turned", "stopped_start", "over_limit_start", "over_limit_end", "near_crossing_start"};
  Symbol a = sym.intern("a"), b = sym.intern("b"), r = sym.intern("r");
  for (int i = 0; i < 64; ++i) {
    Event e;
    e.name = sym.intern(names[(i * 7 + static_cast<int>(size)) % 10]);
    e.arity = static_cast<std::uint8_t>(vocab.find(sym.text(e.name))->second);
    Symbol args[] = {i % 2 ? a : b, i % 3 ? b : a, r};
    for (int k = 0; k < e.arity; ++k) e.args[static_cast<std::size_t>(k)] = args[k % 3];
    e.t_start = e.t_end = i * 0.5;
    engine.push(e, out);
  }
  engine.finish(out);
  return 0;
}
