// Smoke runs of the real CLI binary: exit codes, one-line errors, output files.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

namespace {

struct CliRun {
  int status;
  std::string out;  // stdout + stderr
};

CliRun Cli(const std::string& args) {
  const std::string cmd = std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

std::string Slurp(const std::string& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Tmp(const std::string& name) { return ::testing::TempDir() + "/cli_" + name; }

TEST(Cli, HelpForEverySubcommand) {
  EXPECT_EQ(Cli("--help").status, 0);
  for (const char* sub : {"eval", "compare", "path generate", "config"}) {
    const CliRun r = Cli(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_NE(r.out.find("usage:"), std::string::npos) << sub;
  }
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
  for (const char* f : {"results.json", "results.md", "results.csv", "config.toml", "track_01.csv",
                        "track_01_path.csv", "track_02.csv", "track_02_path.csv"}) {
    const std::string fa = Slurp(a + "/" + f);
    EXPECT_FALSE(fa.empty()) << f;
    EXPECT_EQ(fa, Slurp(b + "/" + f)) << f;
  }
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

}  // namespace
