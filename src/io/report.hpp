#pragma once
/// report.html: one self-contained page per run folder (inline SVG and PNG data URIs, inline CSS and
/// a few lines of inline JS; nothing fetched) built from the run folder's own files only, so that a
/// finished run folder can be re-reported at any time (`fgscaffold report RUN_DIR`).
///
/// Every page shows the run's inputs (manifest.json: design, defect, fidelity, seed, version), its
/// key numbers and every figure file of the folder. Per subcommand it adds:
///   evaluate  ingrowth beside the paper's points (results/paper/README.md), a tissue-map slider
///             over the reported days, stimulus bands at the FE updates, the time split
///   stress    the paper's peak stress of the same design, where it is one of the paper's six
///   pareto / search  the front with the reference designs (hover a point: variables, objectives,
///             link to its design file), hypervolume (pareto) or best value (search) against
///             evaluations, the front members and the sortable history table
#include <filesystem>
#include <string>

namespace fgs::io {

/// The report page of the run folder `run_dir` (staged or committed). Reads manifest.json and what
/// the subcommand wrote; files a run did not write are left out of the page. Throws
/// core::InputError if `run_dir` has no readable manifest.json.
std::string render_report(const std::filesystem::path& run_dir);

/// Write render_report(run_dir) to run_dir/report.html (atomically) and return that path.
std::filesystem::path write_report(const std::filesystem::path& run_dir);

/// write_report() for the subcommands, just before they commit: a page that cannot be built must not
/// cost a finished run its results, so the error comes back as text (empty on success).
std::string write_report_or_error(const std::filesystem::path& run_dir) noexcept;

}  // namespace fgs::io
