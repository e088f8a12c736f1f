// File access for charts: resolution against the chart's folder, containment in the allowed roots,
// regular files only, bounded size (see file_access.hpp).
#include "file_access.hpp"

#include <fstream>
#include <system_error>

namespace kestrel::hcsm::detail {
namespace fs = std::filesystem;

namespace {

fs::path canonical_or_lexical(const fs::path& p) {
  std::error_code ec;
  fs::path abs = fs::absolute(p, ec);
  if (ec) abs = p;
  fs::path c = fs::weakly_canonical(abs, ec);
  return ec ? abs.lexically_normal() : c;
}

bool inside(const fs::path& p, const fs::path& root) {
  fs::path rel = p.lexically_relative(root);
  return !rel.empty() && *rel.begin() != "..";
}

std::string mib(std::uintmax_t bytes) {
  if (bytes % (1u << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

}  // namespace

FileAccess make_file_access(const fs::path& chart_dir, const std::vector<fs::path>& allowed, std::uintmax_t max_bytes) {
  FileAccess a;
  a.max_bytes = max_bytes;
  a.roots.push_back(canonical_or_lexical(chart_dir.empty() ? fs::path(".") : chart_dir));
  for (const auto& r : allowed) a.roots.push_back(canonical_or_lexical(r));
  return a;
}

fs::path resolve_ref(std::string ref, const std::string& base_dir) {
  if (ref.rfind("file:", 0) == 0) ref = ref.substr(5);
  fs::path p(ref);
  if (p.is_relative() && !base_dir.empty()) p = fs::path(base_dir) / p;
  return p;
}

void check_inside(const FileAccess& access, const fs::path& p) {
  fs::path c = canonical_or_lexical(p);
  for (const auto& r : access.roots)
    if (inside(c, r)) return;
  std::string roots;
  for (const auto& r : access.roots) roots += (roots.empty() ? "" : ", ") + r.string();
  throw std::runtime_error("'" + p.string() + "' is outside the folders a chart may read (" + roots +
                           "; allow more with --allow-root DIR / LoadOptions::allowed_roots)");
}

std::string read_bounded(const fs::path& p, std::uintmax_t max_bytes) {
  std::error_code ec;
  auto st = fs::status(p, ec);
  if (ec || !fs::exists(st)) throw std::runtime_error("cannot read '" + p.string() + "': no such file");
  if (!fs::is_regular_file(st)) throw std::runtime_error("'" + p.string() + "' is not a regular file");
  auto size = fs::file_size(p, ec);
  if (ec) throw std::runtime_error("cannot read '" + p.string() + "': " + ec.message());
  if (size > max_bytes)
    throw std::runtime_error("'" + p.string() + "' is " + std::to_string(size) + " bytes, over the limit of " +
                             mib(max_bytes));
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + p.string() + "'");
  std::string text(static_cast<size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<size_t>(in.gcount()));
  return text;
}

std::string read_allowed(const FileAccess& access, const fs::path& p) {
  check_inside(access, p);
  return read_bounded(p, access.max_bytes);
}

}  // namespace kestrel::hcsm::detail
