// OnlineTraffic (traffic_online.hpp): the hold buffer in front of GisMatchFeed -> TrafficPipeline.
#include "traffic_online.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <tuple>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "fleet_reporter.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/gis/map_matching.hpp"
#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/traffic/event_json.hpp"
#include "kestrel/traffic/event_place.hpp"
#include "kestrel/traffic/gis_feed.hpp"
#include "kestrel/traffic/pipeline.hpp"
#include "kestrel/traffic/run.hpp"

namespace kestrel::cli {

namespace {

// The hold buffer's order: time, then the track id as a CSV of the tracker sorts it (numbers by value:
// shorter first, then by text), so that the positions go on as `kestrel traffic --tracks` reads them.
using Key = std::tuple<double, std::size_t, std::string>;
Key key_of(const fleet::TrackFix& f) { return {f.t_s, f.track_id.size(), f.track_id}; }

gis::MatcherConfig matcher_of(const OnlineTrafficOptions& o) {
  gis::MatcherConfig mc;
  if (o.matcher_lag_s >= 0) {  // as the traffic-watch mission runs it (tasks::TrafficMissionConfig)
    mc.lag_s = o.matcher_lag_s;
    mc.lag = 2;
    mc.aggregate_s = 0;
  }
  return mc;
}

}  // namespace

TrafficEventOut::TrafficEventOut(std::optional<std::string> events, std::optional<std::string> geojson, FleetReporter* bus,
                                 bool flush_each)
    : events_(std::move(events)), geojson_(std::move(geojson)), bus_(bus), flush_each_(flush_each) {
  std::error_code ec;
  if (events_) std::filesystem::remove(*events_, ec), std::filesystem::remove(*events_ + ".partial", ec);
  if (geojson_) std::filesystem::remove(*geojson_, ec);
}

TrafficEventOut::~TrafficEventOut() = default;

void TrafficEventOut::open() {
  if (!events_ || log_) return;
  try {
    log_ = std::make_unique<core::LineLog>(*events_ + ".partial");
  } catch (const std::runtime_error&) {
    throw InputError(*events_ + ": cannot open for writing");
  }
}

void TrafficEventOut::event(const std::string& json) {
  if (geojson_) for_geojson_.push_back(json);
  if (bus_) bus_->event(event_time_s(json), json);
  if (log_) {
    log_->line(json);
  } else {
    std::fwrite(json.data(), 1, json.size(), stdout);
    std::fputc('\n', stdout);
    if (flush_each_) std::fflush(stdout);
  }
}

void TrafficEventOut::finish() {
  if (log_) {
    log_.reset();
    std::filesystem::rename(*events_ + ".partial", *events_);
  } else if (std::fflush(stdout) != 0) {
    throw std::runtime_error("writing the events failed");
  }
  if (geojson_) core::write_file_atomic(*geojson_, traffic::events_geojson(for_geojson_));
}

struct OnlineTraffic::Impl {
  Impl(const gis::RoadNetwork& n, const OnlineTrafficOptions& o) : net(n), opt(o), ctx(traffic::make_road_context(n, sym)) {
    const traffic::Vocabulary vocab = traffic::traffic_vocabulary();
    if (o.chronicle_files.empty())
      reasoning::parse_chronicles(traffic::standard_traffic_chronicles(), "traffic.chron (built in)", vocab, sym, set);
    for (const auto& f : o.chronicle_files) reasoning::load_chronicle_file(f, vocab, sym, set);
    reasoning::finalize_chronicles(set, vocab);
    const gis::MatcherConfig mc = matcher_of(o);
    traffic::TrafficConfig tc;
    // Offline the bound is fitted to the file's slowest track; online to the rate the caller gives. It
    // matters beyond lateness: an event comes out when the pipeline's watermark passes it, and where a car
    // was at its end is looked up among the car's recent positions at that moment.
    tc.reorder.max_delay_s =
        o.matcher_lag_s >= 0 ? 0.3 : std::max(tc.reorder.max_delay_s, traffic::gis_feed_delay_s(mc, o.fix_interval_s));
    pipe = std::make_unique<traffic::TrafficPipeline>(ctx, sym, set, tc);
    feed = std::make_unique<traffic::GisMatchFeed>(net, sym, mc);
    writer = std::make_unique<traffic::EventWriter>(
        set, sym, [this](traffic::Symbol c) -> const std::vector<traffic::Symbol>& { return pipe->tracks_of(c); });
    writer->set_where(traffic::event_place(net, sym, *pipe));  // as traffic::run places them
  }

  void pass_on(const fleet::TrackFix& f) {
    positions.clear();
    feed->push(f.t_s, sym.intern(f.track_id), f.lat_deg, f.lon_deg, positions);
    for (const auto& p : positions) pipe->push(p, events);
    last_t = f.t_s;
    last_of[f.track_id] = f.t_s;
    // A track's last time older than the last one passed on can no longer tell a repeat from a late
    // position (both are left out): forget it, so that many short tracks do not grow the table.
    if (++st.positions % 4096 == 0)
      for (auto it = last_of.begin(); it != last_of.end();) it = it->second < last_t ? last_of.erase(it) : std::next(it);
    drain();
  }

  void drain() {
    for (const auto& e : events) {
      if (!writer->reportable(e)) continue;
      ++per_name[sym.text(e.name)];
      if (on_event) on_event(writer->to_json(e, opt.explain));
    }
    events.clear();
  }

  void release(double upto) {
    while (!held.empty() && std::get<0>(held.begin()->first) <= upto) {
      const fleet::TrackFix f = std::move(held.begin()->second);
      held.erase(held.begin());
      pass_on(f);
    }
  }

  const gis::RoadNetwork& net;
  OnlineTrafficOptions opt;
  traffic::SymbolTable sym;
  traffic::RoadContext ctx;
  traffic::ChronicleSet set;
  std::unique_ptr<traffic::TrafficPipeline> pipe;
  std::unique_ptr<traffic::GisMatchFeed> feed;
  std::unique_ptr<traffic::EventWriter> writer;
  std::function<void(const std::string&)> on_event;
  std::function<void(const fleet::TrackFix&)> on_late;
  std::map<Key, fleet::TrackFix> held;
  std::unordered_map<std::string, double> last_of;  // each track's last time passed on
  std::vector<traffic::RoadPosition> positions;
  std::vector<traffic::Event> events;
  std::map<std::string, std::uint64_t> per_name;
  double last_t = -1e300, newest_t = -1e300;
  OnlineTrafficStats st;
  bool finished = false;
};

OnlineTraffic::OnlineTraffic(const gis::RoadNetwork& net, const OnlineTrafficOptions& options,
                             std::function<void(const std::string&)> event, std::function<void(const fleet::TrackFix&)> late)
    : impl_(std::make_unique<Impl>(net, options)) {
  impl_->on_event = std::move(event);
  impl_->on_late = std::move(late);
}

OnlineTraffic::~OnlineTraffic() = default;

void OnlineTraffic::push(const fleet::TrackFix& f) {
  Impl& d = *impl_;
  if (d.finished) return;
  if (const auto it = d.last_of.find(f.track_id); (it != d.last_of.end() && it->second == f.t_s) || d.held.count(key_of(f))) {
    ++d.st.repeats;
    return;
  }
  if (f.t_s < d.last_t) {
    ++d.st.late;
    if (d.on_late) d.on_late(f);
    return;
  }
  d.held.emplace(key_of(f), f);
  d.newest_t = std::max(d.newest_t, f.t_s);
  d.release(d.newest_t - d.opt.hold_s);
}

void OnlineTraffic::finish() {
  Impl& d = *impl_;
  if (d.finished) return;
  d.finished = true;
  d.release(1e300);
  d.positions.clear();
  d.feed->flush(d.positions);
  for (const auto& p : d.positions) d.pipe->push(p, d.events);
  d.pipe->finish(d.events);
  d.drain();
}

OnlineTrafficStats OnlineTraffic::stats() const {
  OnlineTrafficStats s = impl_->st;
  s.held = impl_->held.size();
  return s;
}

std::string OnlineTraffic::summary_json() const {
  traffic::TrafficRunReport r;
  r.rows = impl_->st.positions;
  r.stats = impl_->pipe->stats();
  r.engine = impl_->pipe->engine_stats();
  r.events = impl_->per_name;
  auto j = nlohmann::ordered_json::parse(r.summary_json());
  j["bus_late"] = impl_->st.late;
  j["repeats"] = impl_->st.repeats;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace kestrel::cli
