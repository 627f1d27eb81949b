#!/usr/bin/env python3
"""The layer check fails where it should: on small trees built here."""
import os
import subprocess
import sys
import tempfile
import unittest

CHECK = os.path.join(os.path.dirname(os.path.abspath(__file__)), "check_layers.py")

TABLE = """| folder | owns | may include |
|---|---|---|
| `low/` | the bottom | — |
| `high/` | the top | `low/` |
"""


def tree(files):
    root = tempfile.mkdtemp(prefix="layers_")
    for rel, text in files.items():
        path = os.path.join(root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    return root


def run(root):
    p = subprocess.run([sys.executable, CHECK, root], capture_output=True, text=True)
    return p.returncode, p.stdout


class CheckLayers(unittest.TestCase):
    def base(self):
        return {"docs/architecture.md": TABLE, "src/low/a.h": "#pragma once\n",
                "src/high/b.h": '#include "low/a.h"\n'}

    def test_a_tree_that_follows_its_table_passes(self):
        code, out = run(tree(self.base()))
        self.assertEqual(code, 0, out)

    def test_an_upward_include_fails_naming_file_and_line(self):
        files = self.base()
        files["src/low/c.cc"] = '// x\n#include "high/b.h"\n'
        code, out = run(tree(files))
        self.assertEqual(code, 1)
        self.assertIn('src/low/c.cc:2: #include "high/b.h": low/ may not include high/', out)

    def test_a_cycle_in_the_table_fails(self):
        files = self.base()
        files["docs/architecture.md"] = TABLE.replace("| the bottom | — |", "| the bottom | `high/` |")
        code, out = run(tree(files))
        self.assertEqual(code, 1)
        self.assertIn("cycle", out)

    def test_a_folder_without_a_row_fails(self):
        files = self.base()
        files["src/other/d.h"] = "#pragma once\n"
        code, out = run(tree(files))
        self.assertEqual(code, 1)
        self.assertIn("src/other/: not in docs/architecture.md's table", out)

    def test_test_support_only_in_tests_and_checked_through(self):
        files = self.base()
        files["tests/support/helper.h"] = '#include "high/b.h"\n'
        files["src/low/e.cc"] = '#include "support/helper.h"\n'
        files["src/low/f_test.cc"] = '#include "support/helper.h"\n'
        code, out = run(tree(files))
        self.assertEqual(code, 1)
        self.assertIn("src/low/e.cc:1: #include \"support/helper.h\": test support outside a test", out)
        self.assertIn("src/low/f_test.cc:1: #include \"support/helper.h\" includes \"high/b.h\"", out)

    def test_a_missing_file_fails(self):
        files = self.base()
        files["src/high/g.cc"] = '#include "low/nothing.h"\n'
        code, out = run(tree(files))
        self.assertEqual(code, 1)
        self.assertIn("no such file in src/", out)


if __name__ == "__main__":
    unittest.main()
