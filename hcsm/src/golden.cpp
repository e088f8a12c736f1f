// Golden trace runner and its readable diff.
#include "kestrel/hcsm/golden.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/declared_bindings.hpp"
#include "kestrel/hcsm/script.hpp"

namespace kestrel::hcsm {
namespace fs = std::filesystem;

std::string golden_trace(const fs::path& chart, const fs::path& events) {
  DeclaredChart c = load_declared_chart(chart);
  EventScript script;
  if (fs::exists(events)) script = load_event_script(events);
  std::ostringstream out;
  JsonlTraceSink sink(out);
  RunOptions o;
  o.trace = &sink;
  o.host = c.host.get();
  RunResult r = run_script(c.chart, script, o);
  nlohmann::ordered_json end;
  end["final"] = r.finished;
  end["done_state"] = r.done_state ? nlohmann::ordered_json(*r.done_state) : nlohmann::ordered_json(nullptr);
  if (r.t.count() % 1000 == 0) end["t_ms"] = r.t.count() / 1000;
  else end["t_ms"] = static_cast<double>(r.t.count()) / 1000.0;
  out << end.dump() << '\n';
  return out.str();
}

namespace {

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string l;
  while (std::getline(in, l))
    if (!l.empty()) out.push_back(l);
  return out;
}

std::string key_diff(const std::string& a, const std::string& b) {
  try {
    auto ja = nlohmann::ordered_json::parse(a), jb = nlohmann::ordered_json::parse(b);
    std::string out;
    for (auto it = ja.begin(); it != ja.end(); ++it) {
      if (!jb.contains(it.key())) out += "    - " + it.key() + ": " + it.value().dump() + " (missing now)\n";
      else if (jb[it.key()] != it.value())
        out += "    ~ " + it.key() + ": expected " + it.value().dump() + ", got " + jb[it.key()].dump() + "\n";
    }
    for (auto it = jb.begin(); it != jb.end(); ++it)
      if (!ja.contains(it.key())) out += "    + " + it.key() + ": " + it.value().dump() + " (new)\n";
    return out;
  } catch (const std::exception&) {
    return {};
  }
}

}  // namespace

std::vector<GoldenCase> run_golden_dir(const fs::path& dir, bool update, const std::vector<fs::path>& chart_dirs) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a folder");
  for (const auto& d : chart_dirs)
    if (!fs::is_directory(d)) throw std::runtime_error(d.string() + ": not a folder");
  std::vector<fs::path> charts;
  const std::string suffix = ".events.json";
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".scxml") charts.push_back(e.path());
    std::string f = e.path().filename().string();
    if (chart_dirs.empty() || f.size() <= suffix.size() || f.compare(f.size() - suffix.size(), suffix.size(), suffix))
      continue;
    std::string stem = f.substr(0, f.size() - suffix.size());
    if (fs::exists(dir / (stem + ".scxml"))) continue;
    fs::path found;
    for (const auto& d : chart_dirs)
      if (found.empty() && fs::exists(d / (stem + ".scxml"))) found = d / (stem + ".scxml");
    if (found.empty())
      throw std::runtime_error(e.path().string() + ": no chart " + stem + ".scxml in the chart folders given");
    charts.push_back(found);
  }
  std::sort(charts.begin(), charts.end(), [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  std::vector<GoldenCase> out;
  for (const auto& chart : charts) {
    GoldenCase c;
    c.name = chart.stem().string();
    fs::path events = dir / (c.name + ".events.json"), golden = dir / (c.name + ".trace.jsonl");  // in `dir`
    std::string actual;
    try {
      actual = golden_trace(chart, events);
    } catch (const LoadError& e) {
      c.invalid = true;
      c.report = e.what();
      out.push_back(c);
      continue;
    }
    if (update) {
      core::write_file_atomic(golden, actual);
      c.updated = c.passed = true;
      out.push_back(c);
      continue;
    }
    std::ifstream in(golden, std::ios::binary);
    if (!in) {
      c.report = golden.string() + ": no golden trace (run with --update to create it)";
      out.push_back(c);
      continue;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    auto want = lines(ss.str()), got = lines(actual);
    size_t n = std::max(want.size(), got.size());
    c.passed = true;
    for (size_t i = 0; i < n; ++i) {
      std::string w = i < want.size() ? want[i] : "(end of trace)", g = i < got.size() ? got[i] : "(end of trace)";
      if (w == g) continue;
      c.passed = false;
      c.report = c.name + ": step " + std::to_string(i) + " differs (line " + std::to_string(i + 1) + " of " +
                 golden.filename().string() + ")\n  expected: " + w + "\n  actual:   " + g + "\n" + key_diff(w, g);
      break;
    }
    out.push_back(c);
  }
  return out;
}

}  // namespace kestrel::hcsm
