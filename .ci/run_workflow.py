#!/usr/bin/env python3
"""Runs the shell steps of the example CI files locally, as the CI system
would: usage `run_workflow.py github|gitlab FILE WORKDIR`.

GitHub Actions: jobs in `needs` order, a `strategy.matrix` expanded (one run
per combination), every `run:` step in `bash -e` with the workflow, job and
step `env:` and `${{ matrix.X }}` / `${{ secrets.X }}` substituted
(secrets from this process's environment, empty when unset). GitLab CI:
jobs in `stages` order, `parallel: N` as N runs with CI_NODE_INDEX /
CI_NODE_TOTAL, the `script:` lines in one `bash -e`. Artifacts need no
transfer: every job runs in WORKDIR. `uses:` steps (checkout, artifacts) and
`cargo build` lines are skipped (.ci/run has built the binary; point
$TUBECERT at it). Variables already in the environment win over the file's.
Exits with the first failing step's status.
"""
import itertools
import os
import re
import subprocess
import sys

import yaml


def run(script, env, cwd, label):
    lines = [l for l in script.splitlines() if not l.strip().startswith("cargo build")]
    script = "\n".join(lines)
    if not script.strip():
        return 0
    print(f"--- {label}", flush=True)
    return subprocess.run(["bash", "-e", "-c", script], env=env, cwd=cwd).returncode


def merged(base, extra):
    env = dict(base)
    for k, v in (extra or {}).items():
        if k not in os.environ:
            env[k] = str(v)
    return env


def github(doc, cwd):
    jobs = doc["jobs"]
    done, order = set(), []
    while len(order) < len(jobs):
        for name, job in jobs.items():
            needs = job.get("needs", [])
            needs = [needs] if isinstance(needs, str) else needs
            if name not in done and all(n in done for n in needs):
                done.add(name)
                order.append(name)
    base = merged(os.environ, doc.get("env"))
    for name in order:
        job = jobs[name]
        matrix = (job.get("strategy") or {}).get("matrix") or {}
        keys = list(matrix)
        for combo in itertools.product(*(matrix[k] for k in keys)) if keys else [()]:
            values = dict(zip(keys, combo))
            env = merged(base, job.get("env"))
            for i, step in enumerate(job["steps"]):
                if "run" not in step:
                    continue
                script = re.sub(r"\$\{\{\s*matrix\.(\w+)\s*\}\}", lambda m: str(values[m.group(1)]), step["run"])
                senv = dict(env)
                for k, v in (step.get("env") or {}).items():
                    m = re.fullmatch(r"\$\{\{\s*secrets\.(\w+)\s*\}\}", str(v))
                    senv[k] = os.environ.get(m.group(1), "") if m else str(v)
                label = f"{name} {values or ''} step {i}: {step.get('name', '')}"
                rc = run(script, senv, cwd, label)
                if rc != 0:
                    print(f"{label}: exit {rc}")
                    return rc
    return 0


def gitlab(doc, cwd):
    base = merged(os.environ, doc.get("variables"))
    for stage in doc["stages"]:
        for name, job in doc.items():
            if not isinstance(job, dict) or job.get("stage") != stage:
                continue
            n = int(job.get("parallel", 1))
            for i in range(1, n + 1):
                env = merged(base, job.get("variables"))
                if n > 1:
                    env["CI_NODE_INDEX"], env["CI_NODE_TOTAL"] = str(i), str(n)
                rc = run("\n".join(job["script"]), env, cwd, f"{name} {i}/{n}")
                if rc != 0:
                    print(f"{name} {i}/{n}: exit {rc}")
                    return rc
    return 0


def main():
    kind, path, cwd = sys.argv[1:4]
    doc = yaml.safe_load(open(path))
    sys.exit(github(doc, cwd) if kind == "github" else gitlab(doc, cwd))


if __name__ == "__main__":
    main()
