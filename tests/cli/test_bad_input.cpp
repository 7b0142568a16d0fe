// The bad-input suite: design, defect and study files and command-line flags, each broken in one way.
// Every case must end with exit status 2, exactly one line on stderr ("error: ...") that holds the
// fragments of the case (the file, the key, the value, the rule), and nothing written: no run
// folder, no staging folder, no cache, no checkpoint, no lock file, no new file next to the inputs.
//
// A case edits a base file (the small design below, the shipped defect, the shipped axial study) by
// exact text replacement, then runs one subcommand on it. Placeholders in commands and fragments:
// {design} {defect} {study} the edited files, {dir} the case's folder, {out} its --out.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const char* kDesign = R"(schema_version = 1
name = "small"

[envelope]
diameter_mm = 12.0
height_mm = 10.0

[lattice]
type = "cubic_square"
grading = "strut"
cell_mm = 2.0

[profile]
family = "axial"

[profile.axial]
mode = "symmetric"
shape = "cosine"
pore_start_mm = 0.7
pore_end_mm = 1.3

[closure]
variable = "cell_size"
)";

using Edits = std::vector<std::pair<std::string, std::string>>;

struct BadCase {
  std::string name;
  Edits design, defect, study;  // replacements (from must occur exactly once)
  std::string command;           // subcommand and arguments; --out {out} --quiet are appended
  std::vector<std::string> expect;
  std::function<void(const fs::path& dir)> setup = {};
};

// Commands: a design case runs generate, a defect case stress at 2 mm elements (cheap if it ever
// got that far), a study case pareto.
const std::string kGen = "generate {design}";
const std::string kStress = "stress {design} --defect {defect} --element-mm 2.0";
const std::string kPareto = "pareto {study}";
const std::string kEval = "evaluate {design} --defect {defect} --element-mm 2.0 --days 6";

std::vector<BadCase> cases() {
  const std::string piecewise_from = "shape = \"cosine\"\npore_start_mm = 0.7\npore_end_mm = 1.3";
  auto piecewise = [&](const std::string& s, const std::string& pores) {
    return Edits{{piecewise_from, "shape = \"piecewise\"\ns = " + s + "\npore_mm = " + pores}};
  };
  const std::string study_seeds = "first_fe_update_day = 6\nseeds = [1]";
  const std::string exponent_bounds = "lower = 0.5\nupper = 3.0";
  return {
      // ---------------------------------------------------------------- design files
      {"DesignWrongType", {{"cell_mm = 2.0", "cell_mm = \"2.0\""}}, {}, {}, kGen,
       {"{design}", "lattice.cell_mm", "\"2.0\"", "must be a number"}},
      {"DesignNegative", {{"diameter_mm = 12.0", "diameter_mm = -12.0"}}, {}, {}, kGen,
       {"{design}", "envelope.diameter_mm", "-12", "must be"}},
      {"DesignUnknownRootKey", {{"name = \"small\"\n", "name = \"small\"\ncolour = \"red\"\n"}}, {}, {}, kGen,
       {"{design}", "'colour'", "\"red\"", "unknown key"}},
      {"DesignUnknownKeyTypo", {{"cell_mm = 2.0", "cell_mm = 2.0\ncel_mm = 2.0"}}, {}, {}, kGen,
       {"{design}", "lattice.cel_mm", "unknown key"}},
      {"DesignMissingTable", {{"[closure]\nvariable = \"cell_size\"\n", ""}}, {}, {}, kGen,
       {"{design}", "'closure'", "is required"}},
      {"DesignNan", {{"variable = \"cell_size\"\n", "variable = \"cell_size\"\ntarget_porosity = nan\n"}}, {}, {}, kGen,
       {"{design}", "closure.target_porosity", "nan", "must be a finite number"}},
      {"DesignInf", {{"height_mm = 10.0", "height_mm = inf"}}, {}, {}, kGen,
       {"{design}", "envelope.height_mm", "inf", "must be a finite number"}},
      {"DesignBadLatticeName", {{"type = \"cubic_square\"", "type = \"honeycomb\""}}, {}, {}, kGen,
       {"{design}", "lattice.type", "honeycomb", "must be one of: cubic_square"}},
      {"DesignBadShapeName", {{"shape = \"cosine\"", "shape = \"sine\""}}, {}, {}, kGen,
       {"{design}", "profile.axial.shape", "sine", "must be one of"}},
      {"DesignSchemaNewer", {{"schema_version = 1", "schema_version = 2"}}, {}, {}, kGen,
       {"{design}", "schema_version", "2", "unsupported schema version"}},
      {"DesignSchemaZero", {{"schema_version = 1", "schema_version = 0"}}, {}, {}, kGen,
       {"{design}", "schema_version", "= 0", "unsupported schema version"}},
      {"DesignSchemaMissing", {{"schema_version = 1\n", ""}}, {}, {}, kGen,
       {"{design}", "schema_version", "is required"}},
      {"DesignSchemaString", {{"schema_version = 1", "schema_version = \"1\""}}, {}, {}, kGen,
       {"{design}", "schema_version", "must be an integer"}},
      {"DesignDuplicateKey", {{"cell_mm = 2.0", "cell_mm = 2.0\ncell_mm = 2.5"}}, {}, {}, kGen,
       {"{design}", "malformed TOML at line 12", "cell_mm"}},
      {"DesignDuplicateTable", {{"[closure]", "[lattice]\ntype = \"gyroid\"\n[closure]"}}, {}, {}, kGen,
       {"{design}", "malformed TOML", "lattice"}},
      {"DesignSyntaxError", {{"cell_mm = 2.0", "cell_mm = "}}, {}, {}, kGen,
       {"{design}", "malformed TOML at line 11"}},
      {"DesignHugeInteger", {{"schema_version = 1", "schema_version = 99999999999999999999"}}, {}, {}, kGen,
       {"{design}", "malformed TOML", "99999999999999999999", "64 bits"}},
      {"DesignEmptyArrays", piecewise("[]", "[]"), {}, {}, kGen,
       {"{design}", "profile.axial.s", "0 entries", "between 2 and 1000 entries"}},
      {"DesignArrayLengthsDiffer", piecewise("[0.0, 0.5, 1.0]", "[0.7, 1.3]"), {}, {}, kGen,
       {"{design}", "profile.axial.pore_mm", "2 values"}},
      {"DesignArrayNotIncreasing", piecewise("[0.0, 0.7, 0.5, 1.0]", "[0.7, 1.0, 1.1, 1.3]"), {}, {}, kGen,
       {"{design}", "profile.axial.s", "0.5", "strictly increasing"}},
      {"DesignArrayElementType", piecewise("[0.0, \"half\", 1.0]", "[0.7, 1.0, 1.3]"), {}, {}, kGen,
       {"{design}", "profile.axial.s[1]", "\"half\"", "must be a number"}},
      {"DesignArrayElementRange", piecewise("[0.0, 1.5]", "[0.7, 1.3]"), {}, {}, kGen,
       {"{design}", "profile.axial.s", "1.5", "must start at 0 and end at 1"}},
      {"DesignKeyOfAnotherShape", {{"pore_end_mm = 1.3", "pore_end_mm = 1.3\nexponent = 2.0"}}, {}, {}, kGen,
       {"{design}", "profile.axial.exponent", "only used with shape = \"power\""}},
      {"DesignKeyOfAnotherFamily", {{"family = \"axial\"", "family = \"axial\"\npore_mm = 1.0"}}, {}, {}, kGen,
       {"{design}", "profile.pore_mm", "only used with family = \"uniform\""}},
      {"DesignMissingProfileTable", {{"[profile.axial]\nmode = \"symmetric\"\n" + piecewise_from + "\n", ""}}, {}, {}, kGen,
       {"{design}", "profile.axial", "is required"}},
      {"DesignPorosityAboveOne", {{"variable = \"cell_size\"\n", "variable = \"cell_size\"\ntarget_porosity = 1.5\n"}}, {}, {}, kGen,
       {"{design}", "closure.target_porosity", "1.5", "must be in (0, 1)"}},
      {"DesignTableAsValue", {{"[envelope]\ndiameter_mm = 12.0\nheight_mm = 10.0\n", ""}, {"name = \"small\"\n", "name = \"small\"\nenvelope = 5\n"}}, {}, {}, kGen,
       {"{design}", "'envelope'", "5", "must be a table"}},
      {"DesignInlineTableForString", {{"type = \"cubic_square\"", "type = { name = \"cubic_square\" }"}}, {}, {}, kGen,
       {"{design}", "lattice.type", "<table>", "must be a string"}},
      {"DesignBoolForNumber", {{"height_mm = 10.0", "height_mm = true"}}, {}, {}, kGen,
       {"{design}", "envelope.height_mm", "true", "must be a number"}},
      {"DesignDateForNumber", {{"cell_mm = 2.0", "cell_mm = 1979-05-27"}}, {}, {}, kGen,
       {"{design}", "lattice.cell_mm", "<date/time>", "must be a number"}},
      {"DesignInnerDiameterTooLarge", {{"height_mm = 10.0", "height_mm = 10.0\ninner_diameter_mm = 14.0"}}, {}, {}, kGen,
       {"{design}", "envelope.inner_diameter_mm", "14"}},
      {"DesignInfeasiblePores", {{"pore_start_mm = 0.7", "pore_start_mm = 0.2"}}, {}, {}, kGen,
       {"{design}", "min_pore_mm", "infeasible"}},
      {"DesignInvalidUtf8", {{"name = \"small\"", "name = \"sm\xff\xfe" "all\""}}, {}, {}, kGen,
       {"{design}", "malformed TOML at line 2", "utf-8"}},
      {"DesignNewlineInValue", {{"type = \"cubic_square\"", "type = \"cubic\\nsquare\""}}, {}, {}, kGen,
       {"{design}", "lattice.type", "cubic\\nsquare", "must be one of"}},
      {"DesignNewlineInKey", {{"name = \"small\"\n", "name = \"small\"\n\"two\\nlines\" = 1\n"}}, {}, {}, kGen,
       {"{design}", "two\\nlines", "unknown key"}},
      {"DesignHugeString", {{"type = \"cubic_square\"", "type = \"" + std::string(100000, 'x') + "\""}}, {}, {}, kGen,
       {"{design}", "lattice.type", "xxx...", "must be one of"}},
      {"DesignNameLeavesTheRunFolder", {{"name = \"small\"", "name = \"../../escaped\""}}, {}, {}, kGen,
       {"{design}", "'name'", "../../escaped", "must be a file name"}},
      {"DesignEmptyFile", {{kDesign, ""}}, {}, {}, kGen, {"{design}", "schema_version", "is required"}},
      {"DesignMissingFile", {}, {}, {}, "generate {dir}/missing.toml", {"{dir}/missing.toml", "file not found"}},
      {"DesignIsAFolder", {}, {}, {}, "generate {dir}/a_folder", {"{dir}/a_folder", "is a folder"},
       [](const fs::path& dir) { fs::create_directories(dir / "a_folder"); }},
      {"DesignDanglingLink", {}, {}, {}, "generate {dir}/link.toml", {"{dir}/link.toml", "file not found"},
       [](const fs::path& dir) { fs::create_symlink(dir / "nowhere.toml", dir / "link.toml"); }},
      {"DesignIsAPipe", {}, {}, {}, "generate {dir}/pipe.toml", {"{dir}/pipe.toml", "not a regular file"},
       [](const fs::path& dir) { ::mkfifo((dir / "pipe.toml").c_str(), 0644); }},
      {"DesignTooManyVoxels", {{"diameter_mm = 12.0", "diameter_mm = 900.0"}, {"height_mm = 10.0", "height_mm = 900.0"}}, {}, {},
       kGen + " --max-memory-gb 8", {"{design}", "envelope.", "900", "needs about", "GB of memory", "--max-memory-gb"}},
      {"DesignUnreadable", {}, {}, {}, "generate {design}", {"{design}", "cannot be"},
       [](const fs::path& dir) { ::chmod((dir / "design.toml").c_str(), 0); }},

      // ---------------------------------------------------------------- defect files
      {"DefectMissingKey", {}, {{"[defect]\nlength_mm = 30.0", "[defect]"}}, {}, kStress,
       {"{defect}", "defect.length_mm", "is required"}},
      {"DefectIntegerAsFloat", {}, {{"fe_factor = 5 ", "fe_factor = 5.5 "}}, {}, kStress,
       {"{defect}", "mesh.fe_factor", "5.5", "must be an integer"}},
      {"DefectFactorNotADivisor", {}, {{"fe_factor = 5 ", "fe_factor = 3 "}}, {}, kStress,
       {"{defect}", "mesh.fe_factor", "3", "divide mesh.grid_multiple"}},
      {"DefectHugeInteger", {}, {{"grid_multiple = 20 ", "grid_multiple = 9223372036854775807 "}}, {}, kStress,
       {"{defect}", "mesh.grid_multiple", "9223372036854775807", "must be in [1, 1024]"}},
      {"DefectIntegerOverflow", {}, {{"count_per_segment = 2", "count_per_segment = 99999999999999999999"}}, {}, kStress,
       {"{defect}", "malformed TOML", "64 bits"}},
      {"DefectArrayTooShort", {}, {{"moment_axis = [-1.0, 0.0]", "moment_axis = [-1.0]"}}, {}, kStress,
       {"{defect}", "load.moment_axis", "1 entries", "must have 2 entries"}},
      {"DefectZeroDirection", {}, {{"moment_axis = [-1.0, 0.0]", "moment_axis = [0.0, 0.0]"}}, {}, kStress,
       {"{defect}", "load.moment_axis", "non-zero direction"}},
      {"DefectScrewCountMismatch", {}, {{"positions_mm = [4.0, 11.0]", "positions_mm = [4.0]"}}, {}, kStress,
       {"{defect}", "screws.positions_mm", "count_per_segment entries"}},
      {"DefectEmptyArray", {}, {{"positions_mm = [4.0, 11.0]", "positions_mm = []"}}, {}, kStress,
       {"{defect}", "screws.positions_mm", "count_per_segment entries"}},
      {"DefectPoissonHalf", {}, {{"poisson = 0.305", "poisson = 0.5"}}, {}, kStress,
       {"{defect}", "materials.steel.poisson", "0.5", "must be in [0, 0.5)"}},
      {"DefectMissingMaterial", {}, {{"[materials.steel]           # 316L plate and screws, linear elastic\nyoungs_MPa = 200000.0\npoisson = 0.305\n", ""}}, {}, kStress,
       {"{defect}", "materials.steel", "is required"}},
      {"DefectPartialFluidKeys", {}, {{"youngs_MPa = 104000.0", "youngs_MPa = 104000.0\nporosity = 0.1"}}, {}, kStress,
       {"{defect}", "materials.titanium.permeability_m4_per_Ns", "is required"}},
      {"DefectNanLoad", {}, {{"axial_N = 1372.0", "axial_N = nan"}}, {}, kStress,
       {"{defect}", "load.axial_N", "nan"}},
      {"DefectNegativeLoad", {}, {{"axial_N = 1372.0", "axial_N = -1372.0"}}, {}, kStress,
       {"{defect}", "load.axial_N", "-1372", "must be >= 0"}},
      {"DefectStringForBool", {}, {{"marrow = true ", "marrow = \"yes\" "}}, {}, kStress,
       {"{defect}", "bone.marrow", "\"yes\"", "must be true or false"}},
      {"DefectCellSpacingZero", {}, {{"seed_layer_spacing = 3", "seed_layer_spacing = 0"}}, {}, kEval,
       {"{defect}", "cells.seed_layer_spacing", "0", "an integer in [1, 1000]"}},
      {"DefectCellDepthNegative", {}, {{"marrow_seed_depth_mm = 2.0", "marrow_seed_depth_mm = -2.0"}}, {}, kEval,
       {"{defect}", "cells.marrow_seed_depth_mm", "= -2:", "in [0, 1e4] mm"}},
      {"DefectCellUnknownSource", {}, {{"seed_marrow = true", "seed_muscle = true"}}, {}, kEval,
       {"{defect}", "cells.seed_muscle", "unknown key"}},
      {"DefectUnknownMaterial", {}, {{"[load]", "[materials.cobalt]\nyoungs_MPa = 1.0\npoisson = 0.3\n\n[load]"}}, {}, kStress,
       {"{defect}", "materials.cobalt", "unknown key"}},
      {"DefectScrewOutsideBone", {}, {{"positions_mm = [4.0, 11.0]", "positions_mm = [4.0, 19.0]"}}, {}, kStress,
       {"{defect}", "screws.positions_mm[1]", "19", "both bone segments"}},
      {"DefectLatticeZero", {}, {{"lattice_mm = 0.1 ", "lattice_mm = 0 "}}, {}, kStress,
       {"{defect}", "mesh.lattice_mm", "0", "must be in (0, 10]"}},
      {"DefectInnerAboveOuter", {}, {{"inner_diameter_mm = 15.0", "inner_diameter_mm = 25.0"}}, {}, kStress,
       {"{defect}", "bone.inner_diameter_mm", "25", "must be < bone.outer_diameter_mm"}},
      {"DefectSchemaMismatch", {}, {{"schema_version = 1", "schema_version = 3"}}, {}, kStress,
       {"{defect}", "schema_version", "3", "unsupported schema version"}},
      {"DefectDuplicateTable", {}, {{"[load]", "[bone]\nmarrow = false\n\n[load]"}}, {}, kStress,
       {"{defect}", "malformed TOML", "bone"}},
      {"DefectMissingFile", {}, {}, {}, "stress {design} --defect {dir}/nope.toml --element-mm 2.0",
       {"{dir}/nope.toml", "file not found"}},
      {"DefectTinyLatticeMemory", {}, {{"lattice_mm = 0.1 ", "lattice_mm = 0.001 "}}, {}, "stress {design} --defect {defect}",
       {"{defect}", "mesh.lattice_mm", "0.001", "needs about", "GB of memory", "this machine has"}},
      {"DefectTinyLatticeMemoryEvaluate", {}, {{"lattice_mm = 0.1 ", "lattice_mm = 0.001 "}}, {}, "evaluate {design} --defect {defect} --element-mm 0.02",
       {"{defect}", "mesh.lattice_mm", "0.001", "needs about", "GB of memory"}},
      {"DefectHugeMarginMemory", {}, {{"margin_mm = 1.0 ", "margin_mm = 100.0 "}}, {}, "stress {design} --defect {defect} --max-memory-gb 1",
       {"{defect}", "mesh.margin_mm", "100", "needs about", "--max-memory-gb limit of 1.00 GB"}},
      {"DefectDesignTooTall", {{"height_mm = 10.0", "height_mm = 40.0"}}, {}, {}, kStress,
       {"{design}", "envelope.height_mm", "40", "fit the defect gap", "{defect}"}},
      {"DefectDesignTooTallEvaluate", {{"height_mm = 10.0", "height_mm = 40.0"}}, {}, {}, kEval,
       {"{design}", "envelope.height_mm", "40", "fit the defect gap"}},

      // ---------------------------------------------------------------- study files
      {"StudyUnknownObjective", {}, {}, {{"name = \"ingrowth\"", "name = \"bone_volume\""}}, kPareto,
       {"{study}", "objectives[0].name", "bone_volume", "registered objective"}},
      {"StudyMissingDefectKey", {}, {}, {{"defect = \"../defects/ovine_femur_30mm.toml\"\n", ""}}, kPareto,
       {"{study}", "'defect'", "is required"}},
      {"StudyDefectFileMissing", {}, {}, {{"defects/ovine_femur_30mm.toml", "defects/nope.toml"}}, kPareto,
       {"nope.toml", "file not found"}},
      {"StudyBaseMissing", {}, {}, {{"base = \"../axial_type2.toml\"", "base = \"../nope.toml\""}}, kPareto,
       {"{study}", "design.base", "nope.toml", "file not found"}},
      {"StudyBoundsReversed", {}, {}, {{exponent_bounds, "lower = 3.0\nupper = 0.5"}}, kPareto,
       {"{study}", "variables[2].upper", "0.5", "upper > lower"}},
      {"StudyBadVariableKey", {}, {}, {{"key = \"profile.axial.exponent\"", "key = \"profile.bogus\""}}, kPareto,
       {"{study}", "variables[2].key", "profile.bogus", "a design key"}},
      {"StudyClosureVariableSearched", {}, {}, {{"key = \"profile.axial.exponent\"", "key = \"lattice.cell_mm\""}}, kPareto,
       {"{study}", "variables[2].key", "lattice.cell_mm", "closure variable"}},
      {"StudyDuplicateVariable", {}, {}, {{"key = \"profile.axial.exponent\"", "key = \"profile.axial.pore_start_mm\""}}, kPareto,
       {"{study}", "variables[2].key", "pore_start_mm", "at most once"}},
      {"StudyNanBound", {}, {}, {{exponent_bounds, "lower = nan\nupper = 3.0"}}, kPareto,
       {"{study}", "variables[2].lower", "nan"}},
      {"StudyNegativeSeed", {}, {}, {{study_seeds, "first_fe_update_day = 6\nseeds = [-1]"}}, kPareto,
       {"{study}", "fidelity.seeds[0]", "-1"}},
      {"StudyFractionalSeed", {}, {}, {{study_seeds, "first_fe_update_day = 6\nseeds = [1.5]"}}, kPareto,
       {"{study}", "fidelity.seeds", "1.5", "whole numbers"}},
      {"StudyEmptySeeds", {}, {}, {{study_seeds, "first_fe_update_day = 6\nseeds = []"}}, kPareto,
       {"{study}", "fidelity.seeds", "0 entries"}},
      {"StudyNegativeHorizon", {}, {}, {{"horizon_days = 60 ", "horizon_days = -5 "}}, kPareto,
       {"{study}", "fidelity.horizon_days", "-5", "[0, 2000]"}},
      {"StudyFractionalHorizon", {}, {}, {{"horizon_days = 60 ", "horizon_days = 60.5 "}}, kPareto,
       {"{study}", "fidelity.horizon_days", "60.5", "must be an integer"}},
      {"StudyElementNotAMultiple", {}, {}, {{"fe_element_mm = 1.0\nlattice_mm = 0.1\nfe_update", "fe_element_mm = 0.25\nlattice_mm = 0.1\nfe_update"}}, kPareto,
       {"{study}", "fidelity.fe_element_mm", "0.25", "integer multiple"}},
      {"StudyBadStimulus", {}, {}, {{"stimulus = \"elastic\"         # drained", "stimulus = \"viscoelastic\"    # drained"}}, kPareto,
       {"{study}", "fidelity.stimulus", "viscoelastic", "must be one of"}},
      {"StudyBadBetweenUpdates", {}, {}, {{study_seeds, "stimulus_between_updates = \"linear\"\n" + study_seeds}}, kPareto,
       {"{study}", "fidelity.stimulus_between_updates", "linear", "must be one of"}},
      {"StudyFeMaxDaysBelowInterval", {}, {}, {{study_seeds, "fe_update_max_days = 2\n" + study_seeds}}, kPareto,
       {"{study}", "fidelity.fe_update_max_days", "2", "must be >= fe_update_every_days (3)"}},
      {"StudyBadAlgorithm", {}, {}, {{"algorithm = \"cobyla\"", "algorithm = \"simplex\""}}, kPareto,
       {"{study}", "search.algorithm", "simplex", "must be one of"}},
      {"StudyNoVariables", {}, {}, {{"*[[variables]]", "[[variable]]"}}, kPareto,
       {"{study}", "variables", "at least one"}},
      {"StudyThreeObjectives", {}, {}, {{"[[constraints]]", "[[objectives]]\nname = \"ingrowth\"\n\n[[constraints]]"}}, kPareto,
       {"{study}", "objectives", "3", "one or two"}},
      {"StudyConstraintWithoutBound", {}, {}, {{"max = 100.0", ""}}, kPareto,
       {"{study}", "constraints[0].max", "a max and/or a min"}},
      {"StudyLatticeNotTheDefects", {}, {}, {{"fe_element_mm = 1.0\nlattice_mm = 0.1\nfe_update", "fe_element_mm = 1.0\nlattice_mm = 0.2\nfe_update"}}, kPareto,
       {"{study}", "fidelity.lattice_mm", "mesh.lattice_mm"}},
      {"StudyReferenceMissing", {}, {}, {{"design = \"../axial_uniform.toml\"", "design = \"../nope.toml\""}}, kPareto,
       {"{study}", "reference[0].design", "nope.toml"}},
      {"StudyParetoReferenceBelowOne", {}, {}, {{"method = \"epsilon\"", "method = \"epsilon\"\nreference = [0.5, 1.1]"}}, kPareto,
       {"{study}", "pareto.reference[0]", "0.5"}},
      {"StudyUnknownKeyInFinal", {}, {}, {{"horizon_days = 150\n", "horizon_days = 150\nhorizon = 150\n"}}, kPareto,
       {"{study}", "fidelity.final.horizon", "unknown key"}},
      {"StudyZeroEvaluations", {}, {}, {{"max_evaluations = 40", "max_evaluations = 0"}}, kPareto,
       {"{study}", "search.max_evaluations", "0"}},
      {"StudyHugeInteger", {}, {}, {{"subproblems = 6", "subproblems = 9223372036854775807"}}, kPareto,
       {"{study}", "pareto.subproblems", "9223372036854775807", "[1, 1000]"}},
      {"StudyZeroStep", {}, {}, {{"initial_step = 0.2", "initial_step = 0.0"}}, kPareto,
       {"{study}", "search.initial_step", "0"}},
      {"StudyPorosityAboveOne", {}, {}, {{"target_porosity = 0.45", "target_porosity = 1.2"}}, kPareto,
       {"{study}", "design.target_porosity", "1.2"}},
      {"StudySchemaMismatch", {}, {}, {{"schema_version = 1", "schema_version = 7"}}, kPareto,
       {"{study}", "schema_version", "7", "unsupported schema version"}},
      {"StudyUnknownRootKey", {}, {}, {{"\n[design]", "\ncolour = 1\n\n[design]"}}, kPareto,
       {"{study}", "'colour'", "unknown key"}},
      {"StudyIsAFolder", {}, {}, {}, "pareto {dir}/a_folder", {"{dir}/a_folder", "is a folder"},
       [](const fs::path& dir) { fs::create_directories(dir / "a_folder"); }},
      {"StudyMissingFile", {}, {}, {}, "pareto {dir}/nope.toml", {"{dir}/nope.toml", "file not found"}},

      // ---------------------------------------------------------------- command-line flags
      {"FlagThreadsNegative", {}, {}, {}, kGen + " --threads -1", {"command line", "'--threads' = -1", "[0, 1024]"}},
      {"FlagThreadsText", {}, {}, {}, kGen + " --threads abc", {"'--threads' = abc", "must be an integer"}},
      {"FlagThreadsTooMany", {}, {}, {}, kGen + " --threads 5000", {"'--threads' = 5000", "[0, 1024]"}},
      {"FlagDaysText", {}, {}, {}, kEval + " --days abc", {"'--days' = abc", "must be an integer in [0, 2000]"}},
      {"FlagDaysNegative", {}, {}, {}, "evaluate {design} --days -3", {"'--days' = -3", "[0, 2000]"}},
      {"FlagDaysFraction", {}, {}, {}, "evaluate {design} --days 1.5", {"'--days' = 1.5", "must be an integer"}},
      {"FlagDaysTwice", {}, {}, {}, "evaluate {design} --days 5 --days 6", {"'--days'", "only once"}},
      {"FlagSeedNegative", {}, {}, {}, "evaluate {design} --seed -5", {"'--seed' = -5", "must be an integer in [0, "}},
      {"FlagSeedText", {}, {}, {}, kGen + " --seed abc", {"'--seed' = abc"}},
      {"FlagSeedTooLarge", {}, {}, {}, kGen + " --seed 18446744073709551616", {"'--seed' = 18446744073709551616"}},
      {"FlagReplicatesZero", {}, {}, {}, "evaluate {design} --replicates 0", {"'--replicates' = 0", "[1, 100]"}},
      {"FlagElementNotATile", {}, {}, {}, "evaluate {design} --defect {defect} --element-mm 0.3",
       {"'--element-mm' = 0.3", "k dividing mesh.grid_multiple"}},
      {"FlagElementNan", {}, {}, {}, "evaluate {design} --element-mm nan", {"'--element-mm' = nan", "must be a finite number"}},
      {"FlagElementZero", {}, {}, {}, "evaluate {design} --defect {defect} --element-mm 0", {"'--element-mm' = 0", "must be >= lattice_mm"}},
      {"FlagFeEveryZero", {}, {}, {}, kEval + " --fe-every-days 0", {"'--fe-every-days' = 0", "must be >= 1"}},
      {"FlagFirstFeDayZero", {}, {}, {}, kEval + " --first-fe-day 0", {"'--first-fe-day' = 0", "must be >= 1"}},
      {"FlagVoxelNegative", {}, {}, {}, kGen + " --voxel-mm -1", {"'--voxel-mm' = -1", "[0.005, 5]"}},
      {"FlagVoxelMemory", {}, {}, {}, kGen + " --voxel-mm 0.005 --max-memory-gb 4",
       {"'--voxel-mm' = 0.005", "needs about", "--max-memory-gb limit of 4.00 GB"}},
      {"FlagStlVoxelWithNoStl", {}, {}, {}, kGen + " --no-stl --stl-voxel-mm 0.2", {"'--stl-voxel-mm' = 0.2", "conflicts with --no-stl"}},
      {"FlagStlVoxelNegative", {}, {}, {}, kGen + " --stl-voxel-mm -1", {"'--stl-voxel-mm' = -1"}},
      {"FlagToleranceTooLarge", {}, {}, {}, "stress {design} --tolerance 2", {"'--tolerance' = 2", "must be in (0, 1)"}},
      {"FlagStrainName", {}, {}, {}, "evaluate {design} --strain bogus", {"'--strain' = bogus", "must be one of: tensor, engineering"}},
      {"FlagStimulusName", {}, {}, {}, "evaluate {design} --stimulus viscous", {"'--stimulus' = viscous", "elastic, poroelastic"}},
      {"FlagVelocityName", {}, {}, {}, "evaluate {design} --fluid-velocity fast", {"'--fluid-velocity' = fast"}},
      {"FlagRampSchemeName", {}, {}, {}, "evaluate {design} --ramp-scheme crank", {"'--ramp-scheme' = crank", "euler, bdf2"}},
      {"FlagBetweenUpdatesName", {}, {}, {}, "evaluate {design} --between-updates linear",
       {"'--between-updates' = linear", "hold, extrapolate"}},
      {"FlagFeToleranceOne", {}, {}, {}, kEval + " --fe-tolerance 1", {"'--fe-tolerance' = 1", "must be in [0, 1)"}},
      {"FlagFeToleranceNan", {}, {}, {}, kEval + " --fe-tolerance nan", {"'--fe-tolerance' = nan", "must be a finite number"}},
      {"FlagMinresToleranceOne", {}, {}, {}, kEval + " --minres-tolerance 1", {"'--minres-tolerance' = 1", "must be in (0, 1)"}},
      {"FlagCheckpointNegative", {}, {}, {}, "evaluate {design} --checkpoint-every -1", {"'--checkpoint-every' = -1"}},
      {"FlagSnapshotAfterHorizon", {}, {}, {}, kEval + " --snapshot-days 3,200", {"'--snapshot-days' = 200", "<= --days (6)"}},
      {"FlagSnapshotNegative", {}, {}, {}, kEval + " --snapshot-days -1", {"'--snapshot-days' = -1"}},
      {"FlagVtiAfterHorizon", {}, {}, {}, kEval + " --vti-days 500", {"'--vti-days' = 500", "<= --days (6)"}},
      {"FlagUnknown", {}, {}, {}, kGen + " --bogus", {"'--bogus'", "not an option"}},
      {"FlagMissingInput", {}, {}, {}, "generate", {"'input'", "is required (the input TOML file)"}},
      {"FlagMissingPanelFolder", {}, {}, {}, "panel --rows a,b", {"'input'", "is required (the folder holding the runs"}},
      {"FlagNoSubcommand", {}, {}, {}, "", {"subcommand"}},
      {"FlagUnknownSubcommand", {}, {}, {}, "frobnicate {design}", {"frobnicate", "not a subcommand", "generate"}},
      {"FlagMaxMemoryNegative", {}, {}, {}, kGen + " --max-memory-gb -1", {"'--max-memory-gb' = -1"}},
      {"FlagMaxMemoryText", {}, {}, {}, kGen + " --max-memory-gb lots", {"'--max-memory-gb' = lots"}},
      {"FlagOutIsAFile", {}, {}, {}, kGen + " --out {dir}/a_file", {"'--out'", "a_file", "not a folder"},
       [](const fs::path& dir) { std::ofstream(dir / "a_file") << "keep me\n"; }},
      {"FlagOutIsNotARunFolder", {}, {}, {}, kGen + " --out {dir}/documents", {"'--out'", "documents", "no manifest.json"},
       [](const fs::path& dir) {
         fs::create_directories(dir / "documents");
         std::ofstream(dir / "documents" / "thesis.txt") << "keep me\n";
       }},
      {"FlagOutUnderAFile", {}, {}, {}, kGen + " --out {dir}/a_file/run", {"'--out'", "cannot be created"},
       [](const fs::path& dir) { std::ofstream(dir / "a_file") << "keep me\n"; }},
  };
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string substitute(std::string text, const std::vector<std::pair<std::string, std::string>>& vars) {
  for (const auto& [name, value] : vars)
    for (std::size_t at; (at = text.find(name)) != std::string::npos;) text.replace(at, name.size(), value);
  return text;
}

/// `base` with the edits applied; a from prefixed by '*' replaces every occurrence, any other must
/// occur exactly once (so that a change of the shipped files shows up here, not as a silent pass).
std::string edited(std::string base, const Edits& edits) {
  for (auto [from, to] : edits) {
    const bool all = !from.empty() && from[0] == '*';
    if (all) from.erase(0, 1);
    const auto at = base.find(from);
    EXPECT_NE(at, std::string::npos) << "edit not found: " << from;
    if (at == std::string::npos) continue;
    if (!all) {
      EXPECT_EQ(base.find(from, at + 1), std::string::npos) << "edit not unique: " << from;
    }
    base = all ? substitute(base, {{from, to}}) : base.replace(at, from.size(), to);
  }
  return base;
}

std::set<std::string> tree(const fs::path& dir) {
  std::set<std::string> names;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it)
    names.insert(fs::relative(it->path(), dir).string());
  return names;
}

// gtest prints a failing case by its name, not its bytes.
void PrintTo(const BadCase& c, std::ostream* out) { *out << c.name; }

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsTwoWithOneLineAndWritesNothing) {
  const BadCase& c = GetParam();
  const fs::path dir = fs::path(FGS_BINARY_DIR) / "test_bad_input" / c.name;
  fs::remove_all(dir);
  fs::create_directories(dir / "studies");
  fs::create_directories(dir / "defects");
  const fs::path src = FGS_SOURCE_DIR;
  const fs::path design = dir / "design.toml", defect = dir / "defects" / "defect.toml",
                 study = dir / "studies" / "study.toml";
  std::ofstream(design, std::ios::binary) << edited(kDesign, c.design);
  std::ofstream(defect, std::ios::binary) << edited(read_text(src / "designs/defects/ovine_femur_30mm.toml"), c.defect);
  // The study's relative paths (../defects/..., ../axial_*.toml) resolve inside the case folder.
  std::ofstream(study, std::ios::binary) << edited(read_text(src / "designs/studies/femur_axial.toml"), c.study);
  fs::copy_file(src / "designs/defects/ovine_femur_30mm.toml", dir / "defects/ovine_femur_30mm.toml");
  for (const char* d : {"axial_type1.toml", "axial_type2.toml", "axial_uniform.toml"}) fs::copy_file(src / "designs" / d, dir / d);
  if (c.setup) c.setup(dir);
  const std::vector<std::pair<std::string, std::string>> vars = {
      {"{design}", design.string()}, {"{defect}", defect.string()}, {"{study}", study.string()},
      {"{out}", (dir / "out" / "run").string()}, {"{dir}", dir.string()}};
  std::string args = substitute(c.command, vars);
  if (c.command.find("--out") == std::string::npos && !c.command.empty())
    args += " --out " + (dir / "out" / "run").string() + " --quiet";
  const std::set<std::string> before = tree(dir);

  std::string runner;
  if (c.name == "DesignUnreadable" && ::geteuid() == 0) {
    // Permissions do not stop root: read as an unprivileged user, if this system can switch to one.
    if (std::system("setpriv --reuid=65534 --regid=65534 --clear-groups true 2>/dev/null") != 0)
      GTEST_SKIP() << "running as root without setpriv: an unreadable file cannot be made";
    runner = "setpriv --reuid=65534 --regid=65534 --clear-groups ";
  }
  const fs::path err = fs::path(FGS_BINARY_DIR) / "test_bad_input" / (c.name + ".stderr");
  // FGS_BAD_INPUT_EXE: run the suite on another build (e.g. an older one, to count what it misses).
  const char* exe = std::getenv("FGS_BAD_INPUT_EXE") ? std::getenv("FGS_BAD_INPUT_EXE") : FGS_EXE;
  // Bounded in time, so that a case that is wrongly accepted fails instead of running a whole study,
  // and in address space (4 GB), so that a refusal must come before any large allocation.
  const std::string cmd = "ulimit -v 4000000; timeout -s KILL 120 " + runner + exe + " " + args + " > /dev/null 2> " +
                          err.string();
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const std::string message = read_text(err);

  EXPECT_EQ(code, 2) << args << "\n" << message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
  EXPECT_EQ(message.rfind("error: ", 0), 0u) << message;
  for (const auto& fragment : c.expect) {
    const std::string f = substitute(fragment, vars);
    EXPECT_NE(message.find(f), std::string::npos) << "missing \"" << f << "\" in: " << message;
  }
  EXPECT_EQ(tree(dir), before) << "files were written";
  if (c.name == "FlagOutIsAFile" || c.name == "FlagOutUnderAFile") {
    EXPECT_EQ(read_text(dir / "a_file"), "keep me\n");
  }
  if (c.name == "FlagOutIsNotARunFolder") {
    EXPECT_EQ(read_text(dir / "documents/thesis.txt"), "keep me\n");
  }
}

std::string case_name(const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; }

INSTANTIATE_TEST_SUITE_P(Cases, BadInput, ::testing::ValuesIn(cases()), case_name);

TEST(BadInputSuite, HasAtLeastFiftyCasesOverEveryKind) {
  int design = 0, defect = 0, study = 0, flags = 0;
  for (const auto& c : cases()) {
    const std::string& n = c.name;
    design += n.rfind("Design", 0) == 0;
    defect += n.rfind("Defect", 0) == 0;
    study += n.rfind("Study", 0) == 0;
    flags += n.rfind("Flag", 0) == 0;
  }
  EXPECT_GE(design + defect + study + flags, 50);
  EXPECT_EQ(design + defect + study + flags, int(cases().size())) << "every case name starts with its kind";
  for (int n : {design, defect, study, flags}) EXPECT_GE(n, 10);
}

}  // namespace
