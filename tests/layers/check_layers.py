#!/usr/bin/env python3
"""Checks that the include graph of src/ follows docs/architecture.md.

The document's table names every folder of src/ and the folders it may
include. This script fails, naming the file and line, on:
  - an #include "folder/file.h" of a folder the including folder may not
    include (an include that runs upward or sideways),
  - an include of a file that does not exist,
  - test support (tests/support) included outside a *_test.cc file, or a
    support header that includes (directly or through other support
    headers) a folder the including test's folder may not include,
  - a folder of src/ missing from the table, or a table row without a folder,
  - a cycle in the table itself (a declared layering that is not one).
Usage: check_layers.py REPO_ROOT
"""
import os
import re
import sys

ROW = re.compile(r"^\|\s*`([a-z_]+)/`\s*\|[^|]*\|([^|]*)\|\s*$")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def read_layers(doc_path):
    """The table of docs/architecture.md: folder -> set of folders it may include."""
    allowed = {}
    with open(doc_path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            m = ROW.match(line.rstrip("\n"))
            if not m:
                continue
            folder, may = m.group(1), m.group(2)
            if folder in allowed:
                sys.exit(f"{doc_path}:{n}: folder {folder}/ listed twice")
            allowed[folder] = set(re.findall(r"`([a-z_]+)/`", may))
    if not allowed:
        sys.exit(f"{doc_path}: no layer table (rows like | `common/` | owns | `nn/`, ... |)")
    return allowed


def find_cycle(allowed):
    """A cycle of the declared graph as a list of folders, or None."""
    state = {}
    stack = []

    def visit(node):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(allowed.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if state.get(nxt) is None:
                found = visit(nxt)
                if found:
                    return found
        state[node] = 2
        stack.pop()
        return None

    for node in sorted(allowed):
        if state.get(node) is None:
            found = visit(node)
            if found:
                return found
    return None


def support_includes(support_root, inc, seen=None):
    """The src/ includes a support header makes, directly or through other
    support headers: a list of (header, line, included path)."""
    seen = set() if seen is None else seen
    if inc in seen:
        return []
    seen.add(inc)
    out = []
    path = os.path.join(support_root, inc)
    if not os.path.exists(path):
        return out
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if not m or "/" not in m.group(1):
                continue
            if m.group(1).startswith("support/"):
                out += support_includes(support_root, m.group(1), seen)
            else:
                out.append((inc, n, m.group(1)))
    return out


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", ".."))
    doc = os.path.join(root, "docs", "architecture.md")
    src = os.path.join(root, "src")
    support = os.path.join(root, "tests")
    allowed = read_layers(doc)
    errors = []

    for folder, may in sorted(allowed.items()):
        for other in sorted(may):
            if other not in allowed:
                errors.append(f"docs/architecture.md: {folder}/ may include {other}/, which has no row")
    cycle = find_cycle(allowed)
    if cycle:
        errors.append("docs/architecture.md: the declared layers have a cycle: " + " -> ".join(cycle))

    folders = sorted(d for d in os.listdir(src) if os.path.isdir(os.path.join(src, d)))
    for d in folders:
        if d not in allowed:
            errors.append(f"src/{d}/: not in docs/architecture.md's table")
    for d in allowed:
        if d not in folders:
            errors.append(f"docs/architecture.md: {d}/ is not a folder of src/")

    checked = 0
    for d in folders:
        for dirpath, _, names in os.walk(os.path.join(src, d)):
            for name in sorted(names):
                if not name.endswith((".h", ".cc")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, root)
                is_test = name.endswith("_test.cc")
                with open(path, encoding="utf-8") as f:
                    for n, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        checked += 1
                        inc = m.group(1)
                        if "/" not in inc:  # a file beside this one
                            if not os.path.exists(os.path.join(dirpath, inc)):
                                errors.append(f"{rel}:{n}: #include \"{inc}\": no such file beside it")
                            continue
                        target = inc.split("/", 1)[0]
                        if target == "support":
                            if not is_test and not name.endswith("_test.h"):
                                errors.append(f"{rel}:{n}: #include \"{inc}\": test support outside a test")
                            elif not os.path.exists(os.path.join(support, inc)):
                                errors.append(f"{rel}:{n}: #include \"{inc}\": no such file in tests/")
                            else:
                                for header, hn, sub in support_includes(support, inc):
                                    t = sub.split("/", 1)[0]
                                    if t != d and t not in allowed.get(d, set()):
                                        errors.append(f"{rel}:{n}: #include \"{inc}\" includes \"{sub}\" "
                                                      f"(tests/{header}:{hn}): {d}/ may not include {t}/")
                            continue
                        if not os.path.exists(os.path.join(src, inc)):
                            errors.append(f"{rel}:{n}: #include \"{inc}\": no such file in src/")
                            continue
                        if target != d and target not in allowed.get(d, set()):
                            errors.append(f"{rel}:{n}: #include \"{inc}\": {d}/ may not include {target}/ "
                                          f"(docs/architecture.md)")
    for e in errors:
        print(e)
    if errors:
        print(f"check_layers: {len(errors)} problem(s)")
        return 1
    print(f"check_layers: {checked} includes in {len(folders)} folders follow docs/architecture.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
