#!/usr/bin/env python3
"""Validates documents against tubecert's JSON Schemas with Python
`jsonschema` (draft 2020-12): usage `json_schema_check.py SCHEMA_DIR
NAME=FILE...`, where SCHEMA_DIR holds `NAME.json` from `tubecert schema
NAME`. TOML files (scenarios) are read with tomllib. Exit 1 on the first
invalid document."""
import json
import sys
import tomllib

from jsonschema import Draft202012Validator


def main() -> int:
    sdir, pairs = sys.argv[1], sys.argv[2:]
    n = 0
    for pair in pairs:
        name, path = pair.split("=", 1)
        schema = json.load(open(f"{sdir}/{name}.json"))
        Draft202012Validator.check_schema(schema)
        doc = tomllib.load(open(path, "rb")) if path.endswith(".toml") else json.load(open(path))
        errors = sorted(Draft202012Validator(schema).iter_errors(doc), key=lambda e: list(e.path))
        if errors:
            for e in errors[:5]:
                print(f"{path}: not valid under the {name} schema: {'/'.join(map(str, e.path))}: {e.message}")
            return 1
        n += 1
    print(f"{n} documents valid under their schemas")
    return 0


if __name__ == "__main__":
    sys.exit(main())
