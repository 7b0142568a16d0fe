// report.html of every subcommand's run folder, opened in a real browser: small run folders are made
// by the fgscaffold executable (generate, stress, evaluate on a tiny design and defect) or by
// study::run_study with a cheap stand-in evaluator (pareto, search); each report is rendered by headless
// Chromium with the network blocked, to a screenshot and the DOM after its script ran. Checked: no
// console message (errors, uncaught exceptions), the script ran to its end, one <figure> per figure
// file of the folder, the key numbers as text, the screenshot is not blank. The browser tests are
// skipped only when no chromium is installed.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "io/csv.hpp"
#include "io/report.hpp"
#include "io/run_folder.hpp"
#include "io/study_io.hpp"
#include "plot/format.hpp"
#include "search/cache.hpp"
#include "study/run.hpp"

namespace fs = std::filesystem;
using namespace fgs;
using nlohmann::json;

namespace {

const fs::path kData = fs::path(FGS_SOURCE_DIR) / "tests" / "plot" / "data";

/// This test's own folder (ctest -j runs the tests of this file as concurrent processes).
fs::path scratch() {
  const fs::path p = fs::path(FGS_BINARY_DIR) / "test_report_scratch" /
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  fs::create_directories(p);
  return fs::absolute(p);
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int run_cli(const std::string& args) {
  const std::string cmd = std::string(FGS_EXE) + " " + args + " --quiet 2>" + (scratch() / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The chromium executable on PATH (or $FGS_CHROMIUM), empty if there is none.
std::string chromium() {
  if (const char* env = std::getenv("FGS_CHROMIUM"); env && *env) return env;
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');)
    for (const char* name : {"chromium", "chromium-browser"}) {
      const fs::path p = fs::path(dir) / name;
      if (!dir.empty() && fs::exists(p) && ::access(p.c_str(), X_OK) == 0) return p.string();
    }
  return "";
}

struct Browser {
  std::string dom, log;
  plot::Raster shot;
};

/// Render `page` (a file, plus an optional #fragment) headless: DOM after the scripts, the browser's
/// log and a 1280 x 2000 screenshot. Name resolution maps every host to nothing: no network.
Browser open_in_browser(const fs::path& page, const std::string& fragment = "") {
  const fs::path dir = scratch();
  const fs::path shot = dir / "screenshot.png", dom = dir / "dom.html", log = dir / "browser.log";
  fs::remove(shot);
  const std::string cmd = "timeout 120 " + chromium() +
                          " --headless --no-sandbox --disable-gpu --no-first-run --disable-extensions"
                          " --disable-dev-shm-usage --host-resolver-rules='MAP * ~NOTFOUND'"
                          " --enable-logging=stderr --v=0 --user-data-dir=" + (dir / "profile").string() +
                          " --window-size=1280,2000 --hide-scrollbars --screenshot=" + shot.string() +
                          " --dump-dom 'file://" + fs::absolute(page).string() + fragment + "' >" +
                          dom.string() + " 2>" + log.string();
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << "\n" << read(log);
  Browser b{read(dom), read(log), {}};
  EXPECT_TRUE(fs::exists(shot)) << read(log);
  if (fs::exists(shot)) b.shot = plot::read_png(read(shot));
  return b;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++n;
  return n;
}

/// The text of the element carrying data-key="key" (empty if none).
std::string key_text(const std::string& html, const std::string& key) {
  const std::string tag = "data-key=\"" + key + "\">";
  const auto at = html.find(tag);
  if (at == std::string::npos) return "";
  const auto begin = at + tag.size();
  return html.substr(begin, html.find('<', begin) - begin);
}

/// Figure stems of a run folder (files .png/.svg/.pdf sharing a name are one figure).
std::set<std::string> figure_stems(const fs::path& dir) {
  std::set<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (e.is_regular_file() && (ext == ".png" || ext == ".svg" || ext == ".pdf")) stems.insert(e.path().stem().string());
  }
  return stems;
}

/// Checks every report must pass without a browser: self-contained, one figure per figure file.
void check_page_text(const fs::path& dir) {
  const std::string html = read(dir / "report.html");
  ASSERT_FALSE(html.empty()) << dir;
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  // Nothing fetched: no remote URL (SVG namespace names are not fetched), no external script, style
  // sheet or image.
  for (const char* remote : {"src=\"http", "href=\"http", "url(http", "@import", "//fonts."})
    EXPECT_EQ(html.find(remote), std::string::npos) << remote;
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(count(html, "<img "), count(html, "<img alt=\"") );
  EXPECT_EQ(count(html, "src=\""), count(html, "src=\"data:image/png;base64,"));
  for (const auto& stem : figure_stems(dir))
    EXPECT_EQ(count(html, "class=\"run-figure\" data-file=\"" + stem + "\""), 1) << stem;
  EXPECT_EQ(count(html, "class=\"run-figure\""), int(figure_stems(dir).size()));
}

/// The browser checks: clean console, script finished, figures in the DOM, a picture on screen.
Browser check_in_browser(const fs::path& dir, int report_figures, const std::string& fragment = "") {
  Browser b = open_in_browser(dir / "report.html", fragment);
  EXPECT_EQ(b.log.find(":CONSOLE"), std::string::npos) << b.log;
  EXPECT_EQ(b.log.find("Uncaught"), std::string::npos) << b.log;
  EXPECT_NE(b.dom.find("data-js=\"ok\""), std::string::npos) << "the page's script did not finish";
  EXPECT_EQ(count(b.dom, "class=\"run-figure\""), int(figure_stems(dir).size()));
  EXPECT_EQ(count(b.dom, "class=\"report-figure\""), report_figures);
  EXPECT_EQ(b.shot.width, 1280);
  EXPECT_EQ(b.shot.height, 2000);
  long ink = 0, colour = 0;
  for (const auto& p : b.shot.pixels) {
    ink += !(p == plot::Rgb{255, 255, 255});
    colour += std::max({p.r, p.g, p.b}) - std::min({p.r, p.g, p.b}) > 60;
  }
  const long total = long(b.shot.pixels.size());
  EXPECT_GT(ink, total / 50) << "screenshot nearly blank";
  EXPECT_GT(colour, 2000) << "no coloured figure on the screenshot";
  return b;
}

#define REQUIRE_CHROMIUM() \
  if (chromium().empty()) GTEST_SKIP() << "chromium not installed (Debian package chromium)"

/// Cheap analytic stand-in for the evaluator: larger pores give more ingrowth and more stress.
evaluate::Evaluation stand_in(const porosity::ClosureResult& c, const evaluate::Fidelity& f) {
  const geometry::Design& d = c.design;
  evaluate::Evaluation e;
  e.horizon_days = f.horizon_days;
  const double a = d.profile.axial.start, b = d.profile.axial.end, r = d.profile.radial.end;
  const double final = 40 * std::sqrt(0.5 * (a + b) * r) * f.horizon_days / 150.0;
  for (int day = 0; day <= f.horizon_days; ++day) e.ingrowth_percent.push_back(final * day / std::max(1, f.horizon_days));
  e.immature_percent.assign(f.horizon_days + 1, 0.0);
  e.peak_von_mises_MPa = 40 + 25 * (a + b) * r * r;
  e.p99_von_mises_MPa = 0.6 * e.peak_von_mises_MPa;
  e.p999_von_mises_MPa = 0.8 * e.peak_von_mises_MPa;
  e.porosity_target = d.closure.target_porosity;
  e.porosity_model = d.closure.target_porosity;
  return e;
}

/// A small study run folder, run and written as the CLI does (cache beside it, report hook).
fs::path study_run(bool pareto) {
  study::Study s = io::load_study((fs::path(FGS_SOURCE_DIR) / "designs/studies/femur_axial_radial.toml").string());
  s.references.resize(2);
  s.closure_panels = 16;
  s.pareto.anchor_search.max_evaluations = 8;
  s.pareto.sweep_search.max_evaluations = 8;
  s.pareto.subproblems = 6;
  s.search.max_evaluations = 24;
  s.final_fidelity.reset();
  if (pareto) {  // multi-fidelity: the front and the references again at 150 days
    study::Fidelity full;
    full.fidelity.horizon_days = 150;
    s.final_fidelity = full;
  }
  const fs::path out = scratch() / "run";
  fs::remove_all(out);
  fs::remove(out.string() + ".cache");
  search::FileCache cache(out.string() + ".cache");
  study::RunOptions o;
  o.pareto = pareto;
  o.threads = 2;
  const study::StudyResult r = study::run_study(s, stand_in, cache, o);
  io::StudyRunFolder folder{out, out.string() + ".cache", pareto ? "pareto" : "search", 2};
  folder.before_commit = [](const fs::path& staged) { io::write_report(staged); };
  io::write_study_run(s, r, folder);
  return out;
}

}  // namespace

TEST(Report, Generate) {
  const fs::path out = scratch() / "run";
  fs::remove_all(out);
  ASSERT_EQ(run_cli("generate " + (kData / "tiny.toml").string() + " --voxel-mm 0.2 --no-stl --no-vti --out " +
                    out.string()),
            0)
      << read(scratch() / "stderr.txt");
  check_page_text(out);
  const std::string html = read(out / "report.html");
  const json summary = json::parse(read(out / "summary.json"));
  EXPECT_NEAR(std::stod(key_text(html, "porosity.voxel")), summary["voxels"]["porosity"].get<double>(), 1e-4);
  EXPECT_NEAR(std::stod(key_text(html, "closure.value")), summary["closure"]["value"].get<double>(), 1e-3);
  EXPECT_EQ(key_text(html, "input.design_file"), (kData / "tiny.toml").string());
  EXPECT_EQ(key_text(html, "version"), FGS_VERSION);
  for (const char* f : {"section_xz_mid", "section_xy_top", "section_xy_mid", "profile_z", "profile_r"})
    EXPECT_NE(html.find("data-file=\"" + std::string(f) + "\""), std::string::npos) << f;
  // Inline SVG figures carry their labels as text, with ids unique across the page.
  EXPECT_NE(html.find(">pore size [mm]</text>"), std::string::npos);
  std::set<std::string> ids;
  const std::regex id_re("id=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), id_re); it != std::sregex_iterator(); ++it)
    EXPECT_TRUE(ids.insert((*it)[1]).second) << "duplicate id " << (*it)[1];
  REQUIRE_CHROMIUM();
  const Browser b = check_in_browser(out, 0);
  EXPECT_NE(b.dom.find(key_text(html, "porosity.voxel")), std::string::npos);
}

TEST(Report, Stress) {
  const fs::path out = scratch() / "run";
  fs::remove_all(out);
  ASSERT_EQ(run_cli("stress " + (kData / "tiny.toml").string() + " --defect " + (kData / "tiny_defect.toml").string() +
                    " --no-vti --out " + out.string()),
            0)
      << read(scratch() / "stderr.txt");
  check_page_text(out);
  const std::string html = read(out / "report.html");
  const json stress = json::parse(read(out / "stress.json"));
  EXPECT_NEAR(std::stod(key_text(html, "max_MPa")), stress["scaffold_von_mises"]["max_MPa"].get<double>(), 0.051);
  EXPECT_NEAR(std::stod(key_text(html, "p99_MPa")), stress["scaffold_von_mises"]["p99_MPa"].get<double>(), 0.051);
  EXPECT_EQ(key_text(html, "peak_quadrant"), stress["scaffold_von_mises"]["peak_quadrant"].get<std::string>());
  EXPECT_EQ(figure_stems(out), (std::set<std::string>{"stress_xz", "stress_yz"}));
  REQUIRE_CHROMIUM();
  const Browser b = check_in_browser(out, 0);
  EXPECT_NE(b.dom.find(">" + key_text(html, "max_MPa") + "<"), std::string::npos);
}

TEST(Report, Evaluate) {
  const fs::path out = scratch() / "run";
  fs::remove_all(out);
  ASSERT_EQ(run_cli("evaluate " + (kData / "tiny.toml").string() + " --defect " +
                    (kData / "tiny_defect.toml").string() +
                    " --days 9 --element-mm 1.0 --snapshot-days 0 5 9 --checkpoint-every 0 --out " + out.string()),
            0)
      << read(scratch() / "stderr.txt");
  check_page_text(out);
  const std::string html = read(out / "report.html");
  const json e = json::parse(read(out / "evaluation.json"));
  EXPECT_NEAR(std::stod(key_text(html, "ingrowth_day9")), e["ingrowth"].back()["ingrowth_percent_mean"].get<double>(),
              0.006);
  for (const char* section : {"id=\"ingrowth-vs-paper\"", "id=\"tissue-maps\"", "id=\"stimulus-bands\"",
                              "id=\"time-split\"", "paper: axial Type 2"})
    EXPECT_NE(html.find(section), std::string::npos) << section;
  EXPECT_GT(e["ingrowth"].back()["ingrowth_percent_mean"].get<double>(), 0.0);  // a number worth checking
  for (const char* f : {"tissue_xz_day000", "tissue_xz_day005", "tissue_xz_day009", "ingrowth"})
    EXPECT_TRUE(figure_stems(out).count(f)) << f;
  REQUIRE_CHROMIUM();
  const Browser b = check_in_browser(out, 2);
  // The slider shows one tissue map (the last day) and hides the other two.
  EXPECT_EQ(count(b.dom, "data-day=\""), 3);
  EXPECT_EQ(count(b.dom, "data-day=\"9\">"), 1);
  EXPECT_EQ(count(b.dom, "\" hidden=\"\""), 2);
  EXPECT_NE(b.dom.find("<output id=\"day-label\">9</output>"), std::string::npos);
}

TEST(Report, Pareto) {
  const fs::path out = study_run(true);
  check_page_text(out);
  const std::string html = read(out / "report.html");
  const json summary = json::parse(read(out / "summary.json"));
  EXPECT_NEAR(std::stod(key_text(html, "hypervolume")), summary["hypervolume"].get<double>(), 6e-5);
  // The hypervolume curve recomputed from history.csv ends at the run's own value.
  EXPECT_NEAR(std::stod(key_text(html, "hypervolume_recomputed")), summary["hypervolume"].get<double>(), 6e-5);
  const auto members = io::parse_csv(io::read_file(out / "pareto.csv"));
  const std::size_t front = members.size() - 1;
  ASSERT_GE(front, 2u);
  // One hover target per front member and per reference design point (search and final fidelity).
  EXPECT_EQ(count(html, "class=\"hit\""), int(front + 4));
  EXPECT_NE(html.find("front members at the final fidelity"), std::string::npos);
  const auto history = io::parse_csv(io::read_file(out / "history.csv"));
  EXPECT_EQ(count(html.substr(html.find("id=\"history-table\"")), "<tr>"), int(history.size()));
  REQUIRE_CHROMIUM();
  check_in_browser(out, 2);
  // Deep link to member 1: its box opens with its variables, objectives and design file link.
  const Browser b = open_in_browser(out / "report.html", "#member-1");
  const auto tip = b.dom.find("id=\"front-tip\"");
  ASSERT_NE(tip, std::string::npos);
  const std::string box = b.dom.substr(tip, b.dom.find("id=\"front-data\"", tip) - tip);
  const std::string open_tag = box.substr(0, box.find('>'));
  EXPECT_EQ(open_tag.find("hidden"), std::string::npos) << open_tag;
  EXPECT_NE(box.find("front member 1"), std::string::npos) << box;
  EXPECT_NE(box.find("profile.axial.pore_start_mm = "), std::string::npos) << box;
  EXPECT_NE(box.find("ingrowth [%] = "), std::string::npos) << box;
  EXPECT_NE(box.find("href=\"designs/front_01.toml\""), std::string::npos) << box;
  EXPECT_TRUE(fs::exists(out / "designs/front_01.toml"));
}

TEST(Report, Search) {
  const fs::path out = study_run(false);
  check_page_text(out);
  const std::string html = read(out / "report.html");
  EXPECT_NE(html.find("id=\"history-table\""), std::string::npos);
  EXPECT_NE(html.find("href=\"designs/best_00.toml\""), std::string::npos);
  REQUIRE_CHROMIUM();
  check_in_browser(out, 2);
}

TEST(Report, CommandRebuildsThePageAndRejectsOtherFolders) {
  const fs::path out = scratch() / "run";
  fs::remove_all(out);
  ASSERT_EQ(run_cli("generate " + (kData / "tiny.toml").string() + " --voxel-mm 0.25 --no-stl --no-vti --out " +
                    out.string()),
            0);
  const std::string first = read(out / "report.html");
  fs::remove(out / "report.html");
  ASSERT_EQ(run_cli("report " + out.string()), 0) << read(scratch() / "stderr.txt");
  EXPECT_EQ(read(out / "report.html"), first);
  const fs::path empty = scratch() / "not-a-run";
  fs::create_directories(empty);
  EXPECT_EQ(run_cli("report " + empty.string()), 2);
  EXPECT_NE(read(scratch() / "stderr.txt").find("manifest.json"), std::string::npos);
  EXPECT_EQ(run_cli("report " + (scratch() / "missing").string()), 2);
  EXPECT_FALSE(fs::exists(empty / "report.html"));
}

TEST(Report, EvaluatePutsThePapersValuesBesideAPaperDesign) {
  // A hand-made evaluate folder of axial Type 2 over 60 days: the table compares days 30 and 60.
  const fs::path dir = scratch() / "axial_type2-evaluate";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "manifest.json") << json{{"subcommand", "evaluate"}, {"version", "0.0.0"}, {"seed", 1},
                                               {"inputs", {{"design", "designs/axial_type2.toml"}}}}.dump();
  std::ofstream(dir / "evaluation.json") << json{{"design", "axial_type2"}, {"replicates", 1},
                                                 {"ingrowth", {{{"day", 60}, {"ingrowth_percent_mean", 20.5}}}},
                                                 {"timing_s", {{"fe", 2.0}, {"abm", 1.0}, {"setup", 0.5}}}}.dump();
  io::CsvWriter ts({"day", "replicate", "ingrowth_percent", "immature_percent", "fe_update"});
  for (int d = 0; d <= 60; ++d)
    ts.add_row({std::int64_t(d), std::int64_t(0), 20.5 * d / 60.0, 0.0, std::int64_t(0)});
  std::ofstream(dir / "timeseries.csv") << ts.str();
  const std::string html = io::render_report(dir);
  const auto table = html.find("id=\"paper-comparison\"");
  ASSERT_NE(table, std::string::npos);
  const std::string rows = html.substr(table, html.find("</table>", table) - table);
  EXPECT_NE(rows.find("<tr><td>30</td><td>10.2</td><td>3.5</td><td>6.8</td></tr>"), std::string::npos) << rows;
  EXPECT_NE(rows.find("<tr><td>60</td><td>20.5</td><td>21.0</td><td>-0.5</td></tr>"), std::string::npos) << rows;
  EXPECT_NE(html.find("paper: axial Type 2 (this design)"), std::string::npos);
  EXPECT_NE(html.find("No FE update"), std::string::npos);
  EXPECT_THROW(io::render_report(scratch() / "nothing-here"), core::InputError);
}
