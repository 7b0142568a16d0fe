#include "io/run_folder.hpp"

#include <unistd.h>

#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace fs = std::filesystem;

namespace fgs::io {

void write_file_atomic(const fs::path& path, const std::string& bytes) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.flush();
    if (!out) throw std::runtime_error("write failed for " + tmp.string());
  }
  fs::rename(tmp, path);
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path.string(), "", "", "file not found or unreadable");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

RunFolder::RunFolder(fs::path final_dir)
    : final_(std::move(final_dir)), start_(std::chrono::steady_clock::now()) {
  fs::path parent = final_.has_parent_path() ? final_.parent_path() : fs::path(".");
  fs::create_directories(parent);
  staging_ = parent / ("." + final_.filename().string() + ".partial." + std::to_string(::getpid()));
  std::error_code ec;
  fs::remove_all(staging_, ec);
  fs::create_directories(staging_);
}

RunFolder::~RunFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path RunFolder::path(const std::string& relative) const {
  fs::path p = staging_ / relative;
  fs::create_directories(p.parent_path());
  return p;
}

void RunFolder::write(const std::string& relative, const std::string& bytes) const {
  std::ofstream out(path(relative), std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + (staging_ / relative).string());
}

void RunFolder::write_json(const std::string& relative, const nlohmann::json& value) const {
  write(relative, value.dump(2) + "\n");
}

double RunFolder::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunFolder::write_manifest(const std::string& subcommand, const nlohmann::json& inputs,
                               const nlohmann::json& extra) const {
  nlohmann::json m;
  m["tool"] = "fgscaffold";
  m["version"] = FGS_VERSION;
  m["subcommand"] = subcommand;
  m["inputs"] = inputs;
  m["units"] = {{"length", "mm"}, {"force", "N"}, {"stress", "MPa"}, {"time", "s"},
                {"biological_time", "day"}};
  m["wall_time_s"] = elapsed_s();
  for (auto& [k, v] : extra.items()) m[k] = v;
  write_json("manifest.json", m);
}

void RunFolder::commit() {
  if (committed_) return;
  std::error_code ec;
  fs::path old = final_;
  old += ".old." + std::to_string(::getpid());
  if (fs::exists(final_)) fs::rename(final_, old);
  fs::rename(staging_, final_);
  fs::remove_all(old, ec);
  committed_ = true;
}

}  // namespace fgs::io
