// `pathfollow render DIR --track N --out FILE`: an animation of the car
// driving one track of an evaluation, from its logs (track_NN.csv: t, x, y,
// theta, s; track_NN_path.csv: the reference). The view follows the car and
// shows the reference path, the driven line, the car (its rear axle at the
// logged pose) and the look-ahead waypoints the controller is given: the
// kLookaheadWaypoints waypoints past the car's arc position, as in the
// observation (docs/environment.md).
//
// FILE.svg is an animated SVG (SMIL; plays in any browser, needs nothing);
// FILE.gif and FILE.mp4 are frames rendered as SVG, converted by
// rsvg-convert and encoded by ffmpeg (Debian librsvg2-bin and ffmpeg,
// scripts/install_deps.sh).
#pragma once

#include <cstdio>
#include <string>

namespace pf {

struct RenderOptions {
  std::string dir;        // an eval folder (track_NN.csv) or a training run (RUN/eval/)
  int track = 1;          // 1-based
  std::string out;        // .svg, .gif or .mp4
  double fps = 10.0;      // frames per second of the animation, 1..60
  double speed = 1.0;     // playback speed (2: twice real time), 0.1..100
  double seconds = 0.0;   // only the first this many seconds of the drive (0: all)
  double view_m = 50.0;   // width of the view around the car [m], 5..1000
  int width = 640, height = 480;  // pixels (even, for mp4)
  // Where a .gif or .mp4 reports its frames (k/N and an ETA, one line
  // redrawn on a terminal, plain lines otherwise); nullptr: silent.
  std::FILE* progress = stderr;

  std::string Validate() const;
};

// Writes opts.out (atomically) and returns the number of frames. Throws
// pf::Error on missing logs, an unknown extension or a missing tool.
int RenderTrack(const RenderOptions& opts);

}  // namespace pf
