// Smoke runs of the real CLI binary: exit codes, one-line errors, output files.
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/arithmetic.h"
#include "common/run_lock.h"
#include "config/config.h"
#include "support/shell_test_support.h"

namespace {

using CliRun = pf::ShellRun;

CliRun Shell(const std::string& cmd) { return pf::RunShell(cmd); }

CliRun Cli(const std::string& args) { return Shell(std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1"); }

// The CLI run from `dir`, for its defaults relative to the working folder.
CliRun CliIn(const std::string& dir, const std::string& args) {
  return Shell("cd " + dir + " && " + PATHFOLLOW_CLI + " " + args + " 2>&1");
}

bool IsOneLine(const std::string& out) { return !out.empty() && out.find('\n') == out.size() - 1; }

std::string Slurp(const std::string& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Tmp(const std::string& name) { return ::testing::TempDir() + "/cli_" + name; }

TEST(Cli, HelpForEverySubcommand) {
  EXPECT_EQ(Cli("--help").status, 0);
  for (const char* sub : {"eval", "compare", "train", "report", "summarize", "path", "path generate", "path import",
                          "config", "render", "falsify", "domain", "obs-stats"}) {
    const CliRun r = Cli(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("usage:"), std::string::npos) << sub;
  }
}

TEST(Cli, VersionIsTheProjectVersionAndTheBuildsArithmetic) {
  const CliRun r = Cli("--version");
  EXPECT_EQ(r.status, 0);
  const pf::BuildArithmetic& a = pf::ThisBuildArithmetic();
  EXPECT_EQ(r.out.rfind(std::string("pathfollow ") + PATHFOLLOW_VERSION + "\narithmetic: " + a.isa, 0), 0u) << r.out;
  EXPECT_NE(r.out.find(a.compiler + ", Eigen " + a.eigen + ", fingerprint " + a.fingerprint + "\n"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("\nshipped results"), std::string::npos) << r.out;
}

TEST(Cli, PathWithoutSubcommandIsAUsageError) {
  const CliRun r = Cli("path");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(IsOneLine(r.out)) << r.out;
  EXPECT_NE(r.out.find("subcommand is required"), std::string::npos) << r.out;
}

TEST(Cli, UsageErrorsExitTwoWithOneLine) {
  for (const char* bad : {"", "frobnicate", "eval --controller pure_pursuit --bogus",
                          "eval --controller pure_pursuit --tracks",
                          "eval --controller pure_pursuit --tracks zero", "eval --controller pure_pursuit --tracks 0",
                          "eval --controller pure_pursuit --first-seed -1",
                          "eval --controller pure_pursuit --first-seed 18446744073709551616",
                          "eval --controller pure_pursuit --first-seed 5",
                          "eval --controller pure_pursuit --first-seed 18446744073709551615 --tracks 2",
                          "compare --first-seed 18446744073709551610 --tracks 7",
                          "eval --controller pure_pursuit --policy p.safetensors", "eval --tracks 1",
                          "eval --controller pure_pursuit --path p.csv --tracks 2", "path generate --seed 1",
                          "report", "train --resume r --set ddpg.gamma=0.9"}) {
    const CliRun r = Cli(bad);
    EXPECT_EQ(r.status, 2) << bad << ": " << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << bad << ": " << r.out;
    EXPECT_EQ(r.out.rfind("pathfollow: ", 0), 0u) << bad << ": " << r.out;
  }
  EXPECT_NE(Cli("eval --controller pure_pursuit --bogus").out.find("unknown option --bogus"), std::string::npos);
  EXPECT_NE(Cli("evl").out.find("did you mean eval?"), std::string::npos);
  EXPECT_NE(Cli("eval --contoller pure_pursuit").out.find("did you mean --controller?"), std::string::npos);
}

TEST(Cli, CoreErrorsExitOne) {
  for (const char* bad : {"eval --controller nope --tracks 1", "eval --controller pure_pursuit --path /no/such.csv",
                          "eval --controller pure_pursuit --set eval.first_seed=5", "config --set vehicle.dt=-1"}) {
    const CliRun r = Cli(bad);
    EXPECT_EQ(r.status, 1) << bad << ": " << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << bad << ": " << r.out;
  }
}

TEST(Cli, FailedWriteToStdoutIsAnError) {
  if (!std::ifstream("/dev/full")) GTEST_SKIP() << "no /dev/full";
  for (const char* args : {"config", "--help", "eval --help"}) {
    // stderr into the pipe, stdout into the full device.
    const CliRun r = Shell(std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1 >/dev/full");
    EXPECT_EQ(r.status, 1) << args;
    EXPECT_TRUE(IsOneLine(r.out)) << args << ": " << r.out;
    EXPECT_NE(r.out.find("cannot write to standard output"), std::string::npos) << args << ": " << r.out;
  }
}

// Two policies evaluated without --out get a folder each, named after the
// policy's folder (and the file's stem unless it is "policy").
TEST(Cli, EvalOfAPolicyDefaultsToAFolderNamedAfterIt) {
  const std::string dir = Tmp("eval_policy_default");
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir + "/other").status, 0);
  const std::string models = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/";
  ASSERT_EQ(Shell("cp " + models + "default/policy.safetensors " + dir + "/other/policy_last.safetensors").status, 0);
  const std::string eval = "eval --tracks 1 --quiet --policy ";
  ASSERT_EQ(CliIn(dir, eval + models + "default/policy.safetensors").status, 0);
  ASSERT_EQ(CliIn(dir, eval + models + "robust/policy.safetensors").status, 0);
  ASSERT_EQ(CliIn(dir, eval + "other/policy_last.safetensors --shield").status, 0);
  for (const char* name : {"eval-default", "eval-robust", "eval-other-policy_last+shield"})
    EXPECT_FALSE(Slurp(dir + "/runs/" + name + "/results.json").empty()) << name;
}

TEST(Cli, EvalKeepsResultsInItsDefaultFolderUnlessForced) {
  const std::string dir = Tmp("eval_default");
  std::remove((dir + "/runs/eval-pure_pursuit/results.json").c_str());
  ASSERT_EQ(Shell("mkdir -p " + dir).status, 0);
  const std::string eval = "eval --controller pure_pursuit --tracks 1 --quiet";
  ASSERT_EQ(CliIn(dir, eval).status, 0);
  const std::string results = dir + "/runs/eval-pure_pursuit/results.json";
  const std::string first = Slurp(results);
  ASSERT_FALSE(first.empty());
  const CliRun again = CliIn(dir, eval + " --first-seed 1000000000001");
  EXPECT_EQ(again.status, 1) << again.out;
  EXPECT_TRUE(IsOneLine(again.out)) << again.out;
  EXPECT_NE(again.out.find("--force"), std::string::npos) << again.out;
  EXPECT_EQ(Slurp(results), first);
  ASSERT_EQ(CliIn(dir, eval + " --first-seed 1000000000001 --force").status, 0);
  EXPECT_NE(Slurp(results), first);
  // An explicit --out is the user's choice and is overwritten (the same
  // results; the provenance records the other command line).
  ASSERT_EQ(CliIn(dir, eval + " --out runs/eval-pure_pursuit").status, 0);
  auto without_command = [](const std::string& text) {
    auto j = nlohmann::json::parse(text);
    j["provenance"].erase("command");
    return j.dump();
  };
  EXPECT_EQ(without_command(Slurp(results)), without_command(first));
}

TEST(Cli, ErrorsAreOneLineAndNonZero) {
  for (const char* bad : {"frobnicate", "eval --controller nope --tracks 1", "eval --tracks 1",
                          "eval --controller pure_pursuit --tracks zero", "eval --controller pure_pursuit --bogus",
                          "eval --controller pure_pursuit --set vehicle.dt=-1",
                          "eval --controller pure_pursuit --path /no/such.csv", "path generate --seed 1"}) {
    const CliRun r = Cli(bad);
    EXPECT_NE(r.status, 0) << bad;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << bad << ": " << r.out;
    EXPECT_EQ(r.out.rfind("pathfollow: ", 0), 0u) << bad << ": " << r.out;
  }
}

TEST(Cli, EvalWritesAllFilesAndIsByteIdentical) {
  const std::string a = Tmp("eval_a"), b = Tmp("eval_b");
  const CliRun r = Cli("eval --controller pure_pursuit --tracks 2 --out " + a);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("| **Avg** |"), std::string::npos);
  ASSERT_EQ(Cli("eval --controller pure_pursuit --tracks 2 --quiet --out " + b).status, 0);
  for (const char* f : {"results.md", "results.csv", "config.toml", "track_01.csv", "track_01_path.csv",
                        "track_02.csv", "track_02_path.csv"}) {
    const std::string fa = Slurp(a + "/" + f);
    EXPECT_FALSE(fa.empty()) << f;
    EXPECT_EQ(fa, Slurp(b + "/" + f)) << f;
  }
  // results.json differs only in the command line it records.
  auto without_command = [](const std::string& dir) {
    auto j = nlohmann::json::parse(Slurp(dir + "/results.json"));
    j["provenance"].erase("command");
    return j.dump();
  };
  EXPECT_EQ(without_command(a), without_command(b));
  const auto j = nlohmann::json::parse(Slurp(a + "/results.json"));
  ASSERT_EQ(j["tracks"].size(), 2u);
  for (const char* key : {"seed", "avg_cte", "max_cte", "avg_abs_dv", "max_abs_dv", "completion_pct", "steps",
                          "end_reason"})
    EXPECT_TRUE(j["tracks"][0].contains(key)) << key;
  EXPECT_EQ(j["tracks"][0]["seed"], 1000000000000ULL);
  EXPECT_TRUE(j["average"].contains("avg_cte"));
  const std::string log = Slurp(a + "/track_01.csv");
  EXPECT_EQ(log.substr(0, log.find('\n')),
            "t,x,y,theta,v,delta,a0,a1,cte,v_ref,s,reward,signed_cte,est_x,est_y,est_theta,est_v,applied_a0,applied_a1");
}

std::string Sha256Of(const std::string& file) {
  const CliRun r = Shell("sha256sum " + file);
  return r.status == 0 ? r.out.substr(0, 64) : "";
}

// results.json names what was evaluated: the controller and its settings or
// the policy file and its hash, the path file and its hash or the test
// seeds, the hash of the config.toml beside it, the version, the command.
TEST(Cli, ResultsRecordWhatWasEvaluated) {
  const std::string out = Tmp("prov_controller");
  ASSERT_EQ(Cli("eval --controller stanley --tracks 1 --quiet --set stanley.k=0.7 --out " + out).status, 0);
  auto p = nlohmann::json::parse(Slurp(out + "/results.json"))["provenance"];
  EXPECT_EQ(p["pathfollow_version"], PATHFOLLOW_VERSION);
  EXPECT_EQ(p["command"], std::string(PATHFOLLOW_CLI) + " eval --controller stanley --tracks 1 --quiet --set "
                          "stanley.k=0.7 --out " + out);
  EXPECT_EQ(p["controller"], "stanley");
  EXPECT_EQ(p["controller_settings"]["k"], 0.7);
  EXPECT_EQ(p["test_tracks"]["first_seed"], 1000000000000ULL);
  EXPECT_EQ(p["test_tracks"]["count"], 1);
  EXPECT_EQ(p["config_sha256"], Sha256Of(out + "/config.toml"));

  const std::string policy = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";
  const std::string csv = Tmp("prov_path.csv"), out2 = Tmp("prov_policy");
  ASSERT_EQ(Cli("path generate --seed 1000000000003 --out " + csv).status, 0);
  ASSERT_EQ(Cli("compare --controllers pure_pursuit --policy " + policy + " --path " + csv + " --out " + out2).status,
            0);
  p = nlohmann::json::parse(Slurp(out2 + "/ddpg/results.json"))["provenance"];
  EXPECT_FALSE(p.contains("controller"));
  EXPECT_EQ(p["policy"]["file"], policy);
  EXPECT_EQ(p["policy"]["sha256"], Sha256Of(policy));
  EXPECT_EQ(p["policy"]["selection"].get<std::string>().rfind("best: validated after episode", 0), 0u);
  EXPECT_EQ(p["path"]["file"], csv);
  EXPECT_EQ(p["path"]["sha256"], Sha256Of(csv));
  const auto comparison = nlohmann::json::parse(Slurp(out2 + "/comparison.json"));
  ASSERT_EQ(comparison.size(), 2u);
  EXPECT_EQ(comparison[0]["provenance"]["controller"], "pure_pursuit");
  EXPECT_EQ(comparison[1]["provenance"]["policy"]["sha256"], Sha256Of(policy));
  EXPECT_EQ(comparison[1]["provenance"]["config_sha256"], Sha256Of(out2 + "/config.toml"));
}

// results.json and each comparison entry record the arithmetic of the build
// that wrote them (docs/arithmetic.md), the same the binary reports.
TEST(Cli, ResultsRecordTheBuildsArithmetic) {
  const std::string out = Tmp("arith_eval"), out2 = Tmp("arith_compare");
  ASSERT_EQ(Cli("eval --controller stanley --tracks 1 --quiet --out " + out).status, 0);
  const pf::BuildArithmetic& here = pf::ThisBuildArithmetic();
  const auto a = nlohmann::json::parse(Slurp(out + "/results.json"))["arithmetic"];
  EXPECT_EQ(a["isa"], here.isa);
  EXPECT_EQ(a["compiler"], here.compiler);
  EXPECT_EQ(a["eigen"], here.eigen);
  EXPECT_EQ(a["simd"], here.simd);
  EXPECT_EQ(a["fingerprint"], here.fingerprint);
  EXPECT_EQ(a["fingerprint"].get<std::string>().size(), 16u);
  ASSERT_EQ(Cli("compare --controllers stanley --tracks 1 --out " + out2).status, 0);
  EXPECT_EQ(nlohmann::json::parse(Slurp(out2 + "/comparison.json"))[0]["arithmetic"]["fingerprint"],
            here.fingerprint);
}

// A policy whose eval/results.json was written with other arithmetic: eval
// says in one line that its numbers will not be the committed ones.
TEST(Cli, EvalOfAPolicyNotesResultsWrittenWithOtherArithmetic) {
  const std::string dir = Tmp("arith_model"), out = Tmp("arith_model_eval");
  ASSERT_EQ(Shell("mkdir -p " + dir + "/eval && cp " + std::string(PATHFOLLOW_SOURCE_DIR) +
                  "/models/default/policy.safetensors " + dir + "/").status,
            0);
  {
    std::ofstream f(dir + "/eval/results.json");
    f << R"({"controller": "ddpg", "arithmetic": {"isa": "x86-64-v4", "compiler": "GCC 99", "eigen": "9.9.9",
            "simd": "AVX512", "fingerprint": "0123456789abcdef"}, "tracks": []})";
  }
  CliRun r = Cli("eval --policy " + dir + "/policy.safetensors --tracks 1 --quiet --out " + out);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("was written by a build with other arithmetic (x86-64-v4, fingerprint 0123456789abcdef"),
            std::string::npos)
      << r.out;
  // The same arithmetic as this build's: nothing to say.
  std::ofstream(dir + "/eval/results.json") << R"({"arithmetic": {"isa": "x", "fingerprint": ")"
                                            << pf::ThisBuildArithmetic().fingerprint << R"("}})";
  r = Cli("eval --policy " + dir + "/policy.safetensors --tracks 1 --quiet --out " + out);
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out.find("other arithmetic"), std::string::npos) << r.out;
}

// robustness.json names its inputs too: each policy and the conditions file
// with their hashes, the test seeds, the config's hash.
TEST(Cli, RobustnessRecordsWhatWasDriven) {
  const std::string policy = std::string(PATHFOLLOW_SOURCE_DIR) + "/models/default/policy.safetensors";
  const std::string conditions = Tmp("prov_conditions.toml"), out = Tmp("prov_robustness");
  {
    std::ofstream f(conditions);
    f << "[[condition]]\nname = \"noise\"\ngroup = \"pose_noise\"\nmagnitude = 0.05\n"
         "set = [\"perturb.pose_noise=0.05\"]\n";
  }
  ASSERT_EQ(Cli("robustness --tracks 1 --policy " + policy + " --conditions " + conditions + " --out " + out).status,
            0);
  const auto p = nlohmann::json::parse(Slurp(out + "/robustness.json"))["provenance"];
  EXPECT_EQ(p["pathfollow_version"], PATHFOLLOW_VERSION);
  EXPECT_NE(p["command"].get<std::string>().find("robustness --tracks 1"), std::string::npos);
  ASSERT_EQ(p["policies"].size(), 1u);
  EXPECT_EQ(p["policies"][0]["file"], policy);
  EXPECT_EQ(p["policies"][0]["sha256"], Sha256Of(policy));
  EXPECT_EQ(p["conditions"]["sha256"], Sha256Of(conditions));
  EXPECT_EQ(p["test_tracks"]["count"], 1);
  EXPECT_EQ(p["config_sha256"], Sha256Of(out + "/config.toml"));
}

TEST(Cli, PathGenerateThenEvalOnThatPath) {
  const std::string csv = Tmp("p.csv"), out = Tmp("eval_path");
  ASSERT_EQ(Cli("path generate --seed 1000000000000 --out " + csv).status, 0);
  EXPECT_EQ(Slurp(csv).substr(0, 10), "x,y,v_ref\n");
  const CliRun r = Cli("eval --controller pure_pursuit --path " + csv + " --quiet --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  // The generated path of test seed 1 is test track 1.
  const CliRun t = Cli("eval --controller pure_pursuit --tracks 1 --quiet --out " + out + "_seed");
  ASSERT_EQ(t.status, 0);
  EXPECT_EQ(Slurp(out + "/track_01.csv"), Slurp(out + "_seed/track_01.csv"));
}

TEST(Cli, CompareOnAUserPath) {
  const std::string csv = Tmp("cmp.csv"), out = Tmp("compare_path"), eval = Tmp("compare_path_eval");
  ASSERT_EQ(Cli("path generate --seed 1000000000002 --out " + csv).status, 0);
  const CliRun r = Cli("compare --controllers pure_pursuit,stanley --path " + csv + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("| pure_pursuit |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| stanley |"), std::string::npos) << r.out;
  ASSERT_EQ(Cli("eval --controller stanley --path " + csv + " --quiet --out " + eval).status, 0);
  EXPECT_FALSE(Slurp(out + "/stanley/track_01.csv").empty());
  EXPECT_EQ(Slurp(out + "/stanley/track_01.csv"), Slurp(eval + "/track_01.csv"));
}

TEST(Cli, CompareFromAFirstSeed) {
  const std::string out = Tmp("compare_seed");
  ASSERT_EQ(Cli("compare --controllers stanley --first-seed 1000000000004 --tracks 1 --out " + out).status, 0);
  const auto j = nlohmann::json::parse(Slurp(out + "/stanley/results.json"));
  ASSERT_EQ(j["tracks"].size(), 1u);
  EXPECT_EQ(j["tracks"][0]["seed"], 1000000000004ULL);
  // The long-format table: a header and one row per controller and track.
  const std::string csv = Slurp(out + "/comparison.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "controller,track,seed,avg_cte,max_cte,avg_abs_dv,max_abs_dv,completion_pct,steps,end_reason");
  EXPECT_EQ(csv.substr(csv.find('\n') + 1, 24), "stanley,1,1000000000004,");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2);
}

TEST(Cli, MalformedPathFileNamesTheLine) {
  const std::string csv = Tmp("bad.csv");
  std::ofstream(csv) << "x,y,v_ref\n0,0,5\n1,zz,5\n";
  const CliRun r = Cli("eval --controller pure_pursuit --path " + csv);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find(csv + ":3: column 2 'zz' is not a number"), std::string::npos) << r.out;
}

TEST(Cli, ConfigFileAndSetAreSavedResolved) {
  const std::string cfg = Tmp("c.toml"), out = Tmp("eval_cfg");
  std::ofstream(cfg) << "[pure_pursuit]\nlfc = 3.0\n";
  ASSERT_EQ(Cli("eval --controller pure_pursuit --tracks 1 --quiet --config " + cfg +
                " --set pure_pursuit.k=0.2 --out " + out).status, 0);
  const std::string saved = Slurp(out + "/config.toml");
  EXPECT_NE(saved.find("lfc = 3.0"), std::string::npos);
  EXPECT_NE(saved.find("k = 0.2"), std::string::npos);
  const CliRun bad = Cli("config --config " + cfg + " --set pure_pursuit.kk=1");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.out.find("unknown key 'pure_pursuit.kk'"), std::string::npos);
}

// `pathfollow config` lists every setting with its help and its range; the
// config.toml saved beside results has the help only (its hash is in them).
TEST(Cli, ConfigListsEverySettingWithItsRange) {
  const CliRun r = Cli("config");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, pf::ConfigToToml(pf::Config{}, pf::TomlComments::kHelpAndRanges));
  EXPECT_NE(r.out.find("# [steps] prediction horizon\n# allowed: [1, 200]\nhorizon = 30\n"), std::string::npos);
  EXPECT_NE(r.out.find("# allowed: \"best\" or \"last\"\nselect_policy = \"best\"\n"), std::string::npos);
  const std::string out = Tmp("eval_listing");
  ASSERT_EQ(Shell("rm -rf " + out).status, 0);
  ASSERT_EQ(Cli("eval --controller pure_pursuit --tracks 1 --quiet --out " + out).status, 0);
  EXPECT_EQ(Slurp(out + "/config.toml"), pf::ConfigToToml(pf::ResolveConfig("", {"eval.tracks=1"})));
}

TEST(Cli, FalsifyAndDomainRejectBadCombinationsAsUsageErrors) {
  const std::string out = Tmp("falsify_bad");
  CliRun r = Cli("falsify --budget 10 --out " + out);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--controller or --policy"), std::string::npos) << r.out;
  r = Cli("falsify --controller stanley --algorithm cmaes --out " + out);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("cmaes"), std::string::npos) << r.out;
  r = Cli("falsify --controller stanley --steer-range 30,10 --out " + out);
  EXPECT_EQ(r.status, 2) << r.out;
  r = Cli("domain --controller stanley --shield --out " + out);
  EXPECT_EQ(r.status, 2) << r.out;
  r = Cli("domain --controller stanley --axis perturb.nonsense --out " + out);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("perturb.nonsense"), std::string::npos) << r.out;
  r = Cli("domain --controller nosuch --out " + out);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("nosuch"), std::string::npos) << r.out;
}

TEST(Cli, FalsifyAndDomainWriteTheirFolders) {
  const std::string f = Tmp("falsify_run");
  CliRun r = Cli("falsify --controller stanley --budget 10 --local-evaluations 5 --keep 2 --out " + f);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("random tracks"), std::string::npos) << r.out;
  for (const char* file : {"/falsify.md", "/falsify.csv", "/falsify.json", "/episodes.csv", "/config.toml",
                           "/tracks/rank_01_path.csv", "/tracks/rank_02_trace.csv"})
    EXPECT_TRUE(std::ifstream(f + file).good()) << file;
  // A saved track is a path file the CLI drives.
  r = Cli("eval --controller stanley --quiet --path " + f + "/tracks/rank_01_path.csv --out " + f + "/eval");
  EXPECT_EQ(r.status, 0) << r.out;
  const std::string d = Tmp("domain_run");
  r = Cli("domain --controller stanley --v-avg 8,16 --steer 20 --axis none --tracks-per-cell 1 --out " + d);
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string csv = Slurp(d + "/domain.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3) << csv;  // header + 2 cells
  EXPECT_TRUE(std::ifstream(d + "/figures/domain_completion_1.svg").good());
}

// ---- output folders and files: one writer, a completion file, no stale files ----

TEST(Cli, OneWriterPerOutputFolderAndNoStaleTrackLogs) {
  const std::string out = Tmp("eval_writer");
  Shell("rm -rf " + out);
  ASSERT_EQ(Cli("eval --controller stanley --tracks 3 --quiet --out " + out).status, 0);
  ASSERT_TRUE(std::ifstream(out + "/track_03.csv").good());
  {
    const pf::RunLock held(out);  // another command writing there
    for (const std::string& cmd : {"eval --controller stanley --tracks 1 --quiet --out " + out,
                                   "compare --controllers stanley --tracks 1 --out " + out,
                                   "robustness --tracks 1 --out " + out}) {
      const CliRun r = Cli(cmd);
      EXPECT_EQ(r.status, 1) << cmd << ": " << r.out;
      EXPECT_NE(r.out.find("is in use by process"), std::string::npos) << r.out;
    }
  }
  EXPECT_TRUE(std::ifstream(out + "/track_03.csv").good()) << "the refused commands left the folder alone";
  // Again with fewer tracks: the earlier run's third track does not stay.
  ASSERT_EQ(Cli("eval --controller pure_pursuit --tracks 1 --quiet --out " + out).status, 0);
  EXPECT_TRUE(std::ifstream(out + "/track_01.csv").good());
  EXPECT_FALSE(std::ifstream(out + "/track_02.csv").good());
  EXPECT_FALSE(std::ifstream(out + "/track_03_path.csv").good());
}

TEST(Cli, AFolderWithoutItsResultFileIsIncompleteForTheReport) {
  const std::string out = Tmp("eval_incomplete");
  Shell("rm -rf " + out);
  ASSERT_EQ(Cli("eval --controller stanley --tracks 1 --quiet --out " + out).status, 0);
  // As a run stopped by a full disk leaves it: the result file is written last.
  std::remove((out + "/results.json").c_str());
  const CliRun r = Cli("report " + out);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("incomplete: the command that wrote it did not finish"), std::string::npos) << r.out;
  EXPECT_TRUE(IsOneLine(r.out)) << r.out;
  // A compare folder: each controller's folder is cleared with it.
  const std::string cmp = Tmp("compare_again");
  Shell("rm -rf " + cmp);
  ASSERT_EQ(Cli("compare --controllers stanley,pure_pursuit --tracks 2 --out " + cmp).status, 0);
  ASSERT_EQ(Cli("compare --controllers stanley --tracks 1 --out " + cmp).status, 0);
  EXPECT_FALSE(std::ifstream(cmp + "/pure_pursuit/results.json").good()) << "a stale controller folder";
  EXPECT_FALSE(std::ifstream(cmp + "/stanley/track_02.csv").good());
  EXPECT_TRUE(std::ifstream(cmp + "/comparison.json").good());
}

// An output that is a link, FIFO or device is refused: the atomic rename
// would replace it with a regular file (as it once did with /dev/full).
TEST(Cli, AnOutputThatIsNotARegularFileIsRefusedAndLeftAsItIs) {
  const std::string d = Tmp("nonregular_out");
  Shell("rm -rf " + d + " && mkdir -p " + d + " && mkfifo " + d + "/fifo && touch " + d + "/target && ln -s " + d +
        "/target " + d + "/link");
  for (const std::string& out : {d + "/fifo", d + "/link"}) {
    const CliRun r = Cli("path generate --seed 1000000000000 --out " + out);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << r.out;
    EXPECT_NE(r.out.find("an output must be a regular file"), std::string::npos) << r.out;
  }
  EXPECT_EQ(Shell("test -p " + d + "/fifo && test -L " + d + "/link && test ! -s " + d + "/target").status, 0);
  const CliRun r = Cli("obs-stats --policy " + std::string(PATHFOLLOW_SOURCE_DIR) +
                       "/models/default/policy.safetensors --episodes 1 --out " + d + "/link");
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_EQ(Shell("test -L " + d + "/link").status, 0);
}

// A file name that is not UTF-8 reaches results.json as U+FFFD, instead of
// failing the write with an internal error.
TEST(Cli, AFileNameThatIsNotUtf8IsRecordedNotAnInternalError) {
  const std::string d = Tmp("not_utf8");
  Shell("rm -rf " + d + " && mkdir -p " + d);
  const std::string path = d + "/\xff.csv";
  ASSERT_EQ(Cli("path generate --seed 1000000000000 --set path.length=80 --out '" + path + "'").status, 0);
  const CliRun r = Cli("eval --controller stanley --quiet --path '" + path + "' --out " + d + "/eval");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(Slurp(d + "/eval/results.json").find("/\xEF\xBF\xBD.csv"), std::string::npos);
}

// An input without an end (or too large for its kind) is a one-line error,
// not std::bad_alloc or a machine out of memory.
TEST(Cli, AnEndlessInputIsRefusedAtItsKindsLimit) {
  for (const std::string& cmd : {std::string("eval --controller stanley --path /dev/zero"),
                                 std::string("eval --policy /dev/zero"), std::string("eval --controller stanley --config /dev/zero"),
                                 std::string("sweep /dev/zero --out ") + Tmp("sweep_zero")}) {
    const CliRun r = Cli(cmd);
    EXPECT_EQ(r.status, 1) << cmd << ": " << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << cmd << ": " << r.out;
    EXPECT_NE(r.out.find("'/dev/zero' is larger than"), std::string::npos) << cmd << ": " << r.out;
  }
}

// ---- a folder of paths (--paths DIR) ----

// The folder's three paths: test tracks 1, 2, 3 (80 m long) written as
// road_a, road_b, road_c.csv, created in another order than their names'
// (the folder is driven in file-name order), beside a file that is not a path.
const char* const kShortPaths = "--set path.length=80";

std::string PathsFolder(const std::string& name) {
  const std::string dir = Tmp(name);
  EXPECT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir + " && echo notes > " + dir + "/README.txt").status, 0);
  for (const auto& [file, k] : std::vector<std::pair<std::string, int>>{{"road_b", 1}, {"road_c", 2}, {"road_a", 0}})
    EXPECT_EQ(Cli("path generate --seed " + std::to_string(1000000000000ULL + k) + " " + kShortPaths + " --out " +
                  dir + "/" + file + ".csv")
                  .status,
              0);
  return dir;
}

// Each line of a CSV without its first `skip` columns.
std::vector<std::string> CsvWithoutColumns(const std::string& csv, int skip) {
  std::vector<std::string> out;
  std::istringstream in(csv);
  for (std::string line; std::getline(in, line);) {
    std::size_t at = 0;
    for (int k = 0; k < skip; ++k) at = line.find(',', at) + 1;
    out.push_back(line.substr(at));
  }
  return out;
}

TEST(Cli, CompareOverAFolderOfPaths) {
  const std::string dir = PathsFolder("paths_compare"), out = Tmp("paths_compare_out");
  const std::string seeds = Tmp("paths_compare_seeds");
  const std::string noise = " --set perturb.pose_noise=0.05 ";
  const CliRun r = Cli("compare --controllers pure_pursuit,stanley --paths " + dir + noise + "--out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("evaluating stanley on 3 paths in " + dir), std::string::npos) << r.out;
  // One row per controller and path, named by the file, in file-name order.
  const std::string csv = Slurp(out + "/comparison.csv");
  const std::vector<std::string> lines = CsvWithoutColumns(csv, 0);
  ASSERT_EQ(lines.size(), 7u) << csv;
  EXPECT_EQ(lines[0].substr(0, 22), "controller,track,path,");
  const char* names[] = {"road_a", "road_b", "road_c"};
  for (int c = 0; c < 2; ++c)
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(lines[1 + 3 * c + k].rfind(std::string(c ? "stanley," : "pure_pursuit,") + std::to_string(k + 1) +
                                               "," + names[k] + ",",
                                           0),
                0u)
          << lines[1 + 3 * c + k];
  // The averages are the means of the rows.
  const auto comparison = nlohmann::json::parse(Slurp(out + "/comparison.json"));
  ASSERT_EQ(comparison.size(), 2u);
  for (int c = 0; c < 2; ++c) {
    const auto j = nlohmann::json::parse(Slurp(out + "/" + comparison[c]["controller"].get<std::string>() +
                                               "/results.json"));
    ASSERT_EQ(j["tracks"].size(), 3u);
    double cte = 0, pct = 0;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(j["tracks"][k]["path"], names[k]);
      EXPECT_FALSE(j["tracks"][k].contains("seed"));
      cte += j["tracks"][k]["avg_cte"].get<double>() / 3;
      pct += j["tracks"][k]["completion_pct"].get<double>() / 3;
    }
    EXPECT_NEAR(j["average"]["avg_cte"].get<double>(), cte, 2e-6);
    EXPECT_NEAR(comparison[c]["average"]["avg_cte"].get<double>(), cte, 2e-6);
    EXPECT_NEAR(comparison[c]["average"]["completion_pct"].get<double>(), pct, 2e-6);
    EXPECT_EQ(comparison[c]["tracks"], 3);
    // What was driven: the folder and every path with its hash.
    const auto p = j["provenance"];
    EXPECT_FALSE(p.contains("test_tracks"));
    EXPECT_FALSE(p.contains("path"));
    EXPECT_EQ(p["paths"]["folder"], dir);
    ASSERT_EQ(p["paths"]["files"].size(), 3u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(p["paths"]["files"][k]["file"], dir + "/" + names[k] + ".csv");
      EXPECT_EQ(p["paths"]["files"][k]["sha256"], Sha256Of(dir + "/" + names[k] + ".csv"));
    }
  }
  const std::string md = Slurp(out + "/stanley/results.md");
  EXPECT_NE(md.find("over 3 paths"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | road_b |"), std::string::npos) << md;
  // The folder holds test tracks 1..3 (sorted by name): driven exactly as
  // the test tracks are, sensor noise included.
  ASSERT_EQ(Cli("compare --controllers pure_pursuit,stanley --tracks 3 " + std::string(kShortPaths) + noise +
                "--out " + seeds)
                .status,
            0);
  EXPECT_EQ(CsvWithoutColumns(csv, 3), CsvWithoutColumns(Slurp(seeds + "/comparison.csv"), 3));
  EXPECT_EQ(Slurp(out + "/stanley/track_02.csv"), Slurp(seeds + "/stanley/track_02.csv"));

  // The report shows a row per path and the averages.
  ASSERT_EQ(Cli("report " + out).status, 0);
  const std::string html = Slurp(out + "/report.html");
  EXPECT_NE(html.find("<h3>Per path</h3>"), std::string::npos);
  for (const char* n : names) EXPECT_NE(html.find("<td>" + std::string(n) + "</td>"), std::string::npos) << n;
  EXPECT_NE(html.find("<td>Avg</td>"), std::string::npos);
  EXPECT_NE(html.find("All controllers on Path road_c"), std::string::npos);  // --track 6 clamps to the last

  // eval --paths too; its report names the rows by path.
  const std::string eval = Tmp("paths_eval_out");
  ASSERT_EQ(Cli("eval --controller pure_pursuit --quiet --paths " + dir + " --out " + eval).status, 0);
  EXPECT_EQ(nlohmann::json::parse(Slurp(eval + "/results.json"))["tracks"][2]["path"], "road_c");
  ASSERT_EQ(Cli("report " + eval).status, 0);
  const std::string eval_html = Slurp(eval + "/report.html");
  EXPECT_NE(eval_html.find("<tr><td>road_a</td>"), std::string::npos);
  EXPECT_NE(eval_html.find("Path road_c (Figure 4)"), std::string::npos);
}

TEST(Cli, RobustnessOverAFolderOfPaths) {
  const std::string dir = PathsFolder("paths_robust"), out = Tmp("paths_robust_out");
  const std::string seeds = Tmp("paths_robust_seeds"), conditions = Tmp("paths_conditions.toml");
  std::ofstream(conditions) << "[[condition]]\nname = \"nominal\"\ngroup = \"nominal\"\n"
                               "[[condition]]\nname = \"noise\"\ngroup = \"pose_noise\"\nmagnitude = 0.1\n"
                               "set = [\"perturb.pose_noise=0.1\", \"perturb.action_delay=0.1\"]\n";
  const CliRun r = Cli("robustness --paths " + dir + " --conditions " + conditions + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(Slurp(out + "/robustness.json"));
  const std::vector<std::string> names = {"road_a", "road_b", "road_c"};
  EXPECT_EQ(j["paths"].get<std::vector<std::string>>(), names);
  EXPECT_EQ(j["tracks"], 3);
  EXPECT_FALSE(j.contains("first_seed"));
  ASSERT_EQ(j["results"].size(), 2 * j["controllers"].size());
  for (const auto& row : j["results"]) {
    ASSERT_EQ(row["tracks"].size(), 3u);
    double cte = 0;
    int completed = 0;
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(row["tracks"][k]["path"], names[k]);
      cte += row["tracks"][k]["avg_cte"].get<double>() / 3;
      completed += row["tracks"][k]["completed"].get<bool>();
    }
    EXPECT_NEAR(row["avg_cte"].get<double>(), cte, 1e-9) << row["controller"];
    EXPECT_EQ(row["completed"], completed);
  }
  const auto p = j["provenance"];
  EXPECT_FALSE(p.contains("test_tracks"));
  EXPECT_EQ(p["paths"]["folder"], dir);
  ASSERT_EQ(p["paths"]["files"].size(), 3u);
  EXPECT_EQ(p["paths"]["files"][1]["sha256"], Sha256Of(dir + "/road_b.csv"));
  EXPECT_NE(Slurp(out + "/robustness.md").find("on 3 paths (road_a, road_b, road_c)"), std::string::npos);
  // The same study on test tracks 1..3 gives the same table; only the % of
  // a path not completed may differ in its last digits (a generated path
  // measures progress along the curve it was resampled from, a file along
  // its chords).
  ASSERT_EQ(Cli("robustness --tracks 3 " + std::string(kShortPaths) + " --conditions " + conditions + " --out " +
                seeds)
                .status,
            0);
  const std::vector<std::string> a = CsvWithoutColumns(Slurp(out + "/robustness.csv"), 0);
  const std::vector<std::string> b = CsvWithoutColumns(Slurp(seeds + "/robustness.csv"), 0);
  ASSERT_EQ(a.size(), b.size());
  int not_completed = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::vector<std::string> fa, fb;
    std::istringstream sa(a[i]), sb(b[i]);
    for (std::string f; std::getline(sa, f, ',');) fa.push_back(f);
    for (std::string f; std::getline(sb, f, ',');) fb.push_back(f);
    ASSERT_EQ(fa.size(), fb.size()) << a[i];
    for (std::size_t k = 0; k < fa.size(); ++k)
      if (k == 6 && i > 0)  // completion_pct
        EXPECT_NEAR(std::stod(fa[k]), std::stod(fb[k]), 0.01) << a[i];
      else
        EXPECT_EQ(fa[k], fb[k]) << a[i] << " vs " << b[i];
    not_completed += i > 0 && fa[5] != "3";
  }
  EXPECT_GT(not_completed, 0);  // the noise condition makes some fail: the comparison covers them

  ASSERT_EQ(Cli("report " + out).status, 0);
  const std::string html = Slurp(out + "/report.html");
  EXPECT_NE(html.find("Per path: conditions completed"), std::string::npos);
  for (const std::string& n : names) EXPECT_NE(html.find("<td>" + n + "</td>"), std::string::npos) << n;
  EXPECT_NE(html.find("<td>Avg</td>"), std::string::npos);
  // The seeds' report has no such table.
  ASSERT_EQ(Cli("report " + seeds).status, 0);
  EXPECT_EQ(Slurp(seeds + "/report.html").find("Per path"), std::string::npos);
}

TEST(Cli, BadFoldersOfPathsAreOneLineErrors) {
  const std::string empty = Tmp("paths_empty"), no_csv = Tmp("paths_no_csv"), bad = Tmp("paths_bad");
  ASSERT_EQ(Shell("rm -rf " + empty + " " + no_csv + " " + bad + " && mkdir -p " + empty + " " + no_csv + "/sub.csv " +
                  bad + " && echo x > " + no_csv + "/notes.txt")
                .status,
            0);
  std::ofstream(bad + "/a.csv") << "x,y,v_ref\n0,0,5\n1,0,5\n2,0,5\n";
  std::ofstream(bad + "/b.csv") << "x,y,v_ref\n0,0,5\n1,zz,5\n";
  const std::vector<std::pair<std::string, std::string>> core = {
      {"compare --paths " + empty, empty + ": the folder is empty"},
      {"robustness --paths " + empty, empty + ": the folder is empty"},
      {"eval --controller stanley --paths " + no_csv, no_csv + ": no *.csv file in the folder"},
      {"compare --paths " + Tmp("paths_missing"), Tmp("paths_missing") + ": no such folder"},
      {"compare --paths " + bad + "/a.csv", bad + "/a.csv: not a folder"},
      {"compare --paths " + bad, bad + "/b.csv:3: column 2 'zz' is not a number"},
      {"robustness --paths " + bad, bad + "/b.csv:3: column 2 'zz' is not a number"}};
  for (const auto& [args, message] : core) {
    const CliRun r = Cli(args + " --out " + Tmp("paths_never"));
    EXPECT_EQ(r.status, 1) << args << ": " << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << args << ": " << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << ": " << r.out;
  }
  for (const std::string& args :
       {"compare --paths " + bad + " --tracks 2", "robustness --paths " + bad + " --first-seed 1000000000000",
        "eval --controller stanley --paths " + bad + " --path " + bad + "/a.csv", std::string("compare --paths ''"),
        "robustness --path " + bad + "/a.csv"}) {
    const CliRun r = Cli(args + " --out " + Tmp("paths_never"));
    EXPECT_EQ(r.status, 2) << args << ": " << r.out;
    EXPECT_TRUE(IsOneLine(r.out)) << args << ": " << r.out;
  }
  EXPECT_NE(Shell("test -e " + Tmp("paths_never")).status, 0);
}

}  // namespace
