"""Every shipped campaign (campaigns/*.yaml) as a Python user loads it: with
PyYAML (Debian's python3-yaml, a YAML 1.1 reader) and validated against
schemas/campaign.schema.json with python3-jsonschema.

YAML 1.1 readers take a float only with a dot and a signed exponent:
`1.0e+6` and `2.0e-5` are numbers, `1.0e6` and `1e6` are strings. yaml-cpp
(the C++ reader) reads all of them as numbers, so a campaign can run and
still fail the schema under PyYAML, or, in a sweep list the schema does not
type, silently hand a Python script strings. So besides the schema, no
scalar may be a string that a YAML 1.2 reader would take for a number; the
same holds for the YAML blocks of README.md and docs/.

Both modules are project dependencies (tools/install-deps): a missing one
is a failure, not a skip.
"""
import glob
import json
import os
import re
import unittest

try:
    import yaml
except ImportError:  # reported by the tests below
    yaml = None
try:
    import jsonschema
except ImportError:
    jsonschema = None

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
CAMPAIGNS = sorted(glob.glob(os.path.join(ROOT, "campaigns", "*.yaml")))
SCHEMA = os.path.join(ROOT, "schemas", "campaign.schema.json")
MODELINE = "# yaml-language-server: $schema=../schemas/campaign.schema.json"

# A number in YAML 1.2's core schema (what yaml-cpp and most other readers
# take for one), written as a plain scalar.
NUMBER_1_2 = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def require_modules(test):
    missing = [name for name, mod in (("python3-yaml", yaml), ("python3-jsonschema", jsonschema))
               if mod is None]
    if missing:
        test.fail("missing Debian package(s) " + ", ".join(missing) +
                  ": apt-get install " + " ".join(missing) + " (tools/install-deps)")


def strings_that_look_like_numbers(node, path="$"):
    """(path, value) of every string scalar that a YAML 1.2 reader reads as a number."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield from strings_that_look_like_numbers(v, f"{path}.{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from strings_that_look_like_numbers(v, f"{path}[{i}]")
    elif isinstance(node, str) and NUMBER_1_2.fullmatch(node.strip()):
        yield path, node


def yaml_blocks(markdown_path):
    """The ```yaml blocks of a Markdown file, as (first line number, text)."""
    blocks, current, start = [], None, 0
    with open(markdown_path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if current is None and line.strip() in ("```yaml", "```yml"):
                current, start = [], n + 1
            elif current is not None and line.strip() == "```":
                blocks.append((start, "".join(current)))
                current = None
            elif current is not None:
                current.append(line)
    return blocks


class ShippedCampaigns(unittest.TestCase):
    def setUp(self):
        require_modules(self)

    def test_there_are_campaigns(self):
        names = {os.path.basename(p) for p in CAMPAIGNS}
        for name in ("quickstart.yaml", "paper.yaml", "paper-small.yaml", "paper-small-bulk.yaml",
                     "bulk.yaml", "accuracy.yaml"):
            self.assertIn(name, names)

    def test_first_line_is_the_schema_modeline(self):
        for path in CAMPAIGNS:
            with self.subTest(campaign=os.path.basename(path)):
                with open(path, encoding="utf-8") as f:
                    self.assertEqual(f.readline().rstrip("\n"), MODELINE)

    def test_pyyaml_loads_and_the_schema_accepts(self):
        with open(SCHEMA, encoding="utf-8") as f:
            schema = json.load(f)
        validator_class = jsonschema.validators.validator_for(schema)
        validator_class.check_schema(schema)
        validator = validator_class(schema)
        for path in CAMPAIGNS:
            with self.subTest(campaign=os.path.basename(path)):
                with open(path, encoding="utf-8") as f:
                    doc = yaml.safe_load(f)
                self.assertIsInstance(doc, dict)
                errors = ["/".join(map(str, e.absolute_path)) + ": " + e.message
                          for e in validator.iter_errors(doc)]
                self.assertEqual(errors, [], "schema errors under PyYAML")

    def test_no_number_reads_as_a_string(self):
        for path in CAMPAIGNS:
            with self.subTest(campaign=os.path.basename(path)):
                with open(path, encoding="utf-8") as f:
                    doc = yaml.safe_load(f)
                bad = list(strings_that_look_like_numbers(doc))
                self.assertEqual(bad, [], "write these as 1.0e+6 or 1000000: PyYAML reads them as strings")

    def test_sweep_lists_are_numbers(self):
        # The case the schema cannot see: a sweep over a numeric parameter.
        with open(os.path.join(ROOT, "campaigns", "accuracy.yaml"), encoding="utf-8") as f:
            doc = yaml.safe_load(f)
        points = doc["sweep"]["parameters"]["measure.phi.points"]
        self.assertEqual(points, [1.0e4, 1.0e5, 1.0e7])
        for x in points:
            self.assertIsInstance(x, float)

    def test_docs_yaml_blocks(self):
        docs = [os.path.join(ROOT, "README.md")] + sorted(
            glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True))
        for md in docs:
            for line, text in yaml_blocks(md):
                with self.subTest(file=os.path.relpath(md, ROOT), line=line):
                    doc = yaml.safe_load(text)
                    self.assertEqual(list(strings_that_look_like_numbers(doc)), [])

    def test_the_number_forms(self):
        # What the rule above rests on, checked on the installed PyYAML.
        self.assertEqual(yaml.safe_load("a: 1.0e+6")["a"], 1.0e6)
        self.assertEqual(yaml.safe_load("a: 2.0e-5")["a"], 2.0e-5)
        self.assertEqual(yaml.safe_load("a: 1000000")["a"], 1000000)
        self.assertEqual(yaml.safe_load("a: 1.0e6")["a"], "1.0e6")
        self.assertEqual(yaml.safe_load("a: 1e-4")["a"], "1e-4")


if __name__ == "__main__":
    unittest.main()
