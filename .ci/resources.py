#!/usr/bin/env python3
"""The standing resource harness (issue 24 item 4; issue 12 point 4): every
command on hostile inputs generated here, each run under an address-space
limit and a CPU limit. Usage: `resources.py TUBECERT WORKDIR [CASE...]`.

Two kinds of case:

- READERS: every file reader (TOML and JSON scenarios for `validate`, a plan
  for `check S P`, a campaign shard for `falsify --merge`, an import, a
  counterexample for `--replay`, certificates for `report`, `extract` and
  `verify`, DSSE envelopes), each made of the shapes that cost the most per
  input byte (tiny objects, tiny numbers, tables, arrays of arrays), near
  the reader's size limit;
- WORK: commands whose work a small input can multiply: long horizons, many
  windows, obstacles, segments and hull points, high degree, huge `--cases`
  (falsify, certify, gate), and every other command once (plan, gen,
  import, keygen, attest, extract, report, demo, schema).

Each run has `RLIMIT_AS` = 4x the size of its input files + 64 MiB (a case
may document another bound: `Case.address_space`) and `RLIMIT_CPU` =
`Case.cpu` seconds (default 30), with `MALLOC_ARENA_MAX=1` (glibc's
per-thread arenas reserve 64 MiB of address space each, which is not
memory used). A case passes when the command exits cleanly with one of its
codes (0-3; never a signal: an allocation refused by the limit aborts, the
CPU limit sends SIGXCPU), says why when it does not exit 0 (a named message
on stdout or stderr, never `panicked`), and for WORK cases within `Case.seconds` of wall
time. The peak resident size is printed too. A TOML scenario (issue 23:
capped at 4 MiB, read without a tree) is also held to 10x its size over the
baseline, the peak of validating a small scenario measured first in the same
run (peaks by GNU time, so that this process's size is not counted), and to
30 s; a TOML file over the cap is refused at it in 5 s, saying so.

PENDING (below) lists the cases that wait on open work, each with its
reason: they run and are reported with their figures, marked PENDING, and
do not fail the harness. Delete a name
from PENDING to make it fatal. Exit 1 if any other case fails."""
import json
import os
import resource
import signal
import shutil
import subprocess
import sys
import threading
import time

LIMIT_FACTOR, LIMIT_EXTRA = 4, 64 << 20
# TOML (scenario::toml_read) is read from the lexer's tokens straight into
# the structs, without a tree, and capped at 4 MiB: each TOML case is also
# held to 10x its size over the baseline, and to 30 s.
TOML_FACTOR = 10
# Valid files (exit 0): what a file costs once read, validated and hashed.
VALID = {"toml-gen-limits", "toml-hulls", "toml-agents", "json-agents-limit", "json-agents-windows", "json-hulls-2d",
         "json-hulls-3d", "json-hulls-long-numbers"}
# TOML files over the cap: refused at it (exit 2, the message says so).
OVER_CAP = ("toml-over-cap-",)
# `report` writes a report of what it can read: exit 0 is fine too.
REPORTS = ("report-", "extract-")
SCENARIO_BYTES = 16 * 1024 * 1024 - 4096  # just under the scenario limit
TOML_BYTES = 4 * 1024 * 1024 - 4096  # just under the TOML cap
JSON_BYTES = 60 << 20  # under the 64 MiB JSON limit
# under the 1 GiB certificate limit of `verify` (json::MAX_CERTIFICATE_BYTES;
# the other readers of certificates keep the JSON limit)
CERT_BYTES = (1 << 30) - (4 << 20)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = f"{ROOT}/scenarios/head-on-swap.toml"
PLAN = f"{ROOT}/scenarios/plans/head-on-swap-safe.json"
CERT = f"{ROOT}/certificates/head-on-swap.json"

TOML_HEAD = """format = "tubecert-scenario/v1"
name = "hostile"
dimension = 2
horizon = 10.0
arena = { lo = [0.0, 0.0], hi = [10.0, 10.0] }

[[agents]]
name = "a"
start = { lo = [1.0, 1.0], hi = [2.0, 2.0] }
target = { lo = [8.0, 8.0], hi = [9.0, 9.0] }
"""


def repeat(unit: str, budget: int, sep: str = ",") -> str:
    """`unit` joined by `sep`, about `budget` bytes."""
    return sep.join([unit] * (budget // (len(unit) + len(sep))))


def toml_obstacles() -> str:
    """~60,000 `[[obstacles]]` tables (more than the obstacle limit)."""
    unit = '[[obstacles]]\nname = "o"\nbox = { lo = [3.0, 3.0], hi = [4.0, 4.0] }\n'
    return TOML_HEAD + repeat(unit, TOML_BYTES - len(TOML_HEAD), "")


def toml_numbers() -> str:
    return "junk = [" + repeat("0", TOML_BYTES - 16) + "]\n" + TOML_HEAD


def toml_inline_tables() -> str:
    return "junk = [" + repeat("{}", TOML_BYTES - 16) + "]\n" + TOML_HEAD


def toml_points() -> str:
    """Convex obstacles at the point limit: arrays of short arrays."""
    points = "[" + repeat("[0,0]", 1000 * 6) + "]"
    unit = f'[[obstacles]]\nname = "o"\nconvex = {{ points = {points} }}\n'
    return TOML_HEAD + repeat(unit, TOML_BYTES - len(TOML_HEAD), "")


def toml_weight_limit() -> str:
    """Junk arrays in 160 agents (1.4M numbers; the syntax pass reads them
    all before the typed reading refuses the unknown field)."""
    agent = '[[agents]]\nname = "a"\njunk = [' + ",".join(["0"] * 9000) + "]\n"
    return TOML_HEAD + agent * 160


def toml_inline_agents() -> str:
    """The same junk in agents written inline (`agents = [...]`)."""
    agent = '{ name = "a", junk = [' + ",".join(["0"] * 9000) + "] }"
    head = TOML_HEAD.split("[[agents]]")[0]
    return head + "agents = [\n" + ",\n".join([agent] * 160) + "\n]\n"


def toml_one_agent() -> str:
    """The same junk in one `[[agents]]` table."""
    junk = "".join(f"junk{i} = [" + ",".join(["0"] * 9000) + "]\n" for i in range(160))
    return TOML_HEAD + junk


def toml_blank_lines() -> str:
    return TOML_HEAD + "\n" * (TOML_BYTES - len(TOML_HEAD))


def toml_blank_lines_under_limit() -> str:
    """Half a million blank lines in one agent (the old reader's limit of
    tokens in one piece; the `toml` crate kept ~50 bytes a token)."""
    return TOML_HEAD + "\n" * (500_000 - 1000)


def toml_comment_lines() -> str:
    return TOML_HEAD + "#\n" * ((TOML_BYTES - len(TOML_HEAD)) // 2)


def toml_syntax_error_at_end() -> str:
    """The junk in agents, then a syntax error: found by the syntax pass
    before any field is read."""
    return toml_weight_limit() + "x = = 1\n"


def toml_syntax_error_after_blank_pieces() -> str:
    """Agents of 100,000 blank lines each, then a syntax error at the end."""
    agent = '[[agents]]\nname = "a"\n' + "\n" * 100_000
    return TOML_HEAD + agent * ((TOML_BYTES - len(TOML_HEAD)) // len(agent)) + "x = = 1\n"


def toml_dotted_keys() -> str:
    """Distinct keys of 64 parts (the most a key may have), to the cap (in
    the `toml` crate's tree each dot opened a table, ~1.2 KB)."""
    deep = ".".join(["b"] * 63)
    unit = f"k.{deep} = 1\n"
    return TOML_HEAD + "".join(unit.replace("k.", f"k{i}.") for i in range(TOML_BYTES // (len(unit) + 6)))


def toml_punctuation(unit: str) -> str:
    """A top-level value of one punctuation token repeated (a syntax error
    the scan does not see: no value holds them)."""
    return "description = " + unit * ((TOML_BYTES - 32) // len(unit)) + "\n" + TOML_HEAD


def toml_agents() -> str:
    """A valid scenario of 10,000 small agents (~90 bytes an agent; the agent
    limit of 100,000 does not fit the TOML cap: `json_agents_limit`): what
    the validated model costs."""
    head = ('format = "tubecert-scenario/v1"\nname = "agents"\ndimension = 2\n'
            'arena = { lo = [0, 0], hi = [40004, 10] }\n[defaults]\ndeadline = 10\n'
            'min_width = 0.1\nmax_width = 0.2\ndynamics = { model = "single_integrator" }\n')
    agent = '[[agents]]\nname="a%d"\nstart={lo=[%d,1],hi=[%d,2]}\ntarget={lo=[%d,8],hi=[%d,9]}\n'
    return head + "".join(agent % (i, 4 * i, 4 * i + 1, 4 * i, 4 * i + 1) for i in range(10_000))


def json_agents_limit() -> str:
    """A valid JSON scenario of 100,000 small agents (the agent limit; ~90
    bytes an agent): what the validated model and the placement rules cost
    (start and target sets of every agent found disjoint by the sweep)."""
    agents = ",".join('{"name":"a%d","start":{"lo":[%d,1],"hi":[%d,2]},'
                      '"target":{"lo":[%d,8],"hi":[%d,9]}}' % (i, 4 * i, 4 * i + 1, 4 * i, 4 * i + 1)
                      for i in range(100_000))
    return ('{"format":"tubecert-scenario/v1","name":"agents","dimension":2,'
            '"arena":{"lo":[0,0],"hi":[400004,10]},"defaults":{"deadline":10,"min_width":0.1,'
            '"max_width":0.2,"dynamics":{"model":"single_integrator"}},"agents":[' + agents + "]}")


def toml_many_keys() -> str:
    """Distinct keys to the cap, at the top and in one agent (a record of
    the keys seen, in the syntax pass, was quadratic)."""
    keys = "".join(f"k{i} = 1\n" for i in range(TOML_BYTES // 26))
    return keys + TOML_HEAD + keys.replace("= 1", "= [1]")


def toml_over_cap(unit: str) -> str:
    """A TOML scenario of 16 MiB: refused at the 4 MiB cap."""
    return TOML_HEAD + unit * ((SCENARIO_BYTES - len(TOML_HEAD)) // len(unit))


def json_scenario() -> str:
    """A JSON scenario whose obstacle list is long and well formed."""
    head = json.dumps({"format": "tubecert-scenario/v1", "name": "hostile", "dimension": 2,
                       "horizon": 10.0, "arena": {"lo": [0, 0], "hi": [10, 10]}})
    unit = '{"name":"o","box":{"lo":[3,3],"hi":[4,4]}}'
    return head[:-1] + ', "obstacles": [' + repeat(unit, SCENARIO_BYTES - len(head) - 20) + "]}"


def json_scenario_points() -> str:
    head = json.dumps({"format": "tubecert-scenario/v1", "name": "hostile", "dimension": 2,
                       "horizon": 10.0, "arena": {"lo": [0, 0], "hi": [10, 10]}})
    unit = '{"name":"o","convex":{"points":[' + repeat("[0]", 1000 * 4) + "]}}"
    return head[:-1] + ', "obstacles": [' + repeat(unit, SCENARIO_BYTES - len(head) - 20) + "]}"


def toml_gen_limits() -> str:
    """A valid TOML scenario of `gen` at the agent and obstacle limits (3-D)."""
    out = subprocess.run([os.environ["TUBECERT"], "gen",
                          "--agents", "10000", "--obstacles", "10000", "--dim", "3"],
                         check=True, capture_output=True, text=True)
    return out.stdout


def toml_hulls() -> str:
    """A valid TOML scenario of 1,000-point hulls up to the weight limit."""
    points = "[" + ",".join("[5,5]" for _ in range(1000)) + "]"
    head = TOML_HEAD.replace('name = "a"\n', 'name = "a"\ndeadline = 10\n'
                             'dynamics = { model = "single_integrator" }\n'
                             'controller = { gain = 1 }\n')
    units = [f'[[obstacles]]\nname = "o{i}"\nconvex = {{ points = {points} }}\n'
             for i in range(490)]
    return head + "".join(units)


def json_hulls(dim: int, coordinate: str) -> str:
    """A valid scenario (exit 0) of as many 1,000-point hulls as fit: the
    reading, the validation and the canonical hash of large hulls."""
    head = json.dumps({"format": "tubecert-scenario/v1", "name": "hostile", "dimension": dim,
                       "horizon": 10.0, "arena": {"lo": [0] * dim, "hi": [10] * dim},
                       "agents": [{"name": "a", "start": {"lo": [1] * dim, "hi": [2] * dim},
                                   "target": {"lo": [8] * dim, "hi": [9] * dim},
                                   "deadline": 10, "controller": {"gain": 1},
                                   "dynamics": {"model": "single_integrator"}}]})
    point = "[" + ",".join([coordinate] * dim) + "]"
    units = []
    budget = SCENARIO_BYTES - len(head) - 20
    while budget > 0:
        unit = '{"name":"o%d","convex":{"points":[%s]}}' % (len(units), ",".join([point] * 1000))
        budget -= len(unit) + 1
        units.append(unit)
    return head[:-1] + ', "obstacles": [' + ",".join(units[:-1]) + "]}"


def json_agent_field(path: str, unit: str) -> str:
    """A scenario whose agent field `path` (e.g. `start.lo`) is a list of
    `unit` as long as the file allows: the lists without a limit of their own
    (vectors, matrix rows)."""
    agent = {"name": "a", "start": {"lo": [1, 1], "hi": [2, 2]},
             "target": {"lo": [8, 8], "hi": [9, 9]}, "dynamics": {"model": "linear"}}
    *outer, last = path.split(".")
    node = agent
    for key in outer:
        node = node[key]
    node[last] = "__body__"
    head = json.dumps({"format": "tubecert-scenario/v1", "name": "hostile", "dimension": 2,
                       "arena": {"lo": [0, 0], "hi": [10, 10]}, "agents": [agent]})
    body = "[" + repeat(unit, SCENARIO_BYTES - len(head) - 20) + "]"
    return head.replace('"__body__"', body, 1)


def json_agents_windows() -> str:
    """Agents of 1,000 windows each (the per-agent limit), as many as fit."""
    window = '{"box":{"lo":[%d,1],"hi":[%d.5,2]},"from":%d,"to":%d}'
    head = json.dumps({"format": "tubecert-scenario/v1", "name": "hostile", "dimension": 2,
                       "arena": {"lo": [0, 0], "hi": [10000, 10]}, "agents": "__body__",
                       "defaults": {"deadline": 3000, "dynamics": {"model": "single_integrator"},
                                    "controller": {"gain": 1}, "input_bound": 1}})
    # Valid (exit 0): agent i's windows lie in column i, one second each.
    windows = ",".join(window % (4, 4, 2 * k + 1, 2 * k + 1) for k in range(1000))
    agent = ('{"name":"a%d","start":{"lo":[%d,1],"hi":[%d.5,2]},"target":{"lo":[%d,8],"hi":[%d.5,9]},'
             '"windows":[' + windows + "]}")
    agents, budget = [], SCENARIO_BYTES - len(head) - 16
    while True:
        i = len(agents)
        text = (agent.replace("[4,1]", "[%d,1]" % (4 * i)).replace("[4.5,2]", "[%d.5,2]" % (4 * i))
                % (i, 4 * i, 4 * i, 4 * i, 4 * i))
        budget -= len(text) + 1
        if budget < 0:
            break
        agents.append(text)
    return head.replace('"__body__"', "[" + ",".join(agents) + "]")


def json_scenario_junk() -> str:
    return '{"junk": [' + repeat('{"a":0}', SCENARIO_BYTES - 16) + "]}"


def plan_junk() -> str:
    base = json.load(open(PLAN))
    return json.dumps(base)[:-1] + ', "junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


IMPORT = f"{ROOT}/scenarios/import/monomial-2d-clear.json"
IMPORT_SEGMENT = ('{"t0":0,"t1":5,"lower":[[0.7,0.8],[4.7,0.4,-0.04]],'
                  '"upper":[[1.3,0.8],[5.3,0.4,-0.04]]}')
IMPORT_TUBE = '{"agent":"a","segments":[' + IMPORT_SEGMENT + "]}"


def with_junk(path: str) -> str:
    """The file at `path` with a junk member of tiny objects."""
    return json.dumps(json.load(open(path)))[:-1] + ', "junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


def import_with(at: list, unit: str) -> str:
    """The bundled import file with the list at `at` made of `unit`s (each
    list of an import has a plan's limit, kept while read)."""
    return with_list(IMPORT, at, unit)


def plan_coefficients() -> str:
    """One segment whose `lower` is millions of empty polynomials."""
    base = json.load(open(PLAN))
    base["tubes"][0]["segments"][0]["lower"] = "__junk__"
    return json.dumps(base).replace('"__junk__"', "[" + repeat("[]", JSON_BYTES) + "]", 1)


def plan_segments() -> str:
    base = json.load(open(PLAN))
    seg = json.dumps(base["tubes"][0]["segments"][0], separators=(",", ":"))
    base["tubes"][0]["segments"] = "__junk__"
    return json.dumps(base).replace('"__junk__"', "[" + repeat(seg, JSON_BYTES) + "]", 1)


def shard_junk() -> str:
    return '{"format": "tubecert-falsify/v2", "junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


def shard_shards() -> str:
    return '{"format": "tubecert-falsify/v2", "shards": [' + repeat("0", JSON_BYTES) + "]}"


PUBKEY = f"{ROOT}/certificates/TEST-ONLY-signing-key.pub.pem"


def envelope_with(member: str, budget: int = CERT_BYTES) -> str:
    """A DSSE envelope whose member `member` is a list of tiny objects (a
    forged one is read without a tree, its signatures bounded), near the
    limit of `verify`, which reads envelopes and certificates."""
    head = '{"payloadType":"application/vnd.in-toto+json","payload":"e30=","signatures":[]'
    if member == "signatures":
        head = head[: -len("[]")]
        return head + "[" + repeat('{"a":0}', budget) + "]}"
    if member == "sig":  # one signature whose `sig` is the list
        head = head[: -len("[]")]
        return head + '[{"sig": [' + repeat('{"a":0}', budget) + "]}]}"
    return head + f', "{member}": [' + repeat('{"a":0}', budget) + "]}"


def cert_junk(budget: int = JSON_BYTES) -> str:
    base = json.load(open(CERT))
    return json.dumps(base)[:-1] + ', "junk": [' + repeat('{"a":0}', budget) + "]}"


def cert_detail(budget: int = JSON_BYTES) -> str:
    base = json.load(open(CERT))
    base["obligations"][0]["detail"]["junk"] = "__junk__"
    return json.dumps(base).replace('"__junk__"', "[" + repeat("[0]", budget) + "]", 1)


def with_list(file: str, path: list, unit: str, budget: int = JSON_BYTES) -> str:
    """The JSON document `file` with the list at `path` made of `unit`s,
    about `budget` bytes of them."""
    base = json.load(open(file))
    node = base
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = "__junk__"
    return json.dumps(base).replace('"__junk__"', "[" + repeat(unit, budget) + "]", 1)


def cert_with(path: list, unit: str, budget: int = JSON_BYTES) -> str:
    """The golden certificate with the list at `path` made of `unit`s."""
    return with_list(CERT, path, unit, budget)


def cert_obligations() -> str:
    """Millions of tiny obligation records (each still counted)."""
    return cert_with(["obligations"], "{}")


def cert_refutations() -> str:
    """Refuted records naming a plan agent, with a counterexample each (each
    instant becomes a mark on the agent's tube)."""
    unit = '{"verdict":"refuted","agents":["west"],"detail":{"time":1,"boxes":[]}}'
    return cert_with(["obligations"], unit)


def cert_broad() -> str:
    """A bulk `pairs/broad` witness of tiny entries (it is counted, not built)."""
    base = json.load(open(CERT))
    ob = {"id": "pairs/broad", "kind": "pairs/broad", "agents": [], "verdict": "certified",
          "witness": {"by": "broad-phase", "pairs": "__junk__"}}
    base["obligations"].append(ob)
    return json.dumps(base).replace('"__junk__"', "[" + repeat("[0,1]", JSON_BYTES) + "]", 1)


def cert_plan_segments() -> str:
    """A huge plan content: one tube of more segments than the limit, read by
    the strict plan reader inside the certificate (it stops at the limit; the
    report says the plan could not be read)."""
    base = json.load(open(CERT))
    seg = json.dumps(base["plan"]["content"]["tubes"][0]["segments"][0], separators=(",", ":"))
    return cert_with(["plan", "content", "tubes", 0, "segments"], seg)


def cert_rounds() -> str:
    """A negotiation log of millions of well-formed hub turns."""
    unit = ('{"hub":"west","iteration":1,"updated":{"agent":"west","version":0},'
            '"uploaded":[{"agent":"east","version":1}]}')
    return cert_with(["plan", "content", "negotiation", "rounds"], unit)


def cert_side_conditions() -> str:
    """Tiny side conditions with a status each (the first 20,000 listed)."""
    return cert_with(["side_conditions"], '{"input":{"status":""}}')


def cert_falsification() -> str:
    """Tiny per-agent summaries with a margin each (sorted while read)."""
    return cert_with(["falsification", "agents"], '{"worst_margin":0}')


def cert_names() -> str:
    """One obligation naming millions of agents (the first few are read)."""
    return cert_with(["obligations", 0, "agents"], '"west"')


def cert_counterexamples() -> str:
    """Tiny falsification counterexamples on a plan agent (each instant a
    mark, once)."""
    return cert_with(["falsification", "counterexamples"], '{"agent":"west","t":1}')


def cert_value_parts() -> str:
    """Counterexamples and side conditions of ~200 KB of tiny objects each:
    the parts a table shows as values (each read alone, under a size cap,
    and those kept within a budget)."""
    tiny = '{"junk":[' + repeat('{"a":0}', 200_000) + "]}"
    base = json.load(open(CERT))
    base["falsification"]["counterexamples"] = "__cex__"
    base["side_conditions"] = "__side__"
    half = JSON_BYTES // 2
    return (json.dumps(base).replace('"__cex__"', "[" + repeat(tiny, half) + "]", 1)
            .replace('"__side__"', "[" + repeat(tiny, half) + "]", 1))


LANES = f"{ROOT}/scenarios/import/lanes-2d.toml"
CORNER = f"{ROOT}/scenarios/import/corner.toml"


def csv_rows() -> str:
    """One agent's rows, each later than the last, far past a tube's
    100,000-segment limit (refused there, while read as a stream)."""
    rows, size, k = ["agent,t,x,y\nwest,0,1,4.75"], 0, 1
    while size < JSON_BYTES:
        row = f"west,{k * 1e-5:.5f},1,{4.75 + k % 2 * 0.01:.2f}"
        rows.append(row)
        size += len(row) + 1
        k += 1
    return "\n".join(rows) + "\n"


def grid_lines() -> str:
    """A solution of one timestep line of ~60 MB of cells."""
    return "solution=\n0:" + repeat("(1,1)", JSON_BYTES) + "\n"


def cases(tubecert: str):
    validate = lambda p: [tubecert, "validate", p]
    check = lambda p: [tubecert, "check", SCENARIO, p]
    merge = lambda p: [tubecert, "falsify", SCENARIO, PLAN, "--merge", p, "--quiet"]
    # `report` verifies first (a hostile file is rejected, linearly), then
    # renders what it can read under the NOT VERIFIED banner.
    report = lambda p: [tubecert, "report", p, "--pubkey", PUBKEY, "--render-unverified",
                        "-o", p + ".html"]
    # gate reads every --campaign before any work
    campaign = lambda p: [tubecert, "gate", SCENARIO, "--campaign", p, "--unsigned",
                          "--no-regressions", "--quiet"]
    imports = lambda p: [tubecert, "import", p, "-o", p + ".plan.json"]
    trajectories = lambda p: [tubecert, "import", p, "--scenario", LANES, "--tolerance", "0.05",
                              "-o", p + ".plan.json"]
    solutions = lambda p: [tubecert, "import", p, "--scenario", CORNER, "--cell", "1", "--speed",
                           "1", "--tolerance", "0.05", "-o", p + ".plan.json"]
    replay = lambda p: [tubecert, "falsify", SCENARIO, PLAN, "--replay", p]
    verify = lambda p: [tubecert, "verify", "--pubkey", PUBKEY, p]
    extract = lambda p: [tubecert, "extract", p, "--scenario", p + ".s.json", "--plan",
                         p + ".p.json", "--counterexamples", p + ".cx"]
    return [
        ("toml-weight-limit", toml_weight_limit, "toml", validate),
        ("toml-inline-agents", toml_inline_agents, "toml", validate),
        ("toml-one-agent", toml_one_agent, "toml", validate),
        ("toml-syntax-error-at-end", toml_syntax_error_at_end, "toml", validate),
        ("toml-syntax-error-after-blank-pieces", toml_syntax_error_after_blank_pieces, "toml",
         validate),
        ("toml-commas", lambda: toml_punctuation(","), "toml", validate),
        ("toml-equals", lambda: toml_punctuation("="), "toml", validate),
        ("toml-dots", lambda: "description = 1" + toml_punctuation(".1")[len("description = "):],
         "toml", validate),
        ("toml-brackets", lambda: toml_punctuation("]"), "toml", validate),
        ("toml-open-header", lambda: TOML_HEAD + "[agents.windows" + " x" * (TOML_BYTES // 2 - 512),
         "toml", validate),
        ("toml-dotted-keys", toml_dotted_keys, "toml", validate),
        ("toml-blank-lines", toml_blank_lines, "toml", validate),
        ("toml-comment-lines", toml_comment_lines, "toml", validate),
        ("toml-blank-lines-under-limit", toml_blank_lines_under_limit, "toml", validate),
        ("toml-obstacles", toml_obstacles, "toml", validate),
        ("toml-numbers", toml_numbers, "toml", validate),
        ("toml-inline-tables", toml_inline_tables, "toml", validate),
        ("toml-points", toml_points, "toml", validate),
        ("toml-gen-limits", toml_gen_limits, "toml", validate),
        ("toml-hulls", toml_hulls, "toml", validate),
        ("toml-agents", toml_agents, "toml", validate),
        ("json-agents-limit", json_agents_limit, "json", validate),
        ("toml-many-keys", toml_many_keys, "toml", validate),
        ("toml-over-cap-blank-lines", lambda: toml_over_cap("\n"), "toml", validate),
        ("toml-over-cap-numbers", lambda: toml_over_cap("x = [" + "0," * 1000 + "]\n"), "toml",
         validate),
        ("json-scenario", json_scenario, "json", validate),
        ("json-scenario-points", json_scenario_points, "json", validate),
        ("json-scenario-junk", json_scenario_junk, "json", validate),
        ("json-long-vector", lambda: json_agent_field("start.lo", "0"), "json", validate),
        ("json-matrix-rows", lambda: json_agent_field("dynamics.a", "[0]"), "json", validate),
        ("json-windows", lambda: json_agent_field(
            "windows", '{"box":{"lo":[0,0],"hi":[0,0]},"from":0,"to":0}'), "json", validate),
        ("json-agents-windows", json_agents_windows, "json", validate),
        ("json-hulls-2d", lambda: json_hulls(2, "5"), "json", validate),
        ("json-hulls-3d", lambda: json_hulls(3, "5"), "json", validate),
        ("json-hulls-long-numbers", lambda: json_hulls(2, "9e15"), "json", validate),
        ("plan-junk", plan_junk, "json", check),
        ("plan-coefficients", plan_coefficients, "json", check),
        ("import-junk", lambda: with_junk(IMPORT), "json", imports),
        ("import-coefficients", lambda: import_with(["tubes", 0, "segments", 0, "lower", 0], "0"),
         "json", imports),
        ("import-dimensions", lambda: import_with(["tubes", 0, "segments", 0, "lower"], "[0]"),
         "json", imports),
        ("import-segments", lambda: import_with(["tubes", 0, "segments"], IMPORT_SEGMENT),
         "json", imports),
        ("import-tubes", lambda: import_with(["tubes"], IMPORT_TUBE), "json", imports),
        ("import-csv-long-field", lambda: "agent,t,x,y\n" + "w" * JSON_BYTES + ",0,1,1\n", "csv",
         trajectories),
        ("import-csv-rows", csv_rows, "csv", trajectories),
        ("import-trajectories-samples", lambda: '{"format": "tubecert-trajectories/v1", '
         '"trajectories": [{"agent": "west", "samples": [' + repeat("[0,1,1]", JSON_BYTES)
         + "]}]}", "json", trajectories),
        ("import-grid-long-line", grid_lines, "txt", solutions),
        ("import-grid-paths-cells", lambda: '{"format": "tubecert-grid-paths/v1", "paths": '
         '[{"agent": "agent-0", "cells": [' + repeat("[1,1]", JSON_BYTES) + "]}]}", "json",
         solutions),
        ("replay-junk", lambda: '{"junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}", "json",
         replay),
        ("replay-state", lambda: '{"format": "tubecert-counterexample/v1", "initial_state": ['
         + repeat("0", JSON_BYTES) + "]}", "json", replay),
        ("plan-segments", plan_segments, "json", check),
        ("shard-junk", shard_junk, "json", merge),
        ("shard-numbers", shard_shards, "json", merge),
        ("campaign-junk", shard_junk, "json", campaign),
        ("campaign-numbers", shard_shards, "json", campaign),
        ("report-junk", cert_junk, "json", report),
        ("report-detail", cert_detail, "json", report),
        ("report-obligations", cert_obligations, "json", report),
        ("report-refutations", cert_refutations, "json", report),
        ("report-broad-witness", cert_broad, "json", report),
        ("report-plan-segments", cert_plan_segments, "json", report),
        ("report-rounds", cert_rounds, "json", report),
        ("report-side-conditions", cert_side_conditions, "json", report),
        ("report-falsification", cert_falsification, "json", report),
        ("report-counterexamples", cert_counterexamples, "json", report),
        ("report-agent-names", cert_names, "json", report),
        ("report-value-parts", cert_value_parts, "json", report),
        ("envelope-signatures", lambda: envelope_with("signatures"), "json", verify),
        ("envelope-junk", lambda: envelope_with("junk"), "json", verify),
        ("envelope-sig", lambda: envelope_with("sig"), "json", verify),
        ("extract-obligations", cert_obligations, "json", extract),
        ("extract-plan-segments", cert_plan_segments, "json", extract),
        ("extract-rounds", cert_rounds, "json", extract),
        ("extract-value-parts", cert_value_parts, "json", extract),
        ("extract-counterexamples", cert_counterexamples, "json", extract),
    ]


# ---------------------------------------------------------------- WORK cases

# Waiting on open work, each with its reason: run, reported with their
# figures, not fatal. Delete a name here to make it fatal once fixed. (The
# whole-check budget and the lazy bulk sweep of issue 24 items 1-2 landed:
# their five cases, and issue 23's toml-agents, are fatal again; so is
# report-agent-names, since verify keeps agent names as text until the
# signature holds.)
PENDING = {
}

HEAD2 = {"format": "tubecert-scenario/v1", "dimension": 2}
AGENT_DEFAULTS = {"radius": 0.0, "disturbance": 0.0, "min_width": 0.01,
                  "dynamics": {"model": "single_integrator"}, "controller": {"gain": 1.0}}


def scenario_json(name, horizon, agents, arena=1000.0, obstacles=()):
    return json.dumps(dict(HEAD2, name=name, horizon=horizon, clearance=0.0,
                           arena={"lo": [-arena, -arena], "hi": [arena, arena]},
                           defaults=dict(AGENT_DEFAULTS, deadline=horizon),
                           agents=agents, obstacles=list(obstacles)))


def plan_json(scenario, horizon, tubes):
    return json.dumps({"format": "tubecert-plan/v1", "scenario": scenario, "horizon": horizon,
                       "tubes": tubes}, separators=(",", ":"))


def still_segments(lo, hi, horizon, count):
    """`count` segments of a still box over [0, horizon]."""
    cut = [horizon * k / count for k in range(count)] + [horizon]
    return [{"t0": cut[k], "t1": cut[k + 1], "lower": [[x] for x in lo], "upper": [[x] for x in hi]}
            for k in range(count)]


def agent(name, lo, hi):
    return {"name": name, "start": {"lo": lo, "hi": hi}, "target": {"lo": lo, "hi": hi}}


def windows_touching(n):
    """One agent with `n` windows of one box and a one-segment tube whose
    upper x bound, of degree 32, lies within an ulp of the windows' closed
    upper edge all along (coefficients one ulp above and below it in turn):
    the review's shape, where every window spent the whole per-obligation
    budget (1,850 slabs, 3 s). Ends inconclusive within the whole check's
    budget, the windows' reason named."""
    import math
    horizon = float(n + 2)
    edge = 10.0
    ulp = math.ulp(edge)
    top = [edge + (ulp if j % 2 else -ulp) for j in range(33)]
    windows = [{"box": {"lo": [-5.0, -5.0], "hi": [edge, 5.0]}, "from": float(k), "to": k + 0.5}
               for k in range(1, n + 1)]
    a = agent("a", [-2.0, -2.0], [11.0, 2.0])  # start and target hold the tube
    a["windows"] = windows
    sc = scenario_json("windows", horizon, [a], arena=100.0)
    tube = {"agent": "a", "segments": [{"t0": 0.0, "t1": horizon, "lower": [[-1.0], [-1.0]],
                                        "upper": [top, [1.0]]}]}
    return sc, plan_json("windows", horizon, [tube])


def segment_flood(agents, segments, horizon):
    """`agents` still boxes 2 m apart on a line, each a tube of `segments`
    segments over a long horizon: the review's bulk-sweep shapes."""
    boxes = [([3.0 * i, 0.0], [3.0 * i + 1.0, 1.0]) for i in range(agents)]
    arena = 3.0 * agents + 10
    sc = scenario_json("flood", horizon, [agent(f"a{i}", lo, hi) for i, (lo, hi) in enumerate(boxes)],
                       arena=arena)
    tubes = [{"agent": f"a{i}", "segments": still_segments(lo, hi, horizon, segments)}
             for i, (lo, hi) in enumerate(boxes)]
    return sc, plan_json("flood", horizon, tubes)


def hull_scenario(points):
    """One agent beside a convex obstacle of `points` points on a circle."""
    import math
    pts = [[50 + 10 * math.cos(2 * math.pi * k / points), 50 + 10 * math.sin(2 * math.pi * k / points)]
           for k in range(points)]
    sc = scenario_json("hull", 10.0, [agent("a", [1.0, 1.0], [2.0, 2.0])], arena=100.0,
                       obstacles=[{"name": "h", "convex": {"points": pts}}])
    tube = {"agent": "a", "segments": still_segments([1.0, 1.0], [2.0, 2.0], 10.0, 1)}
    return sc, plan_json("hull", 10.0, [tube])


def high_degree():
    """Two agents whose degree-32 bounds wiggle side by side."""
    import math
    wig = [1.0 + 0.01 * math.sin(i) for i in range(33)]
    sc = scenario_json("degree", 10.0, [agent("a", [0.0, 0.0], [0.5, 0.5]),
                                        agent("b", [1.5, 0.0], [2.0, 0.5])], arena=100.0)
    tubes = [{"agent": "a", "segments": [{"t0": 0.0, "t1": 10.0, "lower": [[0.0], [0.0]],
                                          "upper": [wig, [1.0]]}]},
             {"agent": "b", "segments": [{"t0": 0.0, "t1": 10.0, "lower": [[x + 5e-16 for x in wig], [0.0]],
                                          "upper": [[2.5], [1.0]]}]}]
    return sc, plan_json("degree", 10.0, tubes)


def long_horizon_scenario(horizon):
    """Two agents swapping over a long horizon (planned by `plan`)."""
    return scenario_json("long", horizon, [
        {"name": "a", "start": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]},
         "target": {"lo": [8.0, 8.0], "hi": [9.0, 9.0]}},
        {"name": "b", "start": {"lo": [8.0, 0.0], "hi": [9.0, 1.0]},
         "target": {"lo": [0.0, 8.0], "hi": [1.0, 9.0]}}], arena=20.0)


def many_obstacles(n):
    """Two agents and `n` small box obstacles off their way."""
    obstacles = [{"name": f"o{k}", "box": {"lo": [20.0 + 2 * (k % 100), 20.0 + 2 * (k // 100)],
                                            "hi": [20.5 + 2 * (k % 100), 20.5 + 2 * (k // 100)]}}
                 for k in range(n)]
    return scenario_json("obstacles", 20.0, [
        {"name": "a", "start": {"lo": [0.0, 0.0], "hi": [1.0, 1.0]},
         "target": {"lo": [8.0, 8.0], "hi": [9.0, 9.0]}}], arena=300.0, obstacles=obstacles)


def cert_and_key(work):
    """The golden certificate's test key (for attest) is committed."""
    return f"{ROOT}/certificates/TEST-ONLY-signing-key.pem"


class Case:
    """One run: `files` maps a file key to a maker of its text (made by a
    child process); `argv(paths, work)` gives the command."""

    def __init__(self, name, files, argv, codes, cpu=30, seconds=None, address_space=None,
                 words=None, over_baseline=None):
        self.name, self.files, self.argv, self.codes = name, files, argv, codes
        self.cpu, self.seconds, self.address_space, self.words = cpu, seconds, address_space, words
        # The most the peak less the baseline may be, as a multiple of the input.
        self.over_baseline = over_baseline


def reader_cases(tubecert):
    out = []
    for name, make, ext, command in cases(tubecert):
        if name in VALID:
            codes = (0,)
        elif name.startswith(REPORTS):
            codes = (0, 1, 2)
        else:
            codes = (1, 2)
        toml = {}
        if name.startswith("envelope-"):  # ~1 GB, read by verify: 15 CPU-s here
            toml = dict(cpu=60)
        if ext == "toml":  # and fast: linear in the file
            toml = dict(seconds=30, over_baseline=TOML_FACTOR)
        if name.startswith(OVER_CAP):
            toml.update(seconds=5, words="limited to")
        out.append(Case(name, {ext: make}, lambda p, w, c=command, e=ext: c(p[e]), codes, **toml))
    # Certificates with ~1 GB of tiny objects (near the certificate limit of
    # `verify`) where a forger can put them (an unknown member, a free-form
    # detail): rejected, never built as a tree. The CPU limit is 90 s. On
    # the AVX2 machine of session 14, main 5a32063's binary took 67 CPU-s for
    # the unknown member, and 60 s was too tight. Session 15's canonical
    # writer (no allocation per small object) takes 28 / 36 CPU-s (unknown
    # member / detail) where main 3cea4bc took 47 / 44, at load 8.
    out.append(Case("verify-unknown-member", {"json": lambda: cert_junk(CERT_BYTES)},
                    lambda p, w: [tubecert, "verify", p["json"], "--pubkey", PUBKEY], (1,),
                    cpu=90, words="REJECTED"))
    out.append(Case("verify-detail-member", {"json": lambda: cert_detail(CERT_BYTES)},
                    lambda p, w: [tubecert, "verify", p["json"], "--pubkey", PUBKEY], (1,),
                    cpu=90, words="REJECTED"))
    return out


def work_cases(tubecert):
    t = tubecert
    key = f"{ROOT}/certificates/TEST-ONLY-signing-key.pem"
    sc, pl = "scenario.json", "plan.json"

    def pair(make):
        return {sc: lambda: make()[0], pl: lambda: make()[1]}

    return [
        # Huge --cases: memory independent of the count, the limit bounds the run.
        Case("falsify-cases-1e8-time-limit-2", {"scenario.toml": lambda: open(SCENARIO).read()},
             lambda p, w: [t, "falsify", p["scenario.toml"], PLAN, "--cases", "100000000", "--time-limit", "2"],
             (3,), seconds=15, words="time limit reached"),
        Case("falsify-cases-above-maximum", {"scenario.toml": lambda: open(SCENARIO).read()},
             lambda p, w: [t, "falsify", p["scenario.toml"], PLAN, "--cases", "4000000000"], (2,),
             seconds=5, words="--cases"),
        Case("certify-cases-above-maximum", {"scenario.toml": lambda: open(SCENARIO).read()},
             lambda p, w: [t, "certify", p["scenario.toml"], "--plan", PLAN, "--key", key, "-o",
                           f"{w}/c.json", "--cases", "4000000000"], (2,), seconds=5, words="--cases"),
        Case("gate-cases-above-maximum", {"scenario.toml": lambda: open(SCENARIO).read()},
             lambda p, w: [t, "gate", p["scenario.toml"], "--unsigned", "--cases", "4000000000"], (2,),
             seconds=5, words="--cases"),
        # Many windows touching their edges (the review: 100 windows, 325 s).
        Case("check-windows-touching-100", pair(lambda: windows_touching(100)),
             lambda p, w: [t, "check", p[sc], p[pl]], (3,), cpu=5, seconds=20,
             words="the check's work budget"),
        Case("certify-windows-touching-100", pair(lambda: windows_touching(100)),
             lambda p, w: [t, "certify", p[sc], "--plan", p[pl], "--key", key, "-o",
                           f"{w}/windows.cert.json", "--cases", "1"], (0, 1, 3), cpu=5, seconds=20),
        # Segment floods over long horizons (the review: 27 s and 2.9 GB; SIGABRT; 140 s, 4.35 GB).
        Case("check-segments-2x10000-h1e9", pair(lambda: segment_flood(2, 10_000, 1e9)),
             lambda p, w: [t, "check", p[sc], p[pl]], (0, 1, 3), cpu=20, seconds=20),
        Case("check-segments-2x40000-h1e9", pair(lambda: segment_flood(2, 40_000, 1e9)),
             lambda p, w: [t, "check", p[sc], p[pl]], (0, 1, 3), cpu=20, seconds=20),
        Case("check-agents-1000x30-h1e6", pair(lambda: segment_flood(1000, 30, 1e6)),
             lambda p, w: [t, "check", p[sc], p[pl]], (0, 1, 3), cpu=20, seconds=20),
        # Hull points, high degree (the per-obligation budget).
        Case("check-hull-1000-points", pair(lambda: hull_scenario(1000)),
             lambda p, w: [t, "check", p[sc], p[pl]], (0, 1, 3), seconds=30),
        Case("check-degree-32", pair(high_degree),
             lambda p, w: [t, "check", p[sc], p[pl]], (0, 1, 3), seconds=30),
        # Long horizons and many obstacles through the producers.
        Case("plan-horizon-1e9", {sc: lambda: long_horizon_scenario(1e9)},
             lambda p, w: [t, "plan", p[sc], "-o", f"{w}/long.plan.json"], (0, 1, 2), seconds=30),
        Case("plan-obstacles-10000", {sc: lambda: many_obstacles(10_000)},
             lambda p, w: [t, "plan", p[sc], "-o", f"{w}/obstacles.plan.json"], (0, 1, 2), seconds=30),
        Case("falsify-horizon-1e9", pair(lambda: segment_flood(2, 10, 1e9)),
             lambda p, w: [t, "falsify", p[sc], p[pl], "--cases", "2", "--time-limit", "2"],
             (0, 1, 3), seconds=30),
        # Every other command once, on small inputs.
        Case("gen-limits", {}, lambda p, w: [t, "gen", "--agents", "10000", "--obstacles", "10000",
                                             "--dim", "3", "-o", f"{w}/gen.toml"], (0,), seconds=30,
             address_space=256 << 20),
        Case("import-bundled", {"json": lambda: open(IMPORT).read()},
             lambda p, w: [t, "import", p["json"], "-o", f"{w}/imported.json"], (0, 1), seconds=10),
        Case("keygen", {}, lambda p, w: [t, "keygen", "--out", f"{w}/keys", "--force"], (0,), seconds=5),
        Case("attest-golden", {"json": lambda: open(CERT).read()},
             lambda p, w: [t, "attest", p["json"], "--key", key, "-o", f"{w}/a.intoto.json"], (0,),
             seconds=10),
        Case("extract-golden", {"json": lambda: open(CERT).read()},
             lambda p, w: [t, "extract", p["json"], "--scenario", f"{w}/x.s.json", "--plan",
                           f"{w}/x.p.json"], (0,), seconds=10),
        Case("report-golden-md", {"json": lambda: open(CERT).read()},
             lambda p, w: [t, "report", p["json"], "--pubkey", PUBKEY, "-o", f"{w}/golden.md"], (0,), seconds=10),
        Case("schema-certificate", {}, lambda p, w: [t, "schema", "certificate"], (0,), seconds=5),
        Case("demo", {}, lambda p, w: [t, "demo", "--out", f"{w}/demo", "--cases", "10"], (0,),
             cpu=60, seconds=60),
    ]


def all_cases(tubecert):
    return reader_cases(tubecert) + work_cases(tubecert)


def limits(case, size):
    address_space = case.address_space or LIMIT_FACTOR * size + LIMIT_EXTRA

    def apply():
        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))
        resource.setrlimit(resource.RLIMIT_CPU, (case.cpu, case.cpu + 5))
    return address_space, apply


# GNU time measures a command from a small process. A child of this script
# starts from the script's own size at fork (ru_maxrss counts it), which
# hides what a small file costs: without GNU time, peaks are upper bounds.
GNU_TIME = "/usr/bin/time" if os.path.exists("/usr/bin/time") else None


def timed(argv: list, report: str) -> list:
    """`argv` run under GNU time, which writes its peak to `report`."""
    return [GNU_TIME, "-f", "%M", "-o", report] + argv if GNU_TIME else argv


def timed_peak(report: str, usage) -> int:
    """The peak GNU time wrote to `report`, else this child's own."""
    if GNU_TIME and os.path.exists(report):
        with open(report) as f:
            words = f.read().split()
        os.remove(report)
        if words and words[-1].isdigit():
            return int(words[-1]) * 1024
    return usage.ru_maxrss * 1024


def baseline(tubecert: str, work: str, env: dict) -> int:
    """The peak of validating a small scenario, the best of three."""
    peaks = []
    for _ in range(3):
        report = f"{work}/baseline.peak"
        child = subprocess.Popen(timed([tubecert, "validate", SCENARIO], report),
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        _, _, usage = os.wait4(child.pid, 0)
        peaks.append(timed_peak(report, usage))
    how = "GNU time" if GNU_TIME else "wait4, an upper bound: no /usr/bin/time"
    print(f"baseline (validate {os.path.basename(SCENARIO)}): {min(peaks) / 1e6:.1f} MB ({how})",
          flush=True)
    return min(peaks)


def main() -> int:
    if sys.argv[1] == "--make":  # a child writes one file
        name, key, path = sys.argv[2:5]
        make = next(c for c in all_cases("") if c.name == name).files[key]
        with open(path, "w") as f:
            f.write(make())
        return 0
    tubecert, work = sys.argv[1:3]
    os.environ["TUBECERT"] = tubecert  # for the child that runs `gen`
    only = set(sys.argv[3:])
    failed, pending = [], []
    clock = time.monotonic()
    chosen = [c for c in all_cases(tubecert) if not only or c.name in only]
    base_env = dict(os.environ, MALLOC_ARENA_MAX="1")
    base = baseline(tubecert, work, base_env) if any(c.over_baseline for c in chosen) else 0
    for case in chosen:
        wdir = f"{work}/{case.name}"
        os.makedirs(wdir, exist_ok=True)
        paths = {}
        for key in case.files:
            ext = key.rsplit(".", 1)[-1]
            paths[key] = f"{wdir}/hostile-{case.name}.{key if '.' in key else ext}"
            # Made by a child: a child's peak (ru_maxrss) starts from its
            # parent's resident size at fork, so this process stays small.
            subprocess.run([sys.executable, __file__, "--make", case.name, key, paths[key]], check=True)
        size = sum(os.path.getsize(p) for p in paths.values())
        address_space, apply = limits(case, size)
        env = dict(os.environ, MALLOC_ARENA_MAX="1")
        argv, report = case.argv(paths, wdir), f"{wdir}/peak"
        if case.over_baseline:
            argv = timed(argv, report)
        start = time.monotonic()
        with open(f"{wdir}/out", "w") as out:
            child = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, preexec_fn=apply, env=env)
            # A child stuck without using CPU (the CPU limit cannot end it).
            watchdog = threading.Timer(3 * (case.seconds or case.cpu) + 30, child.kill)
            watchdog.start()
            _, status, usage = os.wait4(child.pid, 0)  # this child's own peak
            watchdog.cancel()
        seconds = time.monotonic() - start
        cpu = usage.ru_utime + usage.ru_stime
        said = " ".join(open(f"{wdir}/out", errors="replace").read().split())
        peak = timed_peak(report, usage) if case.over_baseline else usage.ru_maxrss * 1024
        over = max(peak - base, 0) / max(size, 1)
        why = []
        if os.WIFSIGNALED(status):
            why.append(f"killed by signal {signal.Signals(os.WTERMSIG(status)).name}")
            code = None
        else:
            code = os.waitstatus_to_exitcode(status)
            if code not in case.codes:
                why.append(f"exit {code}, expected {'/'.join(map(str, case.codes))}")
        if "panicked" in said or "memory allocation of" in said:
            why.append("a panic or an aborted allocation")
        elif not said and code != 0:
            why.append("no named message")
        if case.words and case.words not in said:
            why.append(f"the message does not say {case.words!r}")
        if peak > address_space:
            why.append("peak above the bound")
        if case.over_baseline and over > case.over_baseline:
            why.append(f"{over:.1f}x the input over the baseline, bound {case.over_baseline}x")
        if case.seconds is not None and seconds > case.seconds:
            why.append(f"{seconds:.1f} s of wall time, bound {case.seconds} s")
        mark = "ok" if not why else ("PENDING" if case.name in PENDING else "FAIL")
        note = f" [{PENDING[case.name]}]" if case.name in PENDING else ""
        print(f"{mark} {case.name}{note}: input {size / 1e6:.2f} MB, address space {address_space >> 20} MiB, "
              f"peak {peak / 1e6:.0f} MB{f' ({over:.1f}x over the baseline)' if case.over_baseline else ''}, {seconds:.1f} s wall, {cpu:.1f} s CPU, exit "
              f"{code if code is not None else '-'}{': ' + '; '.join(why) if why else ''}: {said[:160]}",
              flush=True)
        if not os.environ.get("KEEP"):
            shutil.rmtree(wdir, ignore_errors=True)
        if why:
            (pending if case.name in PENDING else failed).append(case.name)
    print(f"resources: {len(failed)} failed, {len(pending)} pending "
          f"({', '.join(pending) or 'none'}), {time.monotonic() - clock:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
