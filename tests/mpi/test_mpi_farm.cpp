// The MPI farm's parts that need no launcher: the wire format, the launch detection, the study
// fingerprint, and the message of a build without MPI.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "io/study_io.hpp"
#include "study/mpi_farm.hpp"

using namespace fgs;
namespace fs = std::filesystem;
namespace wire = study::wire;

namespace {
const fs::path kData = fs::path(FGS_SOURCE_DIR) / "tests" / "mpi" / "data";

std::function<const char*(const char*)> env(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

/// Same bits (NaN and the sign of zero included).
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

TEST(MpiWire, RequestRoundTripKeepsEveryBit) {
  study::EvaluationRequest r;
  r.fidelity = 1;
  r.x = {0.1, -0.0, std::nextafter(1.0, 2.0), 1e-310, 2.6};
  r.closure_value = std::nextafter(3.4, 4.0);
  r.closure_model_offset = -0.0123;
  const std::string bytes = wire::encode(42, r);
  const auto back = wire::decode_request(bytes);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->first, 42u);
  EXPECT_EQ(back->second.fidelity, 1);
  EXPECT_EQ(back->second.reference, -1);
  ASSERT_EQ(back->second.x.size(), r.x.size());
  for (std::size_t i = 0; i < r.x.size(); ++i)
    EXPECT_TRUE(same_bits(back->second.x[i], r.x[i])) << i;
  EXPECT_TRUE(same_bits(back->second.closure_value, r.closure_value));
  EXPECT_TRUE(same_bits(back->second.closure_model_offset, r.closure_model_offset));

  study::EvaluationRequest ref;
  ref.reference = 3;
  const auto ref_back = wire::decode_request(wire::encode(7, ref));
  ASSERT_TRUE(ref_back);
  EXPECT_EQ(ref_back->second.reference, 3);
  EXPECT_TRUE(ref_back->second.x.empty());
  EXPECT_TRUE(std::isnan(ref_back->second.closure_value)) << "no closure sent: the receiver closes it";
}

TEST(MpiWire, OutcomeRoundTrip) {
  search::Outcome o;
  o.ok = false;
  o.reason = "porosity closure infeasible: lattice.cell_mm: tab\there, newline\nthere";
  o.time_s = 12.5;
  o.objectives = {-3.25, std::numeric_limits<double>::quiet_NaN()};
  o.constraints = {0.5};
  const auto back = wire::decode_outcome(wire::encode(std::uint64_t(1) << 40, o));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->first, std::uint64_t(1) << 40);
  EXPECT_FALSE(back->second.ok);
  EXPECT_EQ(back->second.reason, o.reason);
  EXPECT_EQ(back->second.time_s, 12.5);
  ASSERT_EQ(back->second.objectives.size(), 2u);
  EXPECT_EQ(back->second.objectives[0], -3.25);
  EXPECT_TRUE(std::isnan(back->second.objectives[1]));
  EXPECT_EQ(back->second.constraints, o.constraints);
}

TEST(MpiWire, HelloAndStopRoundTrip) {
  wire::Hello h;
  h.ok = true;
  h.slots = 16;
  h.text = "0123456789abcdef0123456789abcdef";
  const auto back = wire::decode_hello(wire::encode(h));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->protocol, wire::kProtocol);
  EXPECT_TRUE(back->ok);
  EXPECT_EQ(back->slots, 16);
  EXPECT_EQ(back->text, h.text);
  EXPECT_TRUE(wire::is_stop(wire::encode_stop()));
  EXPECT_FALSE(wire::is_stop(wire::encode_stop() + "x"));
}

TEST(MpiWire, TruncatedOrForeignBuffersAreRejected) {
  study::EvaluationRequest r;
  r.x = {1.0, 2.0};
  const std::string request = wire::encode(5, r);
  search::Outcome o;
  o.objectives = {1, 2};
  o.reason = "why";
  const std::string outcome = wire::encode(5, o);
  for (std::size_t n = 0; n < request.size(); ++n)
    EXPECT_FALSE(wire::decode_request(request.substr(0, n))) << n;
  for (std::size_t n = 0; n < outcome.size(); ++n)
    EXPECT_FALSE(wire::decode_outcome(outcome.substr(0, n))) << n;
  EXPECT_FALSE(wire::decode_request(request + "x"));  // trailing bytes
  EXPECT_FALSE(wire::decode_outcome(request));        // another kind of message
  EXPECT_FALSE(wire::decode_request(outcome));
  EXPECT_FALSE(wire::is_stop(wire::encode(wire::Hello{})));
  // A count far beyond the buffer is refused, not allocated.
  std::string huge = request;
  huge[1 + 8 + 4 + 4] = '\xff';
  huge[1 + 8 + 4 + 4 + 3] = '\x7f';
  EXPECT_FALSE(wire::decode_request(huge));
}

TEST(MpiLaunch, DetectsOpenMpiPmiPmixAndSrun) {
  EXPECT_FALSE(study::detect_mpi_launch(env({})).launched);
  EXPECT_FALSE(study::detect_mpi_launch(env({{"SLURM_NTASKS", "4"}})).launched);  // sbatch, no srun

  const auto ompi =
      study::detect_mpi_launch(env({{"OMPI_COMM_WORLD_SIZE", "3"}, {"OMPI_COMM_WORLD_RANK", "2"}}));
  EXPECT_TRUE(ompi.launched);
  EXPECT_EQ(ompi.size, 3);
  EXPECT_EQ(ompi.rank, 2);
  EXPECT_EQ(ompi.variable, "OMPI_COMM_WORLD_SIZE=3");

  const auto pmi = study::detect_mpi_launch(env({{"PMI_SIZE", "64"}, {"PMI_RANK", "0"}}));
  EXPECT_TRUE(pmi.launched);
  EXPECT_EQ(pmi.size, 64);
  EXPECT_EQ(pmi.rank, 0);

  const auto pmix = study::detect_mpi_launch(env({{"PMIX_RANK", "5"}}));
  EXPECT_TRUE(pmix.launched);
  EXPECT_EQ(pmix.size, 0);  // not announced: MPI tells once initialised
  EXPECT_EQ(pmix.rank, 5);

  // srun without an MPI plugin: only Slurm's variables; a step of one task is no launch.
  const auto srun = study::detect_mpi_launch(
      env({{"SLURM_STEP_NUM_TASKS", "8"}, {"SLURM_PROCID", "3"}, {"SLURM_NTASKS", "8"}}));
  EXPECT_TRUE(srun.launched);
  EXPECT_EQ(srun.size, 8);
  EXPECT_EQ(srun.rank, 3);
  EXPECT_FALSE(study::detect_mpi_launch(env({{"SLURM_STEP_NUM_TASKS", "1"}, {"SLURM_PROCID", "0"}}))
                   .launched);

  const auto garbage = study::detect_mpi_launch(env({{"OMPI_COMM_WORLD_SIZE", "three"}}));
  EXPECT_TRUE(garbage.launched);
  EXPECT_EQ(garbage.size, 0);
}

TEST(MpiFarm, StudyFingerprintSeesEveryInputOfARequest) {
  const study::Study s = io::load_study((kData / "tiny_study.toml").string());
  const std::string base = study::study_fingerprint(s);
  EXPECT_EQ(study::study_fingerprint(io::load_study((kData / "tiny_study.toml").string())), base);
  const std::vector<std::pair<std::string, std::function<void(study::Study&)>>> edits = {
      {"defect load", [](study::Study& t) { t.defect.load.axial_N += 1; }},
      {"variable bound", [](study::Study& t) { t.variables[0].upper += 0.1; }},
      {"variable key", [](study::Study& t) { std::swap(t.variables[0], t.variables[1]); }},
      {"closure panels", [](study::Study& t) { t.closure_panels += 1; }},
      {"fidelity", [](study::Study& t) { t.fidelity.fidelity.horizon_days += 1; }},
      {"final fidelity", [](study::Study& t) { t.final_fidelity = t.fidelity; }},
      {"seeds", [](study::Study& t) { t.fidelity.seeds.push_back(2); }},
      {"objectives", [](study::Study& t) { t.objectives[1] = "p99_von_mises"; }},
      {"base design", [](study::Study& t) { t.base.envelope.height_mm += 1; }},
      {"reference design",
       [](study::Study& t) { t.references[0].design.profile.axial.end += 0.1; }},
      {"model version", [](study::Study& t) { t.model_version += "-next"; }},
  };
  for (const auto& [what, edit] : edits) {
    study::Study changed = s;
    edit(changed);
    EXPECT_NE(study::study_fingerprint(changed), base) << what;
  }
}

TEST(MpiFarm, BuildWithoutMpiRefusesTheFlagClearly) {
  if (study::mpi_available())
    GTEST_SKIP() << "this build has MPI (tests/mpi/test_mpi_run.cpp runs it)";
  EXPECT_THROW(study::MpiSession(), std::runtime_error);
  const fs::path dir = fs::path(FGS_BINARY_DIR) / "test-mpi-farm";
  fs::create_directories(dir);
  const fs::path log = dir / "stderr.txt";
  const std::string cmd = std::string(FGS_EXE) + " pareto " + (kData / "tiny_study.toml").string() +
                          " --mpi --quiet --out " + (dir / "out").string() + " 2> " + log.string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("this build has no MPI"), std::string::npos) << text.str();
  EXPECT_FALSE(fs::exists(dir / "out"));
}
