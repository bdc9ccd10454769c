#!/usr/bin/python3
"""The scenario format's generated documents against the build.

  reference DOC_TOOL CDLAB MARKDOWN SCHEMA
        docs/SCENARIO.md and docs/scenario.schema.json equal what cdlab-scenario-doc prints
        now, and `cdlab schema [--markdown]` prints the same
  schema CDLAB SCENARIO_DIR
        every shipped scenario validates against `cdlab schema` (Debian's
        python3-jsonschema), known-bad ones do not (a bad controller setting included)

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


def generated(command):
    return subprocess.run(command, check=True, capture_output=True, text=True).stdout


def reference(tool, cdlab, markdown, schema):
    failed = False
    for flag, cdlab_args, path in (("--markdown", ["schema", "--markdown"], markdown),
                                   ("--schema", ["schema"], schema)):
        want = generated([tool, flag])
        have = pathlib.Path(path).read_text(encoding="utf-8")
        if want != have:
            print(f"{path} differs from `cdlab-scenario-doc {flag}` (the key declarations in "
                  "config/include/cdlab/config/scenario_keys.hpp or a controller's settings.hpp "
                  "changed?)")
            failed = True
        if generated([cdlab] + cdlab_args) != want:
            print(f"`cdlab {' '.join(cdlab_args)}` differs from `cdlab-scenario-doc {flag}`")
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
    # A shipped controller's settings, typed by the table's name (no `kind` in paper-5x5) ...
    (("controllers", "qpf", "alhpa"), 0.5, "a misspelt QPF setting"),
    (("controllers", "qpf", "alpha"), 1.5, "QPF alpha outside (0, 1]"),
    (("controllers", "qpf", "alpha"), 0.0, "QPF alpha 0 (the bound is open)"),
    (("controllers", "qpf", "max_resolves"), 2.5, "QPF max_resolves not an integer"),
    (("controllers", "svd", "gain_path"), "dynamic", "SVD gain_path not a choice"),
    (("controllers", "svd", "points_per_decade"), 1, "SVD points_per_decade below 2"),
    (("controllers", "loopshaping", "gain_margin"), 1.0, "loop-shaping gain_margin not > 1"),
    (("controllers", "loopshaping", "beta"), 1e-6, "a QPF setting in a loop-shaping table"),
    # ... and by `kind` under another name.
    (("controllers", "fast"), {"kind": "qpf", "alpha": 2.0}, "kind qpf: alpha outside (0, 1]"),
    (("controllers", "fast"), {"kind": "svd", "beta": 1e-6}, "kind svd: a QPF setting"),
]

# Each must validate: what the schema must not refuse.
GOOD = [
    (("controllers", "qpf", "alpha"), 1.0, "QPF alpha = 1 (the bound is closed)"),
    (("controllers", "qpf", "kind"), "qpf", "an explicit kind"),
    (("controllers", "fast"), {"kind": "qpf", "alpha": 0.25, "strength": 5},
     "kind qpf under another name"),
    (("controllers", "mine"), {"command": "./my-controller", "gain": 3, "mode": "x"},
     "an external controller's own settings"),
]


def schema_check(cdlab, scenario_dir):
    import jsonschema  # Debian: python3-jsonschema

    schema = json.loads(generated([cdlab, "schema"]))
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
    for key, value, why in GOOD:
        doc = tomllib.loads(base_text)
        set_key(doc, key, value)
        errors = list(validator.iter_errors(doc))
        for e in errors:
            print(f"valid scenario refused by the schema: {why}: "
                  f"{'.'.join(map(str, e.path))}: {e.message}")
        failures += bool(errors)
        if not errors:
            print(f"accepted as it should be: {why}")
    return 1 if failures else 0


def main(argv):
    if len(argv) == 6 and argv[1] == "reference":
        return reference(*argv[2:])
    if len(argv) == 4 and argv[1] == "schema":
        return schema_check(*argv[2:])
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
