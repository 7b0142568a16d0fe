#include "io/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "io/csv.hpp"
#include "io/run_folder.hpp"
#include "io/xml.hpp"
#include "plot/line_plot.hpp"

namespace fgs::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string esc(const std::string& s) { return xml_escape(s); }

std::string base64(std::string_view in) {
  static constexpr char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned(std::uint8_t(in[i])) << 16) | (unsigned(std::uint8_t(in[i + 1])) << 8) |
                       std::uint8_t(in[i + 2]);
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += kChars[(v >> 6) & 63];
    out += kChars[v & 63];
  }
  if (i < in.size()) {
    unsigned v = unsigned(std::uint8_t(in[i])) << 16;
    if (i + 1 < in.size()) v |= unsigned(std::uint8_t(in[i + 1])) << 8;
    out += kChars[(v >> 18) & 63];
    out += kChars[(v >> 12) & 63];
    out += i + 1 < in.size() ? kChars[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// A number for people: `digits` significant digits, no exponent for 1e-3 <= |v| < 1e7, "–" for NaN.
std::string fmt(double v, int digits = 4) {
  if (!std::isfinite(v)) return std::isnan(v) ? "–" : (v > 0 ? "inf" : "-inf");
  char buf[48];
  const double a = std::abs(v);
  if (a != 0 && (a < 1e-3 || a >= 1e7)) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
  }
  const int mag = a == 0 ? 0 : int(std::floor(std::log10(a)));
  const int decimals = std::max(0, digits - 1 - mag);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// Fixed decimals.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return fmt(v);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

/// A number from CSV text (NaN when it is not one).
double to_number(const std::string& s) {
  if (s.empty()) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  return end && *end == '\0' ? v : std::nan("");
}

/// The JSON value at `path` as a number (NaN if missing or not a number).
double num(const json& j, std::initializer_list<const char*> path) {
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return std::nan("");
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<double>() : std::nan("");
}

/// A JSON value as short text: strings unquoted, numbers by fmt(), arrays joined.
std::string text_of(const json& v) {
  if (v.is_null()) return "–";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  if (v.is_array()) {
    std::string s;
    for (const auto& e : v) s += (s.empty() ? "" : ", ") + text_of(e);
    return s;
  }
  return v.dump();
}

std::string str(const json& j, const char* key) {
  return j.is_object() && j.contains(key) ? text_of(j[key]) : "";
}

/// A Cairo SVG ready to sit inside HTML: no XML prolog, every id prefixed so that several inline
/// figures cannot capture each other's glyphs, clips or images.
std::string inline_svg(const std::string& svg, const std::string& prefix) {
  std::string s = svg;
  if (s.rfind("<?xml", 0) == 0) s.erase(0, s.find("?>") + 2);
  std::string out;
  out.reserve(s.size() + s.size() / 20);
  for (std::size_t i = 0; i < s.size();) {
    auto starts = [&](const char* t) { return s.compare(i, std::char_traits<char>::length(t), t) == 0; };
    if (starts("id=\"")) {
      out += "id=\"" + prefix;
      i += 4;
    } else if (starts("href=\"#")) {
      out += "href=\"#" + prefix;
      i += 7;
    } else if (starts("url(#")) {
      out += "url(#" + prefix;
      i += 5;
    } else {
      out += s[i++];
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Run folder contents

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  bool ok() const { return !header.empty(); }
  /// Column index of `name`, or -1.
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return int(i);
    return -1;
  }
  double value(std::size_t row, int c) const {
    return c < 0 || std::size_t(c) >= rows[row].size() ? std::nan("") : to_number(rows[row][c]);
  }
};

Csv read_csv(const fs::path& p) {
  Csv c;
  if (!fs::exists(p)) return c;
  auto rows = parse_csv(read_file(p));
  if (rows.empty()) return c;
  c.header = rows.front();
  c.rows.assign(rows.begin() + 1, rows.end());
  return c;
}

json read_json(const fs::path& p) {
  if (!fs::exists(p)) return json::object();
  try {
    return json::parse(read_file(p));
  } catch (const json::exception&) {
    return json::object();
  }
}

/// A figure of the run: files sharing a stem, by format.
struct FigureFiles {
  std::string stem;
  std::map<std::string, std::string> by_ext;  // "png" -> "stress_xz.png"
};

std::vector<FigureFiles> figure_files(const fs::path& dir) {
  std::map<std::string, FigureFiles> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name.empty() || name[0] == '.') continue;
    std::string ext = e.path().extension().string();
    if (ext.size() > 1) ext.erase(0, 1);
    if (ext != "png" && ext != "svg" && ext != "pdf") continue;
    const std::string stem = e.path().stem().string();
    found[stem].stem = stem;
    found[stem].by_ext[ext] = name;
  }
  std::vector<FigureFiles> out;
  for (auto& [stem, f] : found) out.push_back(std::move(f));
  return out;
}

// ---------------------------------------------------------------------------------------------
// The page

struct Page {
  fs::path dir;
  json manifest;
  std::string subcommand;
  std::ostringstream body;
  int figures = 0;  // running number: unique ids of inline SVGs
};

/// "f3-": the id prefix of the page's fourth inline SVG.
std::string id_prefix(char kind, int n) {
  std::string p(1, kind);
  p += std::to_string(n);
  p += '-';
  return p;
}

void kv_table(std::ostream& o, const std::vector<std::array<std::string, 3>>& rows) {
  o << "<table class=\"kv\">\n";
  for (const auto& [label, key, value] : rows)
    o << "<tr><th>" << esc(label) << "</th><td data-key=\"" << esc(key) << "\">" << esc(value)
      << "</td></tr>\n";
  o << "</table>\n";
}

/// A run figure: inline SVG if the folder has one, else the PNG as a data URI; links to every file.
void run_figure(Page& page, const FigureFiles& f, const std::string& extra_attributes = "") {
  std::ostream& o = page.body;
  o << "<figure class=\"run-figure\" data-file=\"" << esc(f.stem) << "\"" << extra_attributes << ">\n";
  if (f.by_ext.count("svg")) {
    o << inline_svg(read_file(page.dir / f.by_ext.at("svg")), id_prefix('f', page.figures++));
  } else if (f.by_ext.count("png")) {
    o << "<img alt=\"" << esc(f.stem) << "\" src=\"data:image/png;base64,"
      << base64(read_file(page.dir / f.by_ext.at("png"))) << "\">\n";
  }
  o << "<figcaption>" << esc(f.stem);
  for (const auto& [ext, name] : f.by_ext) o << " <a href=\"" << esc(name) << "\">" << ext << "</a>";
  o << "</figcaption>\n</figure>\n";
}

/// A figure drawn for the report from the run's data (inline SVG through the plot module).
void report_figure(Page& page, const std::string& id, const std::string& svg, const std::string& caption,
                   const std::string& overlay = "") {
  std::ostream& o = page.body;
  std::string s = inline_svg(svg, id_prefix('r', page.figures++));
  if (!overlay.empty()) s.insert(s.rfind("</svg>"), overlay);
  o << "<figure class=\"report-figure\" id=\"" << esc(id) << "\">\n" << s << "<figcaption>" << esc(caption)
    << "</figcaption>\n</figure>\n";
}

void inputs_section(Page& page, const json& extra_fidelity) {
  const json& m = page.manifest;
  std::vector<std::array<std::string, 3>> rows = {
      {"tool version", "version", str(m, "version")},
      {"subcommand", "subcommand", page.subcommand},
  };
  if (m.contains("seed")) rows.push_back({"seed", "seed", text_of(m["seed"])});
  std::vector<std::pair<std::string, std::string>> long_texts;
  if (m.contains("inputs") && m["inputs"].is_object())
    for (const auto& [k, v] : m["inputs"].items()) {
      const std::string t = text_of(v);
      if (t.find('\n') != std::string::npos) long_texts.emplace_back(k, t);
      else rows.push_back({k, "input." + k, t});
    }
  if (extra_fidelity.is_object())
    for (const auto& [k, v] : extra_fidelity.items()) rows.push_back({"fidelity: " + k, "fidelity." + k, text_of(v)});
  if (m.contains("wall_time_s"))
    rows.push_back({"writing the run folder [s] (manifest wall_time_s)", "wall_time_s", fmt(num(m, {"wall_time_s"}), 3)});
  page.body << "<section id=\"inputs\"><h2>Inputs</h2>\n";
  kv_table(page.body, rows);
  for (const auto& [k, t] : long_texts)
    page.body << "<details><summary>" << esc(k) << "</summary><pre>" << esc(t) << "</pre></details>\n";
  page.body << "</section>\n";
}

void key_numbers(Page& page, const std::vector<std::array<std::string, 3>>& rows) {
  page.body << "<section id=\"key-numbers\"><h2>Key numbers</h2>\n";
  kv_table(page.body, rows);
  page.body << "</section>\n";
}

/// Every figure of the run not shown elsewhere (`skip` stems), in name order.
void figures_section(Page& page, const std::vector<FigureFiles>& figs, const std::vector<std::string>& skip) {
  page.body << "<section id=\"figures\"><h2>Figures</h2>\n<div class=\"grid\">\n";
  for (const auto& f : figs)
    if (std::find(skip.begin(), skip.end(), f.stem) == skip.end()) run_figure(page, f);
  page.body << "</div>\n</section>\n";
}

void files_section(Page& page) {
  std::vector<std::pair<std::string, std::uintmax_t>> files;
  for (const auto& e : fs::recursive_directory_iterator(page.dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), page.dir).generic_string();
    if (rel.empty() || rel[0] == '.' || rel == "report.html") continue;
    files.emplace_back(rel, e.file_size());
  }
  std::sort(files.begin(), files.end());
  page.body << "<section id=\"files\"><h2>Files</h2>\n<ul class=\"files\">\n";
  for (const auto& [rel, size] : files)
    page.body << "<li><a href=\"" << esc(rel) << "\">" << esc(rel) << "</a> <span>" << fmt(size / 1024.0, 3)
              << " KiB</span></li>\n";
  page.body << "</ul>\n</section>\n";
}

// ---------------------------------------------------------------------------------------------
// generate

void generate_page(Page& page) {
  const json s = read_json(page.dir / "summary.json");
  const json& c = s.value("closure", json::object());
  const json& v = s.value("voxels", json::object());
  const json& l = s.value("lattice", json::object());
  inputs_section(page, json());
  key_numbers(page, {
      {"status", "status", str(s, "status")},
      {"closure variable", "closure.variable", str(c, "variable")},
      {"closure value", "closure.value", fmt(num(c, {"value"}), 5)},
      {"target porosity", "porosity.target", fmt(num(c, {"target_porosity"}), 4)},
      {"model porosity", "porosity.model", fmt(num(c, {"model_porosity"}), 5)},
      {"voxel porosity", "porosity.voxel", fmt(num(v, {"porosity"}), 5)},
      {"voxel porosity error [percentage points]", "porosity.error_pp", fixed(num(v, {"porosity_error_pp"}), 3)},
      {"voxel edge [mm]", "voxel_mm", fmt(num(v, {"voxel_mm"}))},
      {"pore size [mm]", "pore_mm", fmt(num(l, {"min_pore_mm"})) + " – " + fmt(num(l, {"max_pore_mm"}))},
      {"strut size [mm]", "strut_mm", fmt(num(l, {"min_strut_mm"})) + " – " + fmt(num(l, {"max_strut_mm"}))},
      {"cell size [mm]", "cell_mm", fmt(num(l, {"min_cell_mm"})) + " – " + fmt(num(l, {"max_cell_mm"}))},
      {"unit cells", "unit_cells", str(l, "unit_cells")},
      {"STL triangles", "stl.triangles", s.contains("stl") && s["stl"].is_object() ? str(s["stl"], "triangles") : "–"},
      {"total time [s]", "time_s", fmt(num(s, {"timings_s", "total"}), 3)},
  });
  figures_section(page, figure_files(page.dir), {});
}

// ---------------------------------------------------------------------------------------------
// stress

struct PaperStress {
  const char* design;
  double peak_MPa;
};
// Peak scaffold von Mises of the paper (tetrahedral mesh, read off its figures, approximate;
// results/paper/README.md section 1).
constexpr PaperStress kPaperStress[] = {{"axial_uniform", 120}, {"axial_type1", 150}, {"axial_type2", 160},
                                        {"radial_uniform", 93}, {"radial_type1", 40}, {"radial_type2", 95}};

void stress_page(Page& page) {
  const json s = read_json(page.dir / "stress.json");
  const json& vm = s.value("scaffold_von_mises", json::object());
  const json& el = s.value("element_von_mises", json::object());
  const json& sol = s.value("solver", json::object());
  inputs_section(page, json{{"lattice_mm", s.value("lattice_mm", json())}});
  std::vector<std::array<std::string, 3>> rows = {
      {"design", "design", str(s, "design")},
      {"defect", "defect", str(s, "defect")},
      {"scaffold von Mises, max [MPa]", "max_MPa", fixed(num(vm, {"max_MPa"}), 1)},
      {"scaffold von Mises, 99.9th percentile [MPa]", "p999_MPa", fixed(num(vm, {"p999_MPa"}), 1)},
      {"scaffold von Mises, 99th percentile [MPa]", "p99_MPa", fixed(num(vm, {"p99_MPa"}), 1)},
      {"peak quadrant", "peak_quadrant", str(vm, "peak_quadrant")},
      {"peak location [mm]", "peak_mm", vm.contains("peak_mm") ? text_of(vm["peak_mm"]) : "–"},
      {"element (rule of mixtures) von Mises, 99th percentile [MPa]", "element_p99_MPa", fixed(num(el, {"p99_MPa"}), 1)},
      {"porosity in the defect (voxels)", "porosity", fmt(num(s, {"porosity", "voxel_in_defect"}), 4)},
      {"solver", "solver", str(sol, "preconditioner") + ", " + str(sol, "status") + ", " + str(sol, "iterations") +
                                   " iterations, " + str(sol, "free_dofs") + " free dofs"},
      {"solve time [s]", "solve_s", fmt(num(sol, {"solve_s"}), 3)},
  };
  for (const auto& p : kPaperStress)
    if (str(s, "design") == p.design)
      rows.push_back({"paper's peak for this design, tetrahedral mesh (approximate) [MPa]", "paper_peak_MPa",
                      fmt(p.peak_MPa, 3)});
  key_numbers(page, rows);
  figures_section(page, figure_files(page.dir), {});
}

// ---------------------------------------------------------------------------------------------
// evaluate

struct PaperIngrowth {
  const char* design;
  const char* label;
  double percent[5];  // days 30, 60, 90, 120, 150
};
constexpr int kPaperDays[5] = {30, 60, 90, 120, 150};
// Bone ingrowth of the paper's axial designs, % of scaffold pore volume, read off its figures
// (approximate; day 30 is "3-4 %"): results/paper/README.md section 2.
constexpr PaperIngrowth kPaperIngrowth[] = {
    {"axial_type2", "axial Type 2", {3.5, 21, 39, 59, 77}},
    {"axial_uniform", "axial uniform", {3.5, 17, 35, 52, 69}},
    {"axial_type1", "axial Type 1", {3.5, 14, 28, 43, 60}},
};

void evaluate_page(Page& page) {
  const json e = read_json(page.dir / "evaluation.json");
  const Csv ts = read_csv(page.dir / "timeseries.csv");
  const std::string design = str(e, "design");
  inputs_section(page, json{{"lattice_mm", e.value("lattice_mm", json())},
                            {"fe_element_mm", e.value("fe_element_mm", json())},
                            {"horizon_days", e.value("horizon_days", json())},
                            {"stimulus", e.contains("options") ? e["options"].value("stimulus", json()) : json()}});
  // Key numbers: ingrowth on the reported days, day-0 stress, porosity.
  std::vector<std::array<std::string, 3>> rows = {{"design", "design", design}, {"defect", "defect", str(e, "defect")}};
  if (e.contains("ingrowth"))
    for (const auto& d : e["ingrowth"]) {
      const std::string day = str(d, "day");
      std::string v = fixed(num(d, {"ingrowth_percent_mean"}), 2);
      if (num(e, {"replicates"}) > 1) v += " ± " + fixed(num(d, {"ingrowth_percent_sd"}), 2);
      rows.push_back({"mature-bone ingrowth, day " + day + " [%]", "ingrowth_day" + day, v});
    }
  rows.push_back({"scaffold von Mises at day 0, max / p99.9 / p99 [MPa]", "day0_von_mises",
                  fixed(num(e, {"day0_scaffold_von_mises", "max_MPa"}), 1) + " / " +
                      fixed(num(e, {"day0_scaffold_von_mises", "p999_MPa"}), 1) + " / " +
                      fixed(num(e, {"day0_scaffold_von_mises", "p99_MPa"}), 1)});
  rows.push_back({"porosity target / model / voxel (defect)", "porosity",
                  fmt(num(e, {"porosity", "target"})) + " / " + fmt(num(e, {"porosity", "model"})) + " / " +
                      fmt(num(e, {"porosity", "voxel_in_defect"}))});
  rows.push_back({"FE solves", "fe_solves", str(e, "fe_solves")});
  key_numbers(page, rows);

  // Ingrowth beside the paper, mean over replicates per day.
  std::map<int, std::pair<double, int>> ing, imm;
  const int c_day = ts.col("day"), c_ing = ts.col("ingrowth_percent"), c_imm = ts.col("immature_percent");
  for (std::size_t r = 0; r < ts.rows.size(); ++r) {
    const int day = int(ts.value(r, c_day));
    ing[day].first += ts.value(r, c_ing);
    ing[day].second += 1;
    imm[day].first += ts.value(r, c_imm);
    imm[day].second += 1;
  }
  const PaperIngrowth* match = nullptr;
  for (const auto& p : kPaperIngrowth)
    if (design == p.design) match = &p;
  page.body << "<section id=\"ingrowth\"><h2>Bone ingrowth and the paper</h2>\n";
  if (!ing.empty()) {
    plot::Series mine{"this run: mature bone (" + design + ")", {}, {}, {0, 0, 0}};
    plot::Series mine_imm{"this run: immature bone", {}, {}, {130, 130, 130}};
    mine_imm.dashed = true;
    for (const auto& [day, sum] : ing) {
      mine.x.push_back(day);
      mine.y.push_back(sum.first / sum.second);
      mine_imm.x.push_back(day);
      mine_imm.y.push_back(imm[day].first / imm[day].second);
    }
    std::vector<plot::Series> series{mine, mine_imm};
    const plot::Rgb colours[3] = {{214, 39, 40}, {31, 119, 180}, {44, 160, 44}};
    const plot::Marker markers[3] = {plot::Marker::kSquare, plot::Marker::kDiamond, plot::Marker::kTriangle};
    for (int k = 0; k < 3; ++k) {
      const auto& p = kPaperIngrowth[k];
      plot::Series s{std::string("paper: ") + p.label + (match == &p ? " (this design)" : ""), {}, {},
                     colours[k], true, match == &p, markers[k]};
      s.dashed = true;
      for (int d = 0; d < 5; ++d) {
        s.x.push_back(kPaperDays[d]);
        s.y.push_back(p.percent[d]);
      }
      series.push_back(s);
    }
    plot::PlotSpec spec{design + ": bone ingrowth beside the paper", "day", "ingrowth [% of scaffold pore volume]",
                        860, 480};
    spec.x_min = 0;
    spec.y_min = 0;
    spec.x_max = std::max(150.0, mine.x.back());
    report_figure(page, "ingrowth-vs-paper", plot::line_plot_svg(series, spec),
                  "Mean over replicates (timeseries.csv) and the paper's values for its axial designs, read off its "
                  "figures (approximate; day 30: 3–4 %).");
    if (match) {
      page.body << "<table class=\"data\" id=\"paper-comparison\"><thead><tr><th>day</th><th>this run [%]</th>"
                   "<th>paper, "
                << esc(match->label) << " [%]</th><th>difference [points]</th></tr></thead><tbody>\n";
      for (int d = 0; d < 5; ++d) {
        const auto it = ing.find(kPaperDays[d]);
        if (it == ing.end()) continue;
        const double v = it->second.first / it->second.second;
        page.body << "<tr><td>" << kPaperDays[d] << "</td><td>" << fixed(v, 1) << "</td><td>"
                  << fixed(match->percent[d], 1) << "</td><td>" << fixed(v - match->percent[d], 1) << "</td></tr>\n";
      }
      page.body << "</tbody></table>\n";
    } else {
      page.body << "<p>" << esc(design) << " is not one of the paper's axial designs; their values are shown for "
                << "scale.</p>\n";
    }
  }
  page.body << "</section>\n";

  // Tissue maps behind a slider: one group per reported day, its sections (x–z, y–z) side by side.
  const auto figs = figure_files(page.dir);
  std::vector<std::string> tissue;
  std::map<int, std::vector<const FigureFiles*>> tissue_days;
  for (const auto& f : figs)
    if (f.stem.rfind("tissue_", 0) == 0) {
      tissue.push_back(f.stem);
      const auto at = f.stem.rfind("day");
      tissue_days[at == std::string::npos ? 0 : std::atoi(f.stem.c_str() + at + 3)].push_back(&f);
    }
  if (!tissue_days.empty()) {
    page.body << "<section id=\"tissue\"><h2>Tissue maps</h2>\n"
              << "<p><label for=\"day-slider\">day <output id=\"day-label\"></output></label> "
              << "<input type=\"range\" id=\"day-slider\" min=\"0\" max=\"" << tissue_days.size() - 1
              << "\" value=\"" << tissue_days.size() - 1 << "\"></p>\n<div id=\"tissue-maps\">\n";
    for (const auto& [day, day_figs] : tissue_days) {
      page.body << "<div class=\"strip\" data-day=\"" << day << "\">\n";
      for (const FigureFiles* f : day_figs) run_figure(page, *f);
      page.body << "</div>\n";
    }
    page.body << "</div>\n</section>\n";
  }

  // Stimulus bands of the pore elements at the FE updates (first replicate).
  const char* bands[5] = {"resorption", "mature_bone", "immature_bone", "cartilage", "fibrous"};
  const int c_rep = ts.col("replicate"), c_fe = ts.col("fe_update");
  std::vector<plot::Series> band_series;
  std::vector<std::vector<double>> band_rows;  // day, five fractions
  for (std::size_t r = 0; r < ts.rows.size(); ++r)
    if (ts.value(r, c_rep) == 0 && ts.value(r, c_fe) == 1) {
      std::vector<double> row{ts.value(r, c_day)};
      for (const char* b : bands) row.push_back(100 * ts.value(r, ts.col(std::string("pore_band_") + b)));
      band_rows.push_back(row);
    }
  page.body << "<section id=\"stimulus\"><h2>Stimulus bands</h2>\n";
  if (!band_rows.empty()) {
    const plot::Rgb colours[5] = {{140, 140, 140}, {200, 150, 0}, {230, 120, 40}, {214, 39, 40}, {40, 80, 220}};
    for (int b = 0; b < 5; ++b) {
      plot::Series s{bands[b], {}, {}, colours[b], true, true};
      std::replace(s.label.begin(), s.label.end(), '_', ' ');
      for (const auto& row : band_rows) {
        s.x.push_back(row[0]);
        s.y.push_back(row[1 + b]);
      }
      band_series.push_back(s);
    }
    plot::PlotSpec spec{"pore elements in each stimulus band", "day", "share of pore elements [%]", 860, 420};
    spec.y_min = 0;
    spec.x_min = 0;
    report_figure(page, "stimulus-bands", plot::line_plot_svg(band_series, spec),
                  "Bands of S = γ_oct/0.0375 + v/0.003 at each FE update (first replicate).");
    // Means over the day windows of results/paper/README.md.
    const int windows[][2] = {{0, 30}, {31, 60}, {61, 90}, {91, 150}, {151, 100000}};
    page.body << "<table class=\"data\" id=\"band-means\"><thead><tr><th>days</th>";
    for (const char* b : bands) page.body << "<th>" << b << " [%]</th>";
    page.body << "</tr></thead><tbody>\n";
    for (const auto& w : windows) {
      std::vector<double> sum(5, 0);
      int n = 0, lo = 100000, hi = 0;
      for (const auto& row : band_rows)
        if (row[0] >= w[0] && row[0] <= w[1]) {
          for (int b = 0; b < 5; ++b) sum[b] += row[1 + b];
          lo = std::min(lo, int(row[0]));
          hi = std::max(hi, int(row[0]));
          ++n;
        }
      if (n == 0) continue;
      page.body << "<tr><td>" << lo << "–" << hi << "</td>";
      for (double v : sum) page.body << "<td>" << fixed(v / n, 1) << "</td>";
      page.body << "</tr>\n";
    }
    page.body << "</tbody></table>\n";
  } else {
    page.body << "<p>No FE update in this run's horizon.</p>\n";
  }
  page.body << "</section>\n";

  // Time split of the run.
  const json t = e.value("timing_s", json::object());
  const double fe = num(t, {"fe"}), abm = num(t, {"abm"}), setup = num(t, {"setup"}), io = num(t, {"io"}),
               build = num(t, {"case_build"}), total = num(t, {"total_per_replicate"});
  const double other = std::isfinite(total) ? std::max(0.0, total - fe - abm - setup) : std::nan("");
  const std::vector<std::tuple<std::string, double, std::string>> parts = {
      {"closure + lattice", build, "#8c564b"}, {"day-0 stress", setup, "#9467bd"}, {"FE updates", fe, "#1f77b4"},
      {"cells (ABM)", abm, "#2ca02c"},         {"other", other, "#bcbd22"},        {"output I/O", io, "#7f7f7f"}};
  double sum = 0;
  for (const auto& p : parts)
    if (std::isfinite(std::get<1>(p))) sum += std::get<1>(p);
  page.body << "<section id=\"time\"><h2>Time split</h2>\n";
  if (sum > 0) {
    page.body << "<div class=\"bar\" role=\"img\" aria-label=\"time split\">";
    for (const auto& [label, v, colour] : parts)
      if (std::isfinite(v) && v > 0)
        page.body << "<span style=\"flex-grow:" << fixed(v / sum * 1000, 0) << ";background:" << colour
                  << "\" title=\"" << esc(label) << ": " << fmt(v, 3) << " s\"></span>";
    page.body << "</div>\n<table class=\"data\" id=\"time-split\"><thead><tr><th>part</th><th>wall time [s]</th>"
                 "<th>share [%]</th></tr></thead><tbody>\n";
    for (const auto& [label, v, colour] : parts)
      if (std::isfinite(v))
        page.body << "<tr><td><span class=\"swatch\" style=\"background:" << colour << "\"></span>" << esc(label)
                  << "</td><td>" << fmt(v, 3) << "</td><td>" << fixed(100 * v / sum, 1) << "</td></tr>\n";
    page.body << "</tbody></table>\n<p>FE, cells and day-0 stress are of the first replicate; closure, lattice "
                 "and I/O of the whole run.</p>\n";
  }
  page.body << "</section>\n";

  figures_section(page, figs, tissue);
}

// ---------------------------------------------------------------------------------------------
// pareto / search

/// Column of objective `name` in a study CSV ("name [unit]"; `prefix` "final_" for re-evaluations).
int objective_col(const Csv& c, const std::string& name, const std::string& prefix = "") {
  for (std::size_t i = 0; i < c.header.size(); ++i)
    if (c.header[i].rfind(prefix + name + " [", 0) == 0) return int(i);
  return -1;
}

void study_page(Page& page) {
  const json s = read_json(page.dir / "summary.json");
  const bool pareto = page.subcommand == "pareto";
  const Csv history = read_csv(page.dir / "history.csv");
  const Csv members = read_csv(page.dir / (pareto ? "pareto.csv" : "best.csv"));
  std::vector<std::string> objs;
  if (s.contains("objectives"))
    for (const auto& o : s["objectives"]) objs.push_back(o.get<std::string>());
  // Labels and senses as the study run wrote them (io reads the run folder only).
  std::vector<std::string> labels = objs;
  if (s.contains("objective_labels"))
    for (std::size_t i = 0; i < objs.size() && i < s["objective_labels"].size(); ++i)
      labels[i] = s["objective_labels"][i].get<std::string>();
  std::vector<bool> maximised(objs.size(), false);
  if (s.contains("objective_senses"))
    for (std::size_t i = 0; i < objs.size() && i < s["objective_senses"].size(); ++i)
      maximised[i] = s["objective_senses"][i].get<std::string>() == "maximise";
  json fidelity = s.value("fidelity", json::object());
  if (s.contains("fidelity_final"))
    for (const auto& [k, v] : s["fidelity_final"].items()) fidelity["final " + k] = v;
  inputs_section(page, fidelity);

  std::vector<std::array<std::string, 3>> rows = {
      {"study", "study", str(s, "study")},
      {"objectives", "objectives", text_of(s.value("objectives", json()))},
      {"status", "status", str(s, "status")},
      {"fresh evaluations", "evaluations", str(s, "evaluations")},
      {"cache hits", "cache_hits", str(s, "cache_hits")},
      {pareto ? "front size" : "best designs", "front_size", str(s, "front_size")},
  };
  if (pareto) {
    rows.push_back({"hypervolume (normalised, reference " + text_of(s.value("reference_point", json())) + ")",
                    "hypervolume", fixed(num(s, {"hypervolume"}), 4)});
    if (s.contains("hypervolume_final"))
      rows.push_back({"hypervolume at the final fidelity", "hypervolume_final", fixed(num(s, {"hypervolume_final"}), 4)});
    if (s.contains("method")) rows.push_back({"method", "method", str(s, "method")});
  } else {
    rows.push_back({"algorithm", "algorithm", str(s, "algorithm")});
  }
  if (s.contains("front") && s["front"].is_array() && !s["front"].empty() && !pareto)
    for (const auto& o : objs) rows.push_back({"best " + o, "best." + o, text_of(s["front"][0].value(o, json()))});
  rows.push_back({"wall time [s]", "wall_time", fmt(num(s, {"wall_time_s"}), 3)});
  key_numbers(page, rows);

  // Variables of the members: the columns between "member" and the closure column.
  std::vector<int> var_cols;
  for (std::size_t i = 1; i < members.header.size() && members.header[i].rfind("closure_", 0) != 0; ++i)
    var_cols.push_back(int(i));

  // The front: objective 2 across, objective 1 up, as front.svg; hover shows the member.
  if (objs.size() == 2 && history.ok()) {
    const int h0 = objective_col(history, objs[0]), h1 = objective_col(history, objs[1]);
    const int hf = history.col("feasible");
    plot::Series all{"evaluations", {}, {}, {185, 185, 185}, true, false};
    for (std::size_t r = 0; r < history.rows.size(); ++r)
      if (history.value(r, hf) == 1) {
        all.x.push_back(history.value(r, h1));
        all.y.push_back(history.value(r, h0));
      }
    plot::Series front{pareto ? "front (search fidelity)" : "best design", {}, {}, {31, 119, 180}, true, pareto};
    plot::Series final_front{"front members at the final fidelity", {}, {}, {255, 127, 14}, true, false,
                             plot::Marker::kDiamond};
    const int m0 = objective_col(members, objs[0]), m1 = objective_col(members, objs[1]);
    const int f0 = objective_col(members, objs[0], "final_"), f1 = objective_col(members, objs[1], "final_");
    const int mfile = members.col("design_file");
    json tips = json::array();
    for (std::size_t r = 0; r < members.rows.size(); ++r) {
      front.x.push_back(members.value(r, m1));
      front.y.push_back(members.value(r, m0));
      json tip = {{"title", (pareto ? "front member " : "best design ") + members.rows[r][0]},
                  {"x", members.value(r, m1)}, {"y", members.value(r, m0)}};
      json lines = json::array();
      for (int c : var_cols) lines.push_back(members.header[c] + " = " + fmt(members.value(r, c), 4));
      for (std::size_t i = 0; i < objs.size(); ++i)
        lines.push_back(labels[i] + " = " + fmt(members.value(r, objective_col(members, objs[i])), 4));
      if (f0 >= 0 && f1 >= 0) {
        final_front.x.push_back(members.value(r, f1));
        final_front.y.push_back(members.value(r, f0));
        for (std::size_t i = 0; i < objs.size(); ++i)
          lines.push_back("final " + labels[i] + " = " +
                          fmt(members.value(r, objective_col(members, objs[i], "final_")), 4));
      }
      tip["lines"] = lines;
      if (mfile >= 0) tip["file"] = members.rows[r][mfile];
      tips.push_back(tip);
    }
    std::vector<plot::Series> series{all, front};
    if (!final_front.x.empty()) series.push_back(final_front);
    if (s.contains("reference_designs")) {
      std::size_t k = 0;
      for (const auto& ref : s["reference_designs"]) {
        // Palette colours other than the front's blue, the final front's orange and the evaluations' grey.
        static constexpr std::size_t kRefColours[] = {1, 2, 4, 5, 6, 8, 9};
        plot::Series rs{str(ref, "label"), {}, {}, plot::category_colour(kRefColours[k++ % 7]), true, false,
                        plot::Marker::kSquare};
        json lines = json::array();
        for (const char* prefix : {"", "final_"}) {
          const double y = num(ref, {(prefix + objs[0]).c_str()}), x = num(ref, {(prefix + objs[1]).c_str()});
          if (!std::isfinite(x) || !std::isfinite(y)) continue;
          rs.x.push_back(x);
          rs.y.push_back(y);
          tips.push_back({{"title", "reference " + str(ref, "label") + (*prefix ? " (final fidelity)" : "")},
                          {"x", x}, {"y", y},
                          {"lines", {labels[0] + " = " + fmt(y, 4), labels[1] + " = " + fmt(x, 4)}}});
        }
        if (!rs.x.empty()) series.push_back(rs);
      }
    }
    plot::PlotSpec spec{str(s, "study") + ": " + objs[0] + " against " + objs[1], labels[1], labels[0], 900, 560};
    const plot::Frame frame = plot::line_plot_frame(series, spec);
    std::string overlay = "<g class=\"hover\">\n";
    for (std::size_t k = 0; k < tips.size(); ++k) {
      const double x = tips[k]["x"].get<double>(), y = tips[k]["y"].get<double>();
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      overlay += "<circle class=\"hit\" data-tip=\"" + std::to_string(k) + "\" cx=\"" + fixed(frame.px(x), 2) +
                 "\" cy=\"" + fixed(frame.py(y), 2) + "\" r=\"8\"/>\n";
    }
    overlay += "</g>\n";
    page.body << "<section id=\"front\"><h2>" << (pareto ? "Pareto front" : "Best design among the evaluations")
              << "</h2>\n<div class=\"front-box\">\n";
    report_figure(page, "front-interactive", plot::line_plot_svg(series, spec),
                  "Hover a front member or reference design for its variables and objectives; click to keep the "
                  "box open and follow the link to its design file (report.html#member-N opens member N).",
                  overlay);
    // The tips as JSON for the script ("</" cannot end the script element early).
    std::string data = tips.dump();
    for (std::size_t at = data.find("</"); at != std::string::npos; at = data.find("</", at + 2)) data.replace(at, 2, "<\\/");
    page.body << "<div id=\"front-tip\" class=\"tip\" hidden></div>\n</div>\n"
              << "<script type=\"application/json\" id=\"front-data\">" << data << "</script>\n</section>\n";
  }

  // Hypervolume (pareto) or best value so far (search) against evaluations, in history order.
  if (history.ok() && !objs.empty()) {
    const int hf = history.col("feasible");
    plot::Series curve{pareto ? "hypervolume of the feasible evaluations so far" : "best " + objs[0] + " so far",
                       {}, {}, {31, 119, 180}};
    if (pareto && s.contains("hypervolume_trace")) {
      const auto& trace = s["hypervolume_trace"];
      for (std::size_t r = 0; r < trace.size(); ++r) {
        curve.x.push_back(double(r + 1));
        curve.y.push_back(trace[r].get<double>());
      }
    } else if (!pareto) {
      const int h0 = objective_col(history, objs[0]);
      const double sign = maximised[0] ? -1.0 : 1.0;  // smaller is better after the sign
      double best = std::nan("");
      for (std::size_t r = 0; r < history.rows.size(); ++r) {
        const double v = history.value(r, h0);
        if (history.value(r, hf) == 1 && std::isfinite(v) && (std::isnan(best) || sign * v < sign * best))
          best = v;
        curve.x.push_back(double(r + 1));
        curve.y.push_back(best);
      }
    }
    if (!curve.x.empty()) {
      page.body << "<section id=\"progress\"><h2>" << (pareto ? "Hypervolume" : "Best value")
                << " against evaluations</h2>\n";
      plot::PlotSpec spec{pareto ? "hypervolume against evaluations" : "best " + objs[0] + " against evaluations",
                          "evaluation (history.csv order)", pareto ? "hypervolume (normalised)" : labels[0], 860, 380};
      spec.x_min = 0;
      if (pareto) spec.y_min = 0;
      report_figure(page, "progress-curve", plot::line_plot_svg({curve}, spec),
                    pareto ? "Feasible evaluations in history order, normalised as in summary.json; the last value "
                             "is the archive's hypervolume."
                           : "Best feasible value of the first objective in history order.");
      if (pareto)
        page.body << "<p>Last value: <span data-key=\"hypervolume_recomputed\">" << fixed(curve.y.back(), 4)
                  << "</span></p>\n";
      page.body << "</section>\n";
    }
  }

  // Front members with links, reference designs, history.
  auto csv_table = [&](const Csv& c, const std::string& id, bool link_files) {
    page.body << "<table class=\"data sortable\" id=\"" << id << "\"><thead><tr>";
    for (const auto& h : c.header) page.body << "<th>" << esc(h) << "</th>";
    page.body << "</tr></thead><tbody>\n";
    for (const auto& row : c.rows) {
      page.body << "<tr>";
      for (std::size_t i = 0; i < row.size(); ++i) {
        const double v = to_number(row[i]);
        if (link_files && c.header[i] == "design_file")
          page.body << "<td><a href=\"" << esc(row[i]) << "\">" << esc(row[i]) << "</a></td>";
        else if (std::isfinite(v) && row[i].find_first_not_of("-0123456789") != std::string::npos)
          page.body << "<td data-v=\"" << esc(row[i]) << "\">" << fmt(v, 4) << "</td>";
        else
          page.body << "<td>" << esc(row[i]) << "</td>";
      }
      page.body << "</tr>\n";
    }
    page.body << "</tbody></table>\n";
  };
  if (members.ok()) {
    page.body << "<section id=\"members\"><h2>" << (pareto ? "Front members" : "Best design")
              << "</h2>\n<div class=\"scroll\">\n";
    csv_table(members, "members-table", true);
    page.body << "</div>\n</section>\n";
  }
  if (s.contains("reference_designs") && !s["reference_designs"].empty()) {
    page.body << "<section id=\"references\"><h2>Reference designs</h2>\n<table class=\"data\"><thead><tr>"
                 "<th>label</th>";
    for (const auto& l : labels) page.body << "<th>" << esc(l) << "</th>";
    if (pareto) page.body << "<th>dominated by the front</th><th>gap (normalised)</th>";
    page.body << "</tr></thead><tbody>\n";
    for (const auto& ref : s["reference_designs"]) {
      page.body << "<tr><td>" << esc(str(ref, "label")) << "</td>";
      for (const auto& o : objs) page.body << "<td>" << fmt(num(ref, {o.c_str()}), 4) << "</td>";
      if (pareto)
        page.body << "<td>" << esc(str(ref, "dominated_by_front")) << "</td><td>"
                  << fmt(num(ref, {"front_gap_normalised"}), 3) << "</td>";
      page.body << "</tr>\n";
    }
    page.body << "</tbody></table>\n</section>\n";
  }
  if (history.ok()) {
    page.body << "<section id=\"history\"><h2>History</h2>\n<p>" << history.rows.size()
              << " evaluations; click a column heading to sort.</p>\n<div class=\"scroll\">\n";
    csv_table(history, "history-table", false);
    page.body << "</div>\n</section>\n";
  }
  figures_section(page, figure_files(page.dir), {});
}

// ---------------------------------------------------------------------------------------------

constexpr const char* kStyle = R"(
[hidden]{display:none!important}
body{font-family:"DejaVu Sans",sans-serif;margin:0 auto;max-width:1280px;padding:0 24px 48px;color:#111;background:#fff}
h1{font-size:1.5em;margin:20px 0 4px}h2{font-size:1.15em;border-bottom:1px solid #ccc;padding-bottom:3px;margin-top:28px}
header p{margin:2px 0;color:#555}
table{border-collapse:collapse;font-size:0.9em}
table.kv th{text-align:left;font-weight:normal;color:#444;padding:2px 16px 2px 0}
table.kv td{font-variant-numeric:tabular-nums;font-weight:bold;padding:2px 0}
table.data th,table.data td{border:1px solid #ddd;padding:2px 6px;text-align:right}
table.data th{background:#f2f2f2;position:sticky;top:0}
table.sortable th{cursor:pointer}table.sortable th[data-sort=asc]::after{content:" \25B2"}
table.sortable th[data-sort=desc]::after{content:" \25BC"}
.scroll{max-height:520px;overflow:auto;border:1px solid #eee}
figure{margin:8px 0;display:inline-block;vertical-align:top;max-width:100%}
figure svg,figure img{max-width:100%;height:auto;display:block}
figcaption{font-size:0.85em;color:#444;margin-top:2px}
.grid{display:flex;flex-wrap:wrap;gap:12px}
.strip{display:flex;flex-wrap:wrap;gap:12px}
.front-box{position:relative;display:inline-block}
circle.hit{fill:transparent;stroke:none;cursor:pointer}circle.hit:hover{stroke:#000;stroke-width:1.5}
.tip{position:absolute;background:#fff;border:1px solid #888;padding:6px 8px;font-size:0.85em;box-shadow:2px 2px 6px rgba(0,0,0,.25);pointer-events:auto;z-index:2;white-space:nowrap}
.tip b{display:block;margin-bottom:2px}
.bar{display:flex;height:22px;max-width:860px;border:1px solid #888;margin:6px 0}
.bar span{display:block;min-width:1px}
.swatch{display:inline-block;width:10px;height:10px;margin-right:6px;vertical-align:middle}
ul.files{columns:3;font-size:0.85em}ul.files span{color:#777}
pre{font-size:0.8em;background:#f6f6f6;padding:8px;overflow:auto;max-height:320px}
)";

constexpr const char* kScript = R"(
(function(){
"use strict";
function sortKey(td){var v=td.getAttribute("data-v");if(v===null)v=td.textContent.trim();
 var n=Number(v);return v!==""&&isFinite(n)?n:v;}
document.querySelectorAll("table.sortable").forEach(function(t){
 var heads=t.tHead.rows[0].cells;
 Array.prototype.forEach.call(heads,function(th,i){th.addEventListener("click",function(){
  var asc=th.getAttribute("data-sort")!=="asc";
  Array.prototype.forEach.call(heads,function(h){h.removeAttribute("data-sort");});
  th.setAttribute("data-sort",asc?"asc":"desc");
  var body=t.tBodies[0],rows=Array.prototype.slice.call(body.rows);
  rows.sort(function(a,b){var x=sortKey(a.cells[i]),y=sortKey(b.cells[i]);
   var c=typeof x==="number"&&typeof y==="number"?x-y:typeof x==="number"?-1:typeof y==="number"?1:String(x).localeCompare(String(y));
   return asc?c:-c;});
  rows.forEach(function(r){body.appendChild(r);});});});});
var slider=document.getElementById("day-slider");
if(slider){var maps=document.querySelectorAll("#tissue-maps > div");
 var show=function(){var k=Number(slider.value);maps.forEach(function(f,i){f.hidden=i!==k;});
  document.getElementById("day-label").textContent=maps[k].getAttribute("data-day");};
 slider.addEventListener("input",show);show();}
var data=document.getElementById("front-data");
if(data){var tips=JSON.parse(data.textContent),box=document.getElementById("front-tip"),pinned=null;
 var fill=function(c){var t=tips[Number(c.getAttribute("data-tip"))];box.textContent="";
  var b=document.createElement("b");b.textContent=t.title;box.appendChild(b);
  t.lines.forEach(function(l){var d=document.createElement("div");d.textContent=l;box.appendChild(d);});
  if(t.file){var a=document.createElement("a");a.href=t.file;a.textContent=t.file;box.appendChild(a);}
  var host=box.parentNode.getBoundingClientRect(),r=c.getBoundingClientRect();
  box.style.left=(r.right-host.left+6)+"px";box.style.top=(r.top-host.top-6)+"px";box.hidden=false;};
 document.querySelectorAll("circle.hit").forEach(function(c){
  c.addEventListener("mouseenter",function(){if(!pinned)fill(c);});
  c.addEventListener("mouseleave",function(){if(!pinned)box.hidden=true;});
  c.addEventListener("click",function(e){e.stopPropagation();pinned=pinned===c?null:c;fill(c);});});
 document.addEventListener("click",function(e){if(pinned&&!box.contains(e.target)){pinned=null;box.hidden=true;}});
 var m=/^#member-(\d+)$/.exec(location.hash);
 if(m){var c=document.querySelector("circle.hit[data-tip=\""+m[1]+"\"]");if(c){pinned=c;fill(c);}}}
document.body.setAttribute("data-js","ok");
})();
)";

/// The folder's name once committed (a staged folder is ".<name>.partial.<pid>").
std::string final_name(const fs::path& dir) {
  std::string n = dir.filename().string();
  if (n.empty()) n = dir.parent_path().filename().string();
  const auto at = n.rfind(".partial.");
  if (!n.empty() && n[0] == '.' && at != std::string::npos) n = n.substr(1, at - 1);
  return n;
}

}  // namespace

std::string render_report(const fs::path& run_dir) {
  Page page;
  page.dir = run_dir;
  const fs::path manifest = run_dir / "manifest.json";
  if (!fs::exists(manifest))
    throw core::InputError(run_dir.string(), "", "", "not a run folder: manifest.json missing");
  try {
    page.manifest = json::parse(read_file(manifest));
  } catch (const json::exception& e) {
    throw core::InputError(manifest.string(), "", "", std::string("unreadable manifest: ") + e.what());
  }
  page.subcommand = str(page.manifest, "subcommand");
  std::string subject;
  if (page.subcommand == "generate") {
    subject = read_json(run_dir / "summary.json").value("design", "");
    generate_page(page);
  } else if (page.subcommand == "stress") {
    subject = read_json(run_dir / "stress.json").value("design", "");
    stress_page(page);
  } else if (page.subcommand == "evaluate") {
    subject = read_json(run_dir / "evaluation.json").value("design", "");
    evaluate_page(page);
  } else if (page.subcommand == "pareto" || page.subcommand == "search") {
    subject = read_json(run_dir / "summary.json").value("study", "");
    study_page(page);
  } else {
    inputs_section(page, json());
    figures_section(page, figure_files(run_dir), {});
  }
  files_section(page);
  const std::string title = "fgscaffold " + page.subcommand + (subject.empty() ? "" : ": " + subject);
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       << "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src data:; "
          "style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" << esc(title)
       << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body data-subcommand=\"" << esc(page.subcommand)
       << "\">\n<header><h1>" << esc(title) << "</h1>\n<p>Run folder <code>" << esc(final_name(run_dir))
       << "</code>, fgscaffold " << esc(str(page.manifest, "version"))
       << ". Built from the folder's files by <code>fgscaffold report</code>.</p></header>\n"
       << page.body.str() << "<script>" << kScript << "</script>\n</body>\n</html>\n";
  return html.str();
}

fs::path write_report(const fs::path& run_dir) {
  const fs::path out = run_dir / "report.html";
  write_file_atomic(out, render_report(run_dir));
  return out;
}

std::string write_report_or_error(const fs::path& run_dir) noexcept {
  try {
    write_report(run_dir);
    return "";
  } catch (const std::exception& e) {
    return std::string("report.html not written: ") + e.what();
  } catch (...) {
    return "report.html not written";
  }
}

}  // namespace fgs::io
