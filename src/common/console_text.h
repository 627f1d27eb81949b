// What the commands print on the console. Result files (results.md,
// comparison.md, robustness.md, ...) are Markdown; on a terminal the same
// document is shown as plain text: tables as aligned columns, no `\|`
// escapes, backticks or `**`, bold as the terminal's bold (unless NO_COLOR
// is set or TERM is "dumb"). Printed into a pipe or a file, stdout carries
// the Markdown unchanged, so `pathfollow eval ... > table.md` is a Markdown
// file.
#pragma once

#include <cstdio>
#include <string>

namespace pf {

// The plain-text form of a Markdown document of the kind the commands write:
// paragraphs, `#` headings, `|` tables with a `---` rule row, `**bold**`,
// `code` spans. `bold_escapes`: show bold as ANSI bold (ESC[1m ... ESC[22m);
// otherwise bold text is shown as it is.
std::string PlainTextOfMarkdown(const std::string& markdown, bool bold_escapes);

// Whether `stream` is a terminal.
bool IsTerminal(std::FILE* stream);

// Prints a Markdown document on stdout: as PlainTextOfMarkdown when stdout
// is a terminal, unchanged otherwise.
void PrintDocument(const std::string& markdown);

}  // namespace pf
