#!/usr/bin/python3
"""The scenario format's generated documents against the build.

  reference DOC_TOOL MARKDOWN SCHEMA   docs/SCENARIO.md and docs/scenario.schema.json equal
                                       what cdlab-scenario-doc prints now
  schema DOC_TOOL SCENARIO_DIR         every shipped scenario validates against the schema
                                       (Debian's python3-jsonschema), known-bad ones do not

Run with Debian's /usr/bin/python3 (3.11: tomllib; python3-jsonschema).
"""
import json
import pathlib
import subprocess
import sys
import tomllib

REGENERATE = ("regenerate with:\n"
              "  build/bin/cdlab-scenario-doc --markdown > docs/SCENARIO.md\n"
              "  build/bin/cdlab-scenario-doc --schema > docs/scenario.schema.json")


def generated(tool, flag):
    return subprocess.run([tool, flag], check=True, capture_output=True, text=True).stdout


def reference(tool, markdown, schema):
    failed = False
    for flag, path in (("--markdown", markdown), ("--schema", schema)):
        want = generated(tool, flag)
        have = pathlib.Path(path).read_text(encoding="utf-8")
        if want != have:
            print(f"{path} differs from `cdlab-scenario-doc {flag}` (the key declarations in "
                  "config/include/cdlab/config/scenario_keys.hpp changed?)")
            failed = True
    if failed:
        print(REGENERATE)
        return 1
    print("docs/SCENARIO.md and docs/scenario.schema.json are up to date")
    return 0


# Each known-bad scenario: what to change in paper-5x5, and what the schema must object to.
def set_key(doc, path, value):
    *tables, leaf = path
    for t in tables:
        doc = doc[t]
    if value is DELETE:
        del doc[leaf]
    else:
        doc[leaf] = value


DELETE = object()
BAD = [
    (("plant", "tua"), 1.0, "unknown key"),
    (("plant", "n"), 1, "n below 2"),
    (("plant", "n"), 2.5, "n not an integer"),
    (("plant", "noise_variance"), 1e308, "noise variance beyond 1e50"),
    (("plant", "tau"), 1e-300, "tau below 1e-9"),
    (("plant", "structure"), "banded", "structure not a choice"),
    (("plant", "parameters"), [1e300, 1.0], "parameter beyond 1e50"),
    (("disturbance", "sigma"), 1e308, "disturbance beyond 1e50"),
    (("disturbance", "rho"), 1.0, "rho outside (-1, 1)"),
    (("identification", "alpha"), -1.0, "negative alpha"),
    (("identification", "tests"), "5", "tests a string"),
    (("run", "seed"), -1, "negative seed"),
    (("scenario",), DELETE, "no [scenario]"),
    (("arms",), [], "no arms"),
    (("scenario", "name"), "a b", "a name with a space"),
]


def schema_check(tool, scenario_dir):
    import jsonschema  # Debian: python3-jsonschema

    schema = json.loads(generated(tool, "--schema"))
    jsonschema.Draft7Validator.check_schema(schema)
    validator = jsonschema.Draft7Validator(schema)
    failures = 0
    shipped = sorted(pathlib.Path(scenario_dir).glob("*.toml"))
    if len(shipped) < 5:
        print(f"only {len(shipped)} scenarios found in {scenario_dir}")
        return 1
    for path in shipped:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.path))
        for e in errors:
            print(f"{path.name}: {'.'.join(map(str, e.path))}: {e.message}")
        failures += bool(errors)
        if not errors:
            print(f"{path.name}: valid")
    base_text = (pathlib.Path(scenario_dir) / "paper-5x5.toml").read_text(encoding="utf-8")
    for key, value, why in BAD:
        doc = tomllib.loads(base_text)
        set_key(doc, key, value)
        if validator.is_valid(doc):
            print(f"known-bad scenario accepted by the schema: {why} ({'.'.join(key)})")
            failures += 1
        else:
            print(f"refused as it should be: {why}")
    return 1 if failures else 0


def main(argv):
    if len(argv) == 5 and argv[1] == "reference":
        return reference(*argv[2:])
    if len(argv) == 4 and argv[1] == "schema":
        return schema_check(*argv[2:])
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
