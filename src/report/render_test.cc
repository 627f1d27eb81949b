#include "report/render.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "support/text_test_support.h"

#include "common/error.h"
#include "common/io.h"
#include "common/process.h"
#include "config/controller_factory.h"
#include "eval/results_io.h"

namespace pf {
namespace {

std::string OneTrackEval(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/render_" + name;
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.eval.tracks = 1;
  PathFollowEnv env = MakeEnv(cfg);
  std::unique_ptr<Controller> c = MakeController("stanley", cfg);
  WriteEvalResults(EvaluateOnSeeds(*c, env, cfg.eval, true), dir);
  return dir;
}

TEST(Render, AnimatedSvgFollowsTheCarWithItsLookahead) {
  const std::string dir = OneTrackEval("svg");
  RenderOptions o;
  o.dir = dir;
  o.out = dir + "/track.svg";
  o.seconds = 3.0;
  EXPECT_EQ(RenderTrack(o), 31) << "3 s at 10 frames/s, both ends";
  const std::string svg = ReadFile(o.out);
  const std::size_t views = svg.find("attributeName=\"viewBox\"");
  ASSERT_NE(views, std::string::npos);
  const std::size_t values = svg.find("values=\"", views) + 8;
  EXPECT_EQ(std::count(svg.begin() + static_cast<std::ptrdiff_t>(values),
                       svg.begin() + static_cast<std::ptrdiff_t>(svg.find('"', values)), ';'),
            30);
  // The look-ahead: 25 waypoints per frame.
  const std::size_t look = svg.find("class=\"lookahead\"");
  ASSERT_NE(look, std::string::npos);
  const std::size_t pts = svg.find("points=\"", look) + 8;
  const std::string first = svg.substr(pts, svg.find('"', pts) - pts);
  EXPECT_EQ(std::count(first.begin(), first.end(), ','), 25);
  EXPECT_EQ(CountOf(svg, "<animateTransform"), 2u);
  EXPECT_NE(svg.find("track 1, stanley"), std::string::npos);
}

TEST(Render, GifAndMp4WithFfmpeg) {
  if (std::system("command -v ffmpeg > /dev/null 2>&1 && command -v rsvg-convert > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "ffmpeg or rsvg-convert missing (scripts/install_deps.sh installs them)";
  const std::string dir = OneTrackEval("video");
  RenderOptions o;
  o.dir = dir;
  o.seconds = 1.0;
  o.width = 320;
  o.height = 240;
  o.out = dir + "/track.gif";
  EXPECT_EQ(RenderTrack(o), 11);
  EXPECT_EQ(ReadFile(o.out).substr(0, 6), "GIF89a");
  o.out = dir + "/track.mp4";
  EXPECT_EQ(RenderTrack(o), 11);
  const std::string mp4 = ReadFile(o.out);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp");
  EXPECT_FALSE(std::filesystem::exists(o.out + ".frames.tmp")) << "the frames are removed";
}

// A .gif reports its frames on the progress stream: plain lines (the stream
// is a file, not a terminal), the last one N/N, then the encoding.
TEST(Render, GifReportsItsFramesAndTheEncoding) {
  if (!ToolOnPath("ffmpeg") || !ToolOnPath("rsvg-convert"))
    GTEST_SKIP() << "ffmpeg or rsvg-convert missing (scripts/install_deps.sh installs them)";
  const std::string dir = OneTrackEval("progress");
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  RenderOptions o;
  o.dir = dir;
  o.seconds = 1.0;
  o.width = 320;
  o.height = 240;
  o.out = dir + "/track.gif";
  o.progress = log;
  const int frames = RenderTrack(o);
  std::string out;
  std::rewind(log);
  for (int c; (c = std::fgetc(log)) != EOF;) out += static_cast<char>(c);
  std::fclose(log);
  EXPECT_NE(out.find("render: frame 2/" + std::to_string(frames) + ", "), std::string::npos) << out;
  EXPECT_NE(out.find(", ETA "), std::string::npos) << out;
  EXPECT_NE(out.find("render: frame " + std::to_string(frames) + "/" + std::to_string(frames) + ", "),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("render: encoding " + o.out + " with ffmpeg\n"), std::string::npos) << out;
  EXPECT_EQ(out.find('\r'), std::string::npos) << "not a terminal: no redrawn line";
}

// An eval over a folder of paths names the track by its file.
TEST(Render, APathOfAFolderIsNamedByItsFile) {
  const std::string dir = ::testing::TempDir() + "/render_named";
  std::filesystem::remove_all(dir);
  Config cfg;
  cfg.path.length = 80;
  PathFollowEnv env = MakeEnv(cfg);
  env.Reset(kTestSeedBase);
  std::unique_ptr<Controller> c = MakeController("stanley", cfg);
  WriteEvalResults(EvaluateOnPaths(*c, env, {NamedPath{"ring_road", dir + "/ring_road.csv", env.path()}}, true), dir);
  RenderOptions o;
  o.dir = dir;
  o.out = dir + "/track.svg";
  o.seconds = 1.0;
  RenderTrack(o);
  EXPECT_NE(ReadFile(o.out).find(">ring_road, stanley ("), std::string::npos);
}

// A name from results.json reaches the SVG escaped: no markup of its own.
TEST(Render, NamesFromTheResultsFileAreEscaped) {
  const std::string dir = OneTrackEval("escape");
  std::string results = ReadFile(dir + "/results.json");
  const std::string name = "\"controller\": \"stanley\"";
  ASSERT_NE(results.find(name), std::string::npos);
  results.replace(results.find(name), name.size(), "\"controller\": \"<script>alert(1)</script>\\u0001\"");
  WriteFileAtomic(dir + "/results.json", results);
  RenderOptions o;
  o.dir = dir;
  o.out = dir + "/track.svg";
  o.seconds = 1.0;
  RenderTrack(o);
  const std::string svg = ReadFile(o.out);
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  EXPECT_NE(svg.find("track 1, &lt;script&gt;alert(1)&lt;/script&gt;\xEF\xBF\xBD"), std::string::npos);
}

// A file name a tool would read as an option ("-x.gif") is still a file name.
TEST(Render, AnOutputNamedLikeAnOptionIsWrittenAsAFile) {
  if (!ToolOnPath("ffmpeg") || !ToolOnPath("rsvg-convert"))
    GTEST_SKIP() << "ffmpeg or rsvg-convert missing (scripts/install_deps.sh installs them)";
  const std::string dir = OneTrackEval("dash");
  const std::filesystem::path cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir);
  RenderOptions o;
  o.dir = ".";
  o.seconds = 0.5;
  o.width = 64;
  o.height = 48;
  o.out = "-x.gif";
  int frames = 0;
  std::string error;
  try {
    frames = RenderTrack(o);
  } catch (const Error& e) {
    error = e.what();
  }
  std::filesystem::current_path(cwd);
  EXPECT_EQ(error, "");
  EXPECT_EQ(frames, 6);
  EXPECT_EQ(ReadFile(dir + "/-x.gif").substr(0, 6), "GIF89a");
}

TEST(Render, BadInputsAreErrors) {
  const std::string dir = OneTrackEval("bad");
  RenderOptions o;
  o.dir = dir;
  o.out = dir + "/track.png";
  EXPECT_THROW(RenderTrack(o), Error);
  o.out = dir + "/track.svg";
  o.track = 2;
  try {
    RenderTrack(o);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("track_02.csv"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(FileExists(o.out));
}

}  // namespace
}  // namespace pf
