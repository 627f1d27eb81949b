// pathfollow: the command-line front end; the commands are in cli/entry.h.
#include "cli/entry.h"

int main(int argc, char** argv) { return pf::cli::Main(argc, argv); }
