// Benchmark charts, generated so that every engine reads the same document: (a) a flat ring of 50
// states, (b) 50 leaves nested three levels deep where each event crosses compound boundaries,
// (c) a parallel state of 4 regions each a ring of 10, (d) uSCXML's LCCA and Transitions benchmark
// shapes (test/benchmarks/createBenchmarks.pl) made event-driven: the published documents loop on
// eventless transitions, which an event-driven peer (Qt SCXML) cannot run to completion, so here each
// of their transitions waits for event "e" instead.
#pragma once

#include <string>

namespace kestrel::hcsm::bench {

inline std::string header(const std::string& datamodel, const std::string& initial) {
  return "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"" + datamodel +
         "\" initial=\"" + initial + "\">\n";
}

inline std::string ring_chart(const std::string& dm, int n = 50) {
  std::string s = header(dm, "s0");
  for (int i = 0; i < n; ++i)
    s += "<state id=\"s" + std::to_string(i) + "\"><transition event=\"e\" target=\"s" + std::to_string((i + 1) % n) +
         "\"/></state>\n";
  return s + "</scxml>\n";
}

/// 5 groups x 2 subgroups x 5 leaves; leaf k lives in group k%5, so every step leaves and enters
/// three levels of compound states.
inline std::string nested_chart(const std::string& dm) {
  auto leaf = [](int k) { return "l" + std::to_string(k); };
  std::string s = header(dm, "l0");
  for (int g = 0; g < 5; ++g) {
    s += "<state id=\"g" + std::to_string(g) + "\">\n";
    for (int sub = 0; sub < 2; ++sub) {
      s += " <state id=\"g" + std::to_string(g) + "_" + std::to_string(sub) + "\">\n";
      for (int j = 0; j < 5; ++j) {
        int k = g + 5 * (sub + 2 * j);
        s += "  <state id=\"" + leaf(k) + "\"><transition event=\"e\" target=\"" + leaf((k + 1) % 50) + "\"/></state>\n";
      }
      s += " </state>\n";
    }
    s += "</state>\n";
  }
  return s + "</scxml>\n";
}

inline std::string parallel_chart(const std::string& dm, int regions = 4, int ring = 10) {
  std::string s = header(dm, "p") + "<parallel id=\"p\">\n";
  for (int r = 0; r < regions; ++r) {
    std::string rid = "r" + std::to_string(r);
    s += " <state id=\"" + rid + "\" initial=\"" + rid + "_0\">\n";
    for (int i = 0; i < ring; ++i)
      s += "  <state id=\"" + rid + "_" + std::to_string(i) + "\"><transition event=\"e\" target=\"" + rid + "_" +
           std::to_string((i + 1) % ring) + "\"/></state>\n";
    s += " </state>\n";
  }
  return s + "</parallel>\n</scxml>\n";
}

/// uSCXML LCCA.N: a parallel `mark` of N regions, each a chain of 4 nested states whose innermost
/// state leaves the parallel; `out` goes back to `mark`.
inline std::string lcca_chart(const std::string& dm, int n) {
  std::string s = header(dm, "mark") + "<parallel id=\"mark\">";
  int id = 1;
  for (int r = 0; r < n; ++r) {
    for (int d = 0; d < 4; ++d) s += "<state id=\"id" + std::to_string(id++) + "\">";
    s += "<transition event=\"e\" target=\"out\"/>";
    for (int d = 0; d < 4; ++d) s += "</state>";
  }
  return s + "</parallel><state id=\"out\"><transition event=\"e\" target=\"mark\"/></state></scxml>\n";
}

/// uSCXML Transitions.N: a parallel `mark` of N regions with N transitions each, all to `mark`
/// (N*N enabled candidates, conflict resolution keeps the first).
inline std::string transitions_chart(const std::string& dm, int n) {
  std::string s = header(dm, "mark") + "<parallel id=\"mark\">";
  for (int r = 0; r < n; ++r) {
    s += "<state id=\"id" + std::to_string(r + 1) + "\">";
    for (int t = 0; t < n; ++t) s += "<transition event=\"e\" target=\"mark\"/>";
    s += "</state>";
  }
  return s + "</parallel></scxml>\n";
}

}  // namespace kestrel::hcsm::bench
