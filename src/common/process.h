// Running an external program (rsvg-convert, ffmpeg, sbatch, squeue, ...)
// without a shell: each argument reaches the program as one argv entry, so
// nothing in a file name or setting is interpreted by a shell, and file
// names are passed so that the program cannot read them as options.
#pragma once

#include <string>
#include <vector>

namespace pf {

struct ToolRun {
  int status = -1;     // exit status; 128 + signal if a signal ended it; -1 if it could not start
  std::string output;  // its stdout (empty unless asked for)
  std::string errors;  // its stderr, at most the last 4 KiB
  // The last non-empty line of `errors`, or "(no message)": what a one-line error quotes.
  std::string LastError() const;
};

// Runs argv[0] (looked up on PATH) with argv[1..], stdin from /dev/null.
// Its stdout is kept in .output if `keep_output`, else discarded; its stderr
// is kept in .errors. Never throws for a program that fails or is missing
// (.status says so).
ToolRun RunTool(const std::vector<std::string>& argv, bool keep_output = false);

// Whether `name` is an executable on PATH.
bool ToolOnPath(const std::string& name);

// A file name as a program's operand: "./-x.gif" for "-x.gif", which a
// program would read as an option; other names unchanged.
std::string AsOperand(const std::string& path);

}  // namespace pf
