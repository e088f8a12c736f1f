// Argument reader, progress line and the location of Kestrel's shared files for the kestrel CLI.
#include "cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <random>
#include <system_error>

#ifndef KESTREL_SOURCE_DIR
#define KESTREL_SOURCE_DIR "."
#endif
#ifndef KESTREL_VERSION
#define KESTREL_VERSION "unknown"
#endif

namespace kestrel::cli {

namespace {

struct ShareDir {
  std::filesystem::path dir;
  bool installed = false;
};

const ShareDir& find_share_dir() {
  static const ShareDir found = [] {
    ShareDir d;
    std::error_code ec;
    auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      auto share = exe.parent_path().parent_path() / "share" / "kestrel";
      if (std::filesystem::is_directory(share / "charts", ec)) {
        d.dir = share;
        d.installed = true;
        return d;
      }
    }
    d.dir = KESTREL_SOURCE_DIR;
    return d;
  }();
  return found;
}

}  // namespace

std::filesystem::path share_dir() { return find_share_dir().dir; }
bool installed() { return find_share_dir().installed; }

std::filesystem::path chart_path(std::string_view name) {
  const auto& d = find_share_dir();
  if (d.installed) return d.dir / "charts" / name;
  for (const char* sub : {"kernel/charts", "tasks/charts"})
    if (std::filesystem::exists(d.dir / sub / name)) return d.dir / sub / name;
  return d.dir / "kernel/charts" / name;
}

std::filesystem::path model_dir() {
  const auto& d = find_share_dir();
  return d.installed ? d.dir / "models" : d.dir / "vision/models";
}

const char* version() { return KESTREL_VERSION; }

std::string random_token() {
  std::random_device rd;
  char buf[33];
  for (int i = 0; i < 32; i += 8) std::snprintf(buf + i, 9, "%08x", rd());
  return buf;
}

Args::Args(const std::vector<std::string>& argv, std::vector<std::string> value_options,
           std::vector<std::string> flag_options) {
  flag_options.push_back("help");
  auto has = [](const std::vector<std::string>& v, std::string_view n) {
    return std::find(v.begin(), v.end(), n) != v.end();
  };
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "-h") {
      values_["help"].push_back("");
      continue;
    }
    if (a.size() > 2 && a.rfind("--", 0) == 0) {
      std::string name = a.substr(2);
      std::optional<std::string> inline_value;
      if (auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      if (has(flag_options, name)) {
        if (inline_value) throw UsageError("option --" + name + " takes no value");
        values_[name].push_back("");
      } else if (has(value_options, name)) {
        if (inline_value) {
          values_[name].push_back(*inline_value);
        } else {
          if (i + 1 >= argv.size()) throw UsageError("option --" + name + " needs a value");
          values_[name].push_back(argv[++i]);
        }
      } else {
        throw UsageError("unknown option --" + name);
      }
    } else {
      positionals_.push_back(a);
    }
  }
}

bool Args::flag(std::string_view name) const { return values_.find(name) != values_.end(); }

std::optional<std::string> Args::get(std::string_view name) const {
  auto it = values_.find(name);
  if (it == values_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::string Args::get_or(std::string_view name, std::string fallback) const {
  auto v = get(name);
  return v ? *v : std::move(fallback);
}

std::vector<std::string> Args::all(std::string_view name) const {
  auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

double Args::number(std::string_view name, double fallback) const {
  auto v = get(name);
  if (!v) return fallback;
  double d = 0;
  auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), d);
  if (ec != std::errc() || p != v->data() + v->size() || !std::isfinite(d))
    throw UsageError("option --" + std::string(name) + " expects a number, got '" + *v + "'");
  return d;
}

Progress::Progress(std::string label) : label_(std::move(label)), enabled_(isatty(STDOUT_FILENO) != 0) {}
Progress::~Progress() { finish(); }

void Progress::update(double fraction, std::string_view status) {
  if (!enabled_ || finished_) return;
  fraction = std::clamp(fraction, 0.0, 1.0);
  int permille = static_cast<int>(fraction * 1000);
  if (permille == last_permille_) return;
  last_permille_ = permille;
  constexpr int kWidth = 30;
  int filled = static_cast<int>(fraction * kWidth);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r%s [%s] %5.1f%% %.*s\033[K", label_.c_str(), bar.c_str(), fraction * 100,
               static_cast<int>(status.size()), status.data());
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
}

}  // namespace kestrel::cli
