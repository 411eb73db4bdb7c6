#!/usr/bin/env python3
"""Runs the shell steps of the example CI files locally, as the CI system
would: usage `run_workflow.py github|gitlab FILE WORKDIR [--expect-falsified]`.

GitHub Actions: jobs in `needs` order, a `strategy.matrix` expanded (one run
per combination), every `run:` step in `bash -e` with the workflow, job and
step `env:` and `${{ matrix.X }}` / `${{ secrets.X }}` substituted
(secrets from this process's environment, empty when unset). GitLab CI:
jobs in `stages` order, `parallel: N` as N runs with CI_NODE_INDEX /
CI_NODE_TOTAL, the `script:` lines in one `bash -e`. Artifacts need no
transfer: every job runs in WORKDIR. `uses:` steps (checkout, artifacts) and
`cargo build` lines are skipped (.ci/run has built the binary; point
$TUBECERT at it). Variables already in the environment win over the file's.

Then the campaign's end-to-end checks (issue 27):
- a run that passes must have bound the merged shards into the campaign
  scenario's certificate: its `falsification.cases` (or, in an unsigned run,
  the gate JUnit property `falsification_cases` of the suite that used the
  campaign) equals the sum of the shards' `totals.cases`, and (signed) its
  `falsification.campaign.report_sha256` is the SHA-256 of the RFC 8785
  canonical JSON of the merged `campaign.json` and its `plan_sha256` the
  certificate's plan; exit 0 when it does, else 1;
- with `--expect-falsified` (a planted failing campaign: CAMPAIGN and
  SCENARIOS set in the environment to a scenario that fails), the gate step
  must fail with exit 1, its output must carry the replay command of a
  failure (for GitHub in an `::error` annotation), that command, run in
  WORKDIR, must reproduce the failure (exit 1, "reproduced"), and the
  counterexample it replays must be in `regressions/`; exit 0 when all
  hold, else 1.
Otherwise exits with the first failing step's status.
"""
import glob
import itertools
import json
import os
import re
import shlex
import subprocess
import sys
import xml.etree.ElementTree as ET

import yaml


def run(script, env, cwd, label):
    """Runs one step; returns (status, its standard output)."""
    lines = [l for l in script.splitlines() if not l.strip().startswith("cargo build")]
    script = "\n".join(lines)
    if not script.strip():
        return 0, ""
    print(f"--- {label}", flush=True)
    p = subprocess.run(["bash", "-e", "-c", script], env=env, cwd=cwd,
                       stdout=subprocess.PIPE, text=True)
    sys.stdout.write(p.stdout)
    sys.stdout.flush()
    return p.returncode, p.stdout


def merged(base, extra):
    env = dict(base)
    for k, v in (extra or {}).items():
        if k not in os.environ:
            env[k] = str(v)
    return env


def github(doc, cwd):
    """Returns (status, label and output of the failing step, env)."""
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
                rc, out = run(script, senv, cwd, label)
                if rc != 0:
                    print(f"{label}: exit {rc}")
                    return rc, (name, out), base
    return 0, None, base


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
                rc, out = run("\n".join(job["script"]), env, cwd, f"{name} {i}/{n}")
                if rc != 0:
                    print(f"{name} {i}/{n}: exit {rc}")
                    return rc, (name, out), base
    return 0, None, base


def check(ok, what):
    print(("ok: " if ok else "FAILED: ") + what, flush=True)
    return ok


def shard_total(cwd):
    files = sorted(glob.glob(os.path.join(cwd, "shard-*.json")))
    return len(files), sum(json.load(open(f))["totals"]["cases"] for f in files)


def campaign_cases(cwd, env):
    """The case count the gate bound for the campaign scenario: its
    certificate's, else (unsigned) the gate JUnit property of the suite that
    took the campaign."""
    stem = os.path.splitext(os.path.basename(env["CAMPAIGN"]))[0]
    cert = os.path.join(cwd, "certs", f"{stem}.cert.json")
    if os.path.exists(cert):
        return json.load(open(cert))["falsification"]["cases"], cert
    junit = os.path.join(cwd, "gate-junit.xml")
    for suite in ET.parse(junit).getroot().iter("testsuite"):
        props = {p.get("name"): p.get("value") for p in suite.iter("property")}
        if "campaign" in props:
            return int(props["falsification_cases"]), f"{junit} ({suite.get('name')})"
    return None, junit


def check_bound_campaign(cwd, env):
    n, total = shard_total(cwd)
    cases, where = campaign_cases(cwd, env)
    ok = check(n > 0 and cases == total,
               f"the certificate counts the merged shards' cases: {where} has {cases}, {n} shards {total}")
    if where.endswith(".cert.json"):
        ok &= check_bound_hash(cwd, where)
    return ok


def check_bound_hash(cwd, cert):
    """A signed run: the certificate (tubecert-certificate/v3) binds the
    merged campaign file, by the SHA-256 of its RFC 8785 canonical JSON, and
    the plan it ran against is the certificate's."""
    import hashlib
    import rfc8785
    merged = os.path.join(cwd, "campaign.json")
    want = hashlib.sha256(rfc8785.dumps(json.load(open(merged)))).hexdigest()
    c = json.load(open(cert))
    bound = c["falsification"].get("campaign") or {}
    return check(bound.get("report_sha256") == want and bound.get("plan_sha256") == c["plan"]["sha256"],
                 f"the certificate binds the merged campaign: {cert} has report_sha256 "
                 f"{bound.get('report_sha256')}, {merged} hashes to {want}; plan {bound.get('plan_sha256')}")


def check_planted(kind, failed, cwd, env):
    """A red gate, a replay command that reproduces, the counterexample in
    regressions/."""
    ok = check(failed is not None and failed[0] == "gate", f"the gate job fails (failed step: {failed and failed[0]})")
    out = failed[1] if failed else ""
    replays = [l for l in out.splitlines() if "replay: tubecert falsify " in l]
    if kind == "github":
        replays = [l for l in replays if l.startswith("::error ")]
    ok &= check(bool(replays), f"a failure {'annotation ' if kind == 'github' else ''}carries its replay command")
    if not replays:
        return False
    cmd = replays[0].split("replay: ", 1)[1]
    words = shlex.split(cmd)
    words[0] = env["TUBECERT"]
    p = subprocess.run(words, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(p.stdout, end="")
    ok &= check(p.returncode == 1 and "reproduced" in p.stdout, f"`{cmd}` reproduces the failure (exit {p.returncode})")
    cx = words[words.index("--replay") + 1]
    ok &= check(os.path.normpath(cx).startswith("regressions" + os.sep) and os.path.isfile(os.path.join(cwd, cx)),
                f"the counterexample {cx} is in regressions/")
    return ok


def main():
    kind, path, cwd = sys.argv[1:4]
    planted = "--expect-falsified" in sys.argv[4:]
    doc = yaml.safe_load(open(path))
    rc, failed, env = github(doc, cwd) if kind == "github" else gitlab(doc, cwd)
    if planted:
        sys.exit(0 if rc == 1 and check_planted(kind, failed, cwd, env) else 1)
    if rc != 0:
        sys.exit(rc)
    sys.exit(0 if check_bound_campaign(cwd, env) else 1)


if __name__ == "__main__":
    main()
