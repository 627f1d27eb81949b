// What a user sees on the console: plain text on a terminal, Markdown in a
// pipe; protected default output folders; one-line errors with suggestions.
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/shell_test_support.h"

namespace {

std::string Cli() { return PATHFOLLOW_CLI; }

std::string Dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/console_" + name + "_" + std::to_string(::getpid());
  pf::RunShell("rm -rf '" + d + "' && mkdir -p '" + d + "'");
  return d;
}

// The command run on a pseudo-terminal (util-linux `script`), as a user at
// a terminal runs it; stdout and stderr together, with the terminal's CRLF.
pf::ShellRun OnTerminal(const std::string& dir, const std::string& args) {
  return pf::RunShell("cd '" + dir + "' && TERM=xterm NO_COLOR= script -qec \"" + Cli() + " " + args +
                      "\" /dev/null");
}

TEST(Console, ATerminalGetsPlainTextAPipeGetsMarkdown) {
  const std::string dir = Dir("tty");
  const pf::ShellRun tty = OnTerminal(dir, "eval --controller stanley --tracks 1 --out e1");
  ASSERT_EQ(tty.status, 0) << tty.out;
  EXPECT_NE(tty.out.find("Performance of stanley over 1 test track\r\n"), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find("\\|"), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find("**"), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find('`'), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find("| Track"), std::string::npos) << tty.out;
  EXPECT_EQ(tty.out.find("|---"), std::string::npos) << tty.out;
  EXPECT_NE(tty.out.find("Avg |Δv| [m/s]"), std::string::npos) << tty.out;
  EXPECT_NE(tty.out.find("\x1b[1mAvg\x1b[22m"), std::string::npos) << tty.out;  // bold on a terminal

  const pf::ShellRun pipe = pf::RunShell("cd '" + dir + "' && " + Cli() + " eval --controller stanley --tracks 1 --out e2");
  ASSERT_EQ(pipe.status, 0);
  EXPECT_NE(pipe.out.find("Performance of `stanley` over 1 test track\n"), std::string::npos) << pipe.out;
  EXPECT_NE(pipe.out.find("| **Avg** |"), std::string::npos) << pipe.out;
  // The file is Markdown whatever the console shows.
  std::ifstream md(dir + "/e1/results.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_EQ(ss.str(), pipe.out);

  const pf::ShellRun no_color =
      pf::RunShell("cd '" + dir + "' && NO_COLOR=1 script -qec \"" + Cli() + " eval --controller stanley --tracks 1 --out e3\" /dev/null");
  EXPECT_EQ(no_color.out.find('\x1b'), std::string::npos) << no_color.out;
}

TEST(Console, CompareAndRobustnessKeepTheirDefaultFolderUnlessForced) {
  const std::string dir = Dir("default_out");
  const std::string cd = "cd '" + dir + "' && " + Cli();
  ASSERT_EQ(pf::RunShell(cd + " compare --controllers stanley --tracks 1 >/dev/null 2>&1").status, 0);
  const pf::ShellRun again = pf::RunShell(cd + " compare --controllers stanley --tracks 1 2>&1");
  EXPECT_NE(again.status, 0);
  EXPECT_EQ(again.out,
            "pathfollow: runs/compare already holds results; pass --out DIR for a new folder or --force to "
            "overwrite it\n");
  EXPECT_EQ(pf::RunShell(cd + " compare --controllers stanley --tracks 1 --force >/dev/null 2>&1").status, 0);
  EXPECT_EQ(pf::RunShell(cd + " compare --controllers stanley --tracks 1 --out runs/compare >/dev/null 2>&1").status, 0);
  EXPECT_NE(pf::RunShell(cd + " compare --tracks 1 --out x --force 2>&1").status, 0);  // --force is for the default

  const std::string grid = dir + "/one.toml";
  std::ofstream(grid) << "[[condition]]\nname = \"nominal\"\ngroup = \"nominal\"\nmagnitude = 0\nset = []\n";
  ASSERT_EQ(pf::RunShell(cd + " robustness --tracks 1 --conditions one.toml >/dev/null 2>&1").status, 0);
  const pf::ShellRun rob = pf::RunShell(cd + " robustness --tracks 1 --conditions one.toml 2>&1");
  EXPECT_NE(rob.status, 0);
  EXPECT_NE(rob.out.find("runs/robustness already holds results"), std::string::npos) << rob.out;
}

TEST(Console, NotANumberIsSaidSoAndTyposGetASuggestion) {
  const pf::ShellRun ten = pf::RunShell(Cli() + " eval --controller stanley --tracks ten 2>&1");
  EXPECT_EQ(ten.status, 2);
  EXPECT_EQ(ten.out, "pathfollow: eval: --tracks: 'ten' is not an integer (see pathfollow eval --help)\n");
  const pf::ShellRun big = pf::RunShell(Cli() + " eval --controller stanley --tracks 10001 2>&1");
  EXPECT_EQ(big.out, "pathfollow: eval: --tracks: 10001 is out of range: 1..10000 (see pathfollow eval --help)\n");
  const pf::ShellRun fps = pf::RunShell(Cli() + " render --fps 1e400 --out x.svg 2>&1");
  EXPECT_NE(fps.out.find("'1e400' is not a number"), std::string::npos) << fps.out;

  const pf::ShellRun stanly = pf::RunShell(Cli() + " eval --controller stanly --tracks 1 2>&1");
  EXPECT_EQ(stanly.out, "pathfollow: unknown controller 'stanly' (did you mean stanley?)\n");
  const pf::ShellRun gama = pf::RunShell(Cli() + " eval --controller stanley --tracks 1 --set ddpg.gama=0.9 2>&1");
  EXPECT_EQ(gama.out, "pathfollow: --set ddpg.gama=0.9: unknown key 'ddpg.gama' (did you mean ddpg.gamma?)\n");
  const pf::ShellRun far = pf::RunShell(Cli() + " eval --controller lqr --tracks 1 2>&1");
  EXPECT_EQ(far.out, "pathfollow: unknown controller 'lqr' (known: pure_pursuit, stanley, mpc)\n");
}

}  // namespace

namespace {

TEST(Console, LongCommandsShowElapsedTimeAndTheTimeLeft) {
  const std::string dir = Dir("eta");
  const std::string cd = "cd '" + dir + "' && " + Cli();
  std::ofstream(dir + "/one.toml") << "[[condition]]\nname = \"nominal\"\ngroup = \"nominal\"\nmagnitude = 0\nset = []\n";
  const pf::ShellRun rob = pf::RunShell(cd + " robustness --tracks 1 --conditions one.toml --out r 2>&1 >/dev/null");
  ASSERT_EQ(rob.status, 0) << rob.out;
  EXPECT_NE(rob.out.find("[1/"), std::string::npos) << rob.out;
  EXPECT_NE(rob.out.find(", ETA "), std::string::npos) << rob.out;  // before the last row
  const pf::ShellRun cmp = pf::RunShell(cd + " compare --tracks 1 --out c 2>&1 >/dev/null");
  EXPECT_NE(cmp.out.find("[2/3] evaluating stanley"), std::string::npos) << cmp.out;
  EXPECT_NE(cmp.out.find(", ETA "), std::string::npos) << cmp.out;
  const pf::ShellRun fz = pf::RunShell(cd + " falsify --controller stanley --budget 20 --out f 2>&1 >/dev/null");
  ASSERT_EQ(fz.status, 0) << fz.out;
  EXPECT_NE(fz.out.find("/40] screening done · "), std::string::npos) << fz.out;
  EXPECT_NE(fz.out.find("[40/40] random tracks done · "), std::string::npos) << fz.out;
}

}  // namespace
