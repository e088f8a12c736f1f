// Command-id translation between clients and the flight node (see command_ids.hpp).
#include "kestrel/kernel/server/command_ids.hpp"

#include <algorithm>

#include <nlohmann/json.hpp>

namespace kestrel::kernel::server {

int64_t CommandIds::issue(ClientId client, int64_t id) {
  const int64_t n = next_++;
  live_[n] = {client, id};
  return n;
}

std::string CommandIds::translate(const std::string& line, ClientId to) {
  auto j = nlohmann::json::parse(line, nullptr, false);
  if (!j.is_object() || !j.contains("id") || !j["id"].is_number_integer()) return line;
  auto it = live_.find(j["id"].get<int64_t>());
  if (it == live_.end()) return line;
  const std::string status = j.value("status", "");
  std::string error = j.value("error", "");
  static const std::string kSuperseded = "superseded by command ";
  if (error.rfind(kSuperseded, 0) == 0) {
    try {
      auto by = live_.find(std::stoll(error.substr(kSuperseded.size())));
      if (by != live_.end())
        error = kSuperseded + std::to_string(by->second.id) +
                (by->second.client == to ? " (yours)" : " of client " + std::to_string(by->second.client));
    } catch (const std::exception&) {
    }
  }
  std::string out = reply_status(it->second.id, status, error);
  if (status != "accepted") live_.erase(it);
  return out;
}

bool CommandIds::issued(const std::string& line) const {
  auto j = nlohmann::json::parse(line, nullptr, false);
  return j.is_object() && j.contains("id") && j["id"].is_number_integer() && live_.count(j["id"].get<int64_t>());
}

std::vector<std::pair<ClientId, std::string>> CommandIds::fail_all(std::string_view reason) {
  std::vector<std::pair<int64_t, Origin>> all(live_.begin(), live_.end());
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<ClientId, std::string>> out;
  out.reserve(all.size());
  for (const auto& [n, o] : all) out.emplace_back(o.client, reply_status(o.id, "failed", reason));
  live_.clear();
  return out;
}

}  // namespace kestrel::kernel::server
