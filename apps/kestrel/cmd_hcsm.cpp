// kestrel hcsm run|check|dot|test|bench — the statechart interpreter's command line (contract in
// docs/HCSM.md). Exit status: 0 done, 1 a test or lint (--strict) failed, 2 invalid chart, script or usage.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/declared_bindings.hpp"
#include "kestrel/hcsm/dot.hpp"
#include "kestrel/hcsm/golden.hpp"
#include "kestrel/hcsm/http.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/script.hpp"

namespace kestrel::cli {
namespace {

using json = nlohmann::ordered_json;
namespace hcsm = kestrel::hcsm;

constexpr const char* kUsage =
    "usage: kestrel hcsm <verb> ...\n"
    "  run CHART [--events SCRIPT.json] [--max-time SECONDS] [--trace FILE] [--http]\n"
    "      run in virtual time; one JSON line per macrostep, then {\"final\":..,\"done_state\":..,\"t_ms\":..}\n"
    "      --http: a BasicHTTP Event I/O Processor on 127.0.0.1 (ephemeral port) for the run\n"
    "  check CHART [--strict]       validate and lint (unreachable states, transitions that never fire,\n"
    "                               <invoke> recursion: an error, exit 1)\n"
    "  dot CHART [--trace FILE [--step N]]   Graphviz DOT on stdout; with a trace (e.g. a mission's\n"
    "                               trace.jsonl) the states visited and transitions taken, or step N's configuration\n"
    "  test DIR [--charts DIR]... [--update]   golden trace tests: X.scxml (in DIR or a --charts folder)\n"
    "                               + X.events.json vs X.trace.jsonl\n"
    "  bench CHART --events SCRIPT.json [--repeat N]   events per second through one interpreter\n"
    "options of run, check, dot and bench:\n"
    "  --bindings FILE   the chart's declared host functions, signals and events (default: X.bindings.json\n"
    "                    beside X.scxml, when there is one); in a run, host calls are recorded in the trace\n"
    "  --allow-root DIR  a folder the chart's src attributes may read besides its own (repeatable)\n";

/// The options every chart-loading verb takes.
const std::vector<std::string> kChartOptions = {"bindings", "allow-root"};

std::vector<std::string> with_chart_options(std::vector<std::string> v) {
  v.insert(v.end(), kChartOptions.begin(), kChartOptions.end());
  return v;
}

/// The chart with its declared bindings (--bindings, or X.bindings.json beside it) and the folders
/// its src attributes may read (its own and --allow-root).
hcsm::DeclaredChart load(const std::string& path, const Args& a) {
  hcsm::LoadOptions lo;
  for (const auto& r : a.all("allow-root")) lo.allowed_roots.emplace_back(r);
  return hcsm::load_declared_chart(path, a.get_or("bindings", ""), lo);
}

hcsm::EventScript load_script(const std::optional<std::string>& path) {
  if (!path) return {};
  return hcsm::load_event_script(*path);
}

const std::string& one_positional(const Args& a, const char* what) {
  if (a.positionals().size() != 1) throw UsageError(std::string("expected one ") + what + "\n" + kUsage);
  return a.positionals()[0];
}

double ms(hcsm::Time t) { return static_cast<double>(t.count()) / 1000.0; }

json t_ms(hcsm::Time t) {
  if (t.count() % 1000 == 0) return json(t.count() / 1000);
  return json(ms(t));
}

int run(const Words& w) {
  Args a(w, with_chart_options({"events", "max-time", "trace"}), {"http"});
  if (a.help()) return std::printf("%s", kUsage), kExitOk;
  const std::string path = one_positional(a, "CHART");
  auto declared = load(path, a);
  std::optional<hcsm::HttpEventProcessor> http;
  if (a.flag("http")) {
    try {
      http.emplace();
    } catch (const std::exception& e) {
      throw InputError(e.what());
    }
  }
  auto script = load_script(a.get("events"));
  double max_s = a.number("max-time", 60.0);
  if (max_s < 0) throw UsageError("--max-time must be >= 0");
  std::ofstream trace_file;
  std::optional<hcsm::JsonlTraceSink> sink;
  if (auto t = a.get("trace")) {
    trace_file.open(*t, std::ios::binary);
    if (!trace_file) throw InputError(*t + ": cannot write the trace file");
    sink.emplace(trace_file);
  }
  hcsm::RunOptions o;
  o.max_time = hcsm::Time{static_cast<int64_t>(max_s * 1e6)};
  o.trace = sink ? &*sink : nullptr;
  o.http = http ? &*http : nullptr;
  o.host = declared.host.get();
  hcsm::RunResult r = hcsm::run_script(declared.chart, script, o, [](const hcsm::RunStep& s) {
    json j;
    j["step"] = s.step;
    j["t_ms"] = t_ms(s.t);
    j["event"] = s.event ? json(*s.event) : json(nullptr);
    if (s.scripted) j["scripted"] = true;
    j["configuration"] = s.configuration;
    std::cout << j.dump() << '\n';
  });
  json end;
  end["final"] = r.finished;
  end["done_state"] = r.done_state ? json(*r.done_state) : json(nullptr);
  end["t_ms"] = t_ms(r.t);
  if (!r.halted.empty()) end["halted"] = r.halted;
  std::cout << end.dump() << std::endl;
  if (!r.halted.empty()) {
    std::cerr << "kestrel hcsm run: " << path << ": halted: " << r.halted << '\n';
    return kExitJobFailed;
  }
  return kExitOk;
}

int check(const Words& w) {
  Args a(w, with_chart_options({}), {"strict"});
  if (a.help()) return std::printf("%s", kUsage), kExitOk;
  const std::string& path = one_positional(a, "CHART");
  auto declared = load(path, a);
  const auto& chart = declared.chart;
  auto warnings = chart->lint();
  size_t errors = 0;
  for (const auto& x : warnings) {
    errors += x.error ? 1 : 0;
    std::printf("%s:%d:%d: %s: %s\n", path.c_str(), x.line, x.col, x.error ? "error" : "warning", x.message.c_str());
  }
  std::string host;
  if (declared.host) {
    const auto& d = declared.host->decl();
    host = ", bindings " + d.source + ": " + std::to_string(d.functions.size()) + " functions, " +
           std::to_string(d.signals.size()) + " signals";
  }
  size_t n = warnings.size() - errors;
  std::printf("%s: %s (%zu states, datamodel %s%s, %zu warning%s, %zu error%s)\n", path.c_str(),
              errors ? "invalid" : "ok", chart->state_ids().size(), chart->datamodel().c_str(), host.c_str(), n,
              n == 1 ? "" : "s", errors, errors == 1 ? "" : "s");
  if (errors) return kExitJobFailed;
  return a.flag("strict") && !warnings.empty() ? kExitJobFailed : kExitOk;
}

/// The top session's records of a JSONL trace (child sessions' and the runner's end line skipped).
std::vector<json> read_trace(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file + ": cannot read the trace");
  std::vector<json> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw InputError(file + ":" + std::to_string(n) + ": not a JSON trace record");
    if (j.contains("session") || !j.contains("configuration")) continue;
    out.push_back(std::move(j));
  }
  return out;
}

std::vector<std::string> strings(const json& j, const char* key) {
  std::vector<std::string> out;
  if (j.contains(key) && j[key].is_array())
    for (const auto& x : j[key])
      if (x.is_string()) out.push_back(x.get<std::string>());
  return out;
}

int dot(const Words& w) {
  Args a(w, with_chart_options({"trace", "step"}), {});
  if (a.help()) return std::printf("%s", kUsage), kExitOk;
  auto declared = load(one_positional(a, "CHART"), a);
  hcsm::DotRun run;
  if (auto t = a.get("trace")) {
    auto records = read_trace(*t);
    if (a.get("step")) {
      auto step = static_cast<size_t>(a.number("step", 0));
      if (step >= records.size()) throw InputError(*t + ": no step " + std::to_string(step));
      run.active = strings(records[step], "configuration");
    } else {
      std::map<std::string, int> taken;
      for (const auto& r : records) {
        for (auto& s : strings(r, "entered"))
          if (std::find(run.visited.begin(), run.visited.end(), s) == run.visited.end()) run.visited.push_back(s);
        if (r.contains("transitions") && r["transitions"].is_array())
          for (const auto& tr : r["transitions"])
            if (tr.is_object() && tr.contains("source"))
              ++taken[hcsm::dot_transition_key(tr["source"].get<std::string>(), strings(tr, "targets"),
                                               tr.value("event", std::string()))];
      }
      run.taken.assign(taken.begin(), taken.end());
      if (!records.empty()) run.active = strings(records.back(), "configuration");
    }
  } else if (a.get("step")) {
    throw UsageError("--step needs --trace");
  }
  std::cout << hcsm::to_dot(*declared.chart, run);
  return kExitOk;
}

int test(const Words& w) {
  Args a(w, {"charts"}, {"update"});
  if (a.help()) return std::printf("%s", kUsage), kExitOk;
  std::vector<hcsm::GoldenCase> cases;
  std::vector<std::filesystem::path> chart_dirs;
  for (const auto& d : a.all("charts")) chart_dirs.emplace_back(d);
  try {
    cases = hcsm::run_golden_dir(one_positional(a, "DIR"), a.flag("update"), chart_dirs);
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
  int failed = 0, invalid = 0;
  for (const auto& c : cases) {
    if (c.invalid) {
      ++invalid;
      std::printf("INVALID %s\n  %s\n", c.name.c_str(), c.report.c_str());
    } else if (c.updated) {
      std::printf("UPDATED %s\n", c.name.c_str());
    } else if (c.passed) {
      std::printf("ok      %s\n", c.name.c_str());
    } else {
      ++failed;
      std::printf("FAILED  %s\n%s", c.name.c_str(), c.report.c_str());
    }
  }
  std::printf("%zu charts, %zu passed, %d failed, %d invalid\n", cases.size(), cases.size() - failed - invalid,
              failed, invalid);
  if (invalid) return kExitBadInput;
  return failed ? kExitJobFailed : kExitOk;
}

int bench(const Words& w) {
  Args a(w, with_chart_options({"events", "repeat"}), {});
  if (a.help()) return std::printf("%s", kUsage), kExitOk;
  auto declared = load(one_positional(a, "CHART"), a);
  const auto& chart = declared.chart;
  if (!a.get("events")) throw UsageError("bench needs --events SCRIPT.json");
  auto script = load_script(a.get("events"));
  double repeat_d = a.number("repeat", 1000);
  if (repeat_d < 1) throw UsageError("--repeat must be >= 1");
  auto repeat = static_cast<long>(repeat_d);
  hcsm::Interpreter it(chart);
  hcsm::Time now{0};
  it.start(now);
  long events = 0;
  auto t0 = std::chrono::steady_clock::now();  // the front end measures wall time; the chart sees virtual time
  for (long r = 0; r < repeat; ++r) {
    for (const auto& e : script.events) {
      now += e.after;
      if (e.after.count()) it.step(now);
      it.enqueue(e.event);
      it.step(now);
      ++events;
    }
  }
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json j;
  j["events"] = events;
  j["seconds"] = s;
  j["events_per_s"] = s > 0 ? static_cast<double>(events) / s : 0.0;
  std::cout << j.dump() << std::endl;
  return kExitOk;
}

}  // namespace

int cmd_hcsm(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    std::fprintf(words.empty() ? stderr : stdout, "%s", kUsage);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  Words rest(words.begin() + 1, words.end());
  const std::string& verb = words[0];
  if (verb == "run") return run(rest);
  if (verb == "check") return check(rest);
  if (verb == "dot") return dot(rest);
  if (verb == "test") return test(rest);
  if (verb == "bench") return bench(rest);
  throw UsageError("unknown verb '" + verb + "'\n" + kUsage);
}

}  // namespace kestrel::cli
