#include "evaluate/checkpoint.hpp"

#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace fgs::evaluate {

namespace {

// Version 3: the cells in abm::RegenerationModel's compact state. Version 4: + the regional ingrowth
// records (RegionalSeries). Version 7: + the previous update's stimulus and both updates' days
// (StimulusBetweenUpdates::kExtrapolate). Version 8: + the next FE update's day (adaptive intervals)
// and the days' band errors. Older files are ignored (a fresh start).
constexpr char kMagic[8] = {'F', 'G', 'S', 'C', 'K', 'P', 'T', '8'};

class Writer {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(std::uint64_t(v.size()));
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod(std::uint64_t(s.size()));
    out_ += s;
  }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(const std::string& in) : in_(in) {}
  template <class T>
  T pod() {
    T v;
    take(&v, sizeof v);
    return v;
  }
  template <class T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    if (n > (in_.size() - pos_) / sizeof(T)) throw std::runtime_error("truncated");
    std::vector<T> v(n);
    if (n) take(v.data(), n * sizeof(T));
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    if (n > in_.size() - pos_) throw std::runtime_error("truncated");
    std::string s = in_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool at_end() const { return pos_ == in_.size(); }

 private:
  void take(void* dst, std::size_t n) {
    if (n > in_.size() - pos_) throw std::runtime_error("truncated");
    std::memcpy(dst, in_.data() + pos_, n);
    pos_ += n;
  }
  const std::string& in_;
  std::size_t pos_ = 0;
};

void put_props(Writer& w, const defect::ElementProperties& p) {
  w.pod(p.grid);
  for (const auto* f : defect::property_arrays(p)) w.vec(*f);
}
defect::ElementProperties get_props(Reader& r) {
  defect::ElementProperties p;
  p.grid = r.pod<core::Grid3>();
  for (auto* f : defect::property_arrays(p)) *f = r.vec<float>();
  return p;
}

}  // namespace

std::string stable_hash(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ULL;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string encode_checkpoint(const RegenerationState& s, const std::string& key) {
  Writer w;
  w.bytes().append(kMagic, sizeof kMagic);
  w.str(key);
  w.pod(std::int32_t(s.day));
  w.vec(s.cells);
  w.pod(std::uint64_t(s.history.size()));
  for (const auto& p : s.history) put_props(w, p);
  w.vec(s.stimulus);
  w.vec(s.previous_stimulus);
  w.pod(std::int32_t(s.stimulus_day));
  w.pod(std::int32_t(s.previous_stimulus_day));
  w.pod(std::int32_t(s.next_fe_day));
  w.vec(s.last_displacement_mm);
  w.vec(s.last_pressure_MPa);
  w.pod(std::uint8_t(s.have_last));
  const auto& run = s.run;
  const auto& ev = run.evaluation;
  w.pod(std::uint8_t(ev.feasible));
  w.str(ev.infeasible_reason);
  w.pod(std::int32_t(ev.horizon_days));
  w.vec(ev.ingrowth_percent);
  w.vec(ev.immature_percent);
  for (double v : {ev.peak_von_mises_MPa, ev.p99_von_mises_MPa, ev.p999_von_mises_MPa, ev.porosity_target,
                   ev.porosity_model, ev.porosity_voxel, ev.wall_time_s, run.fe_s, run.abm_s, run.setup_s})
    w.pod(v);
  w.vec(run.days);  // DayRecord is trivially copyable
  w.pod(std::uint64_t(run.snapshots.size()));
  for (const auto& snap : run.snapshots) {
    w.pod(std::int32_t(snap.day));
    w.pod(std::uint8_t(snap.plane));
    w.pod(snap.offset_mm);
    w.pod(std::int32_t(snap.width));
    w.pod(std::int32_t(snap.height));
    w.vec(snap.codes);
  }
  w.pod(std::int32_t(run.fe_solves));
  w.pod(std::uint64_t(run.fe_unknowns));
  for (std::size_t n : {run.seeded.marrow_cells, run.seeded.periosteal_cells, run.seeded.end_face_cells})
    w.pod(std::uint64_t(n));
  w.vec(run.regional.bins);  // RegionBin is trivially copyable, without padding
  w.pod(run.regional.front_threshold);
  w.vec(run.regional.mature);
  return std::move(w.bytes());
}

std::optional<RegenerationState> decode_checkpoint(const std::string& bytes, const std::string& key) {
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) return std::nullopt;
  try {
    const std::string body = bytes.substr(sizeof kMagic);
    Reader r(body);
    if (r.str() != key) return std::nullopt;
    RegenerationState s;
    s.day = r.pod<std::int32_t>();
    s.cells = r.vec<std::uint8_t>();
    const auto nh = r.pod<std::uint64_t>();
    if (nh > 1000) return std::nullopt;
    for (std::uint64_t i = 0; i < nh; ++i) s.history.push_back(get_props(r));
    s.stimulus = r.vec<float>();
    s.previous_stimulus = r.vec<float>();
    s.stimulus_day = r.pod<std::int32_t>();
    s.previous_stimulus_day = r.pod<std::int32_t>();
    if (!s.previous_stimulus.empty() &&
        (s.previous_stimulus.size() != s.stimulus.size() || s.previous_stimulus_day >= s.stimulus_day))
      return std::nullopt;
    s.next_fe_day = r.pod<std::int32_t>();
    if (!s.stimulus.empty() && s.next_fe_day <= s.stimulus_day) return std::nullopt;
    s.last_displacement_mm = r.vec<double>();
    s.last_pressure_MPa = r.vec<double>();
    s.have_last = r.pod<std::uint8_t>() != 0;
    auto& run = s.run;
    auto& ev = run.evaluation;
    ev.feasible = r.pod<std::uint8_t>() != 0;
    ev.infeasible_reason = r.str();
    ev.horizon_days = r.pod<std::int32_t>();
    ev.ingrowth_percent = r.vec<double>();
    ev.immature_percent = r.vec<double>();
    for (double* v : {&ev.peak_von_mises_MPa, &ev.p99_von_mises_MPa, &ev.p999_von_mises_MPa, &ev.porosity_target,
                      &ev.porosity_model, &ev.porosity_voxel, &ev.wall_time_s, &run.fe_s, &run.abm_s, &run.setup_s})
      *v = r.pod<double>();
    run.days = r.vec<evaluate::DayRecord>();
    const auto ns = r.pod<std::uint64_t>();
    if (ns > 100000) return std::nullopt;
    for (std::uint64_t i = 0; i < ns; ++i) {
      evaluate::TissueSnapshot snap;
      snap.day = r.pod<std::int32_t>();
      const auto plane = r.pod<std::uint8_t>();
      if (plane > std::uint8_t(evaluate::SectionPlane::kYZ)) return std::nullopt;
      snap.plane = evaluate::SectionPlane(plane);
      snap.offset_mm = r.pod<double>();
      snap.width = r.pod<std::int32_t>();
      snap.height = r.pod<std::int32_t>();
      snap.codes = r.vec<std::uint8_t>();
      run.snapshots.push_back(std::move(snap));
    }
    run.fe_solves = r.pod<std::int32_t>();
    run.fe_unknowns = r.pod<std::uint64_t>();
    run.seeded.marrow_cells = r.pod<std::uint64_t>();
    run.seeded.periosteal_cells = r.pod<std::uint64_t>();
    run.seeded.end_face_cells = r.pod<std::uint64_t>();
    run.regional.bins = r.vec<RegionBin>();
    run.regional.front_threshold = r.pod<double>();
    run.regional.mature = r.vec<std::uint64_t>();
    for (const RegionBin& b : run.regional.bins)
      if (b.kind < RegionKind::kEnd || b.kind > RegionKind::kRing) return std::nullopt;
    if (run.regional.mature.size() != run.regional.bins.size() * run.days.size()) return std::nullopt;
    if (!r.at_end()) return std::nullopt;
    return s;
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
}

}  // namespace fgs::evaluate
