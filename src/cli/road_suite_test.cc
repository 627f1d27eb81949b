// `pathfollow path import` through the binary, and the real-road suite of
// tracks/roads/: each segment is what scripts/build_road_suite.sh's import
// writes (cut again here from the shipped map), 300-500 m long, and the MPC
// completes it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/shell_test_support.h"
#include "track/path.h"

namespace {

pf::ShellRun Cli(const std::string& args) { return pf::RunShell(std::string(PATHFOLLOW_CLI) + " " + args + " 2>&1"); }

std::string Slurp(const std::string& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

const std::string kRoads = std::string(PATHFOLLOW_SOURCE_DIR) + "/tracks/roads";

TEST(PathImport, WritesTheLaneAndRefusesBadInputInOneLine) {
  const std::string dir = ::testing::TempDir() + "/path_import";
  ASSERT_EQ(pf::RunShell("mkdir -p " + dir).status, 0);
  const std::string map = kRoads + "/sources/curve_r100.xodr";
  pf::ShellRun r = Cli("path import " + map + " --out " + dir + "/p.csv --length 300 --spacing 2");
  ASSERT_EQ(r.status, 0) << r.out;
  const pf::Path p = pf::LoadPathCsv(dir + "/p.csv");
  EXPECT_EQ(p.size(), 151u);
  EXPECT_NEAR(p.length(), 300.0, 1e-3);
  std::ofstream(dir + "/bad.xodr") << "<OpenDRIVE>\n<road id=\"1\">\n<planView>\n"
                                      "<geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" length=\"10\"><arc/></geometry>\n"
                                      "</planView></road></OpenDRIVE>\n";
  for (const std::string& bad : {"path import " + dir + "/bad.xodr --out " + dir + "/q.csv",
                                 "path import " + map + " --out " + dir + "/q.csv --road 99",
                                 "path import " + map + " --out " + dir + "/q.csv --from 5000",
                                 "path import /no/such.xodr --out " + dir + "/q.csv",
                                 "path import " + map + " --out " + dir + "/q.csv --spacing 0",
                                 "path import " + map + " --out " + dir + "/q.csv --lane 7"}) {
    r = Cli(bad);
    EXPECT_NE(r.status, 0) << bad;
    EXPECT_EQ(r.out.rfind("pathfollow: ", 0), 0u) << bad << ": " << r.out;
    EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << bad << ": " << r.out;
  }
  EXPECT_NE(Cli("path import " + dir + "/bad.xodr --out " + dir + "/q.csv")
                .out.find("bad.xodr:4: <arc>: attribute \"curvature\" is missing"),
            std::string::npos);
  EXPECT_NE(pf::RunShell("test -e " + dir + "/q.csv").status, 0);  // nothing written
}

TEST(RoadSuite, EverySegmentIsItsImportAndTheMpcCompletesIt) {
  const std::string dir = ::testing::TempDir() + "/road_suite";
  ASSERT_EQ(pf::RunShell("rm -rf " + dir + " && mkdir -p " + dir).status, 0);
  std::ifstream manifest(kRoads + "/sources/segments.csv");
  ASSERT_TRUE(manifest) << kRoads << "/sources/segments.csv";
  std::string line;
  std::getline(manifest, line);
  ASSERT_EQ(line, "name,map,road,lane,from,length,class,speed,max_lateral_accel");
  std::set<std::string> names, classes;
  while (std::getline(manifest, line)) {
    const std::vector<std::string> f = Split(line);
    ASSERT_EQ(f.size(), 9u) << line;
    const std::string& name = f[0];
    names.insert(name);
    classes.insert(f[6]);
    std::string roads = f[2];  // a chain as "2+14+0"
    std::replace(roads.begin(), roads.end(), '+', ',');
    std::string args = "path import " + kRoads + "/sources/" + f[1] + ".xodr --out " + dir + "/" + name +
                       ".csv --road " + roads + " --from " + f[4] + " --length " + f[5] + " --max-lateral-accel " +
                       f[8];
    if (f[3] != "-") args += " --lane " + f[3];
    if (f[7] != "-") args += " --speed " + f[7];
    const pf::ShellRun imp = Cli(args);
    ASSERT_EQ(imp.status, 0) << name << ": " << imp.out;
    const std::string shipped = kRoads + "/" + name + ".csv";
    // The same waypoints: to the last bit in a build with the arithmetic
    // that wrote them (docs/arithmetic.md), to 1e-9 in any other (an ISA
    // level without FMA rounds the evaluation differently).
    const pf::Path p = pf::LoadPathCsv(shipped);
    const pf::Path again = pf::LoadPathCsv(dir + "/" + name + ".csv");
    ASSERT_EQ(again.size(), p.size()) << name << " differs from a new import";
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_NEAR(again.x[i], p.x[i], 1e-9) << name << " waypoint " << i;
      ASSERT_NEAR(again.y[i], p.y[i], 1e-9) << name << " waypoint " << i;
      ASSERT_NEAR(again.v_ref[i], p.v_ref[i], 1e-9) << name << " waypoint " << i;
    }
    EXPECT_GE(p.length(), 299.0) << name;
    EXPECT_LE(p.length(), 500.0) << name;
    const pf::ShellRun ev = Cli("eval --controller mpc --path " + shipped + " --quiet --out " + dir + "/eval_" + name);
    ASSERT_EQ(ev.status, 0) << name << ": " << ev.out;
    const std::string results = Slurp(dir + "/eval_" + name + "/results.csv");
    const std::vector<std::string> header = Split(results.substr(0, results.find('\n')));
    const std::vector<std::string> row = Split(results.substr(results.find('\n') + 1));
    ASSERT_EQ(header.size(), row.size()) << results;
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == "completion_pct") {
        EXPECT_EQ(std::stod(row[i]), 100.0) << name;
      }
      if (header[i] == "end_reason") {
        EXPECT_EQ(row[i].substr(0, 14), "path_completed") << name;
      }
    }
  }
  EXPECT_GE(names.size(), 30u);
  EXPECT_EQ(classes, (std::set<std::string>{"highway", "rural", "track", "urban"}));
  // The folder holds exactly the segments the manifest lists.
  const pf::ShellRun ls = pf::RunShell("ls " + kRoads + " | grep '\\.csv$' | wc -l");
  EXPECT_EQ(std::stoul(ls.out), names.size());
}

}  // namespace
