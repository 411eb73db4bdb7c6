#!/usr/bin/env python3
"""Peak memory of every file reader on hostile input (issue 12, point 4;
issue 23 for TOML): TOML and JSON scenarios (`validate`), a plan
(`check S P`), a campaign shard (`falsify S P --merge`) and a certificate
(`report`), each made of the shapes that cost the most per input byte (tiny
objects, tiny numbers, tables, arrays of arrays), near the reader's size
limit. Usage: `reader_memory.py TUBECERT WORKDIR [CASE...]`. Prints the peak
resident size per case and exits 1 if one is above 4x the file size plus 64
MiB (a small multiple of the input), or, for a TOML case, if its peak less the
baseline (the peak of validating a small scenario, measured first in the same
run) is above 10x the file (a TOML file over its 4 MiB cap must be refused at
the cap, fast), or if the exit code is not 1 or 2 (a refusal; never a panic
or a kill), or not 0 for the valid files of VALID (read, validated and
hashed). `report` presents what it can read, and `extract` writes what it
can, so their cases must exit 0, 1 or 2 (REPORTS; a hostile certificate is
still a report), held to the same bound."""
import json
import os
import shutil
import subprocess
import sys
import time

LIMIT_FACTOR, LIMIT_EXTRA = 4, 64 << 20
# TOML (scenario::toml_read) is read from the lexer's tokens straight into
# the structs, without a tree, and capped at 4 MiB: each TOML case is also
# held to 10x its size over the baseline, and to 30 s.
TOML_FACTOR = 10
# Valid files (exit 0): what a file costs once read, validated and hashed.
VALID = {"toml-gen-limits", "toml-hulls", "toml-agents", "json-agents-windows", "json-hulls-2d",
         "json-hulls-3d", "json-hulls-long-numbers"}
# TOML files over the cap: refused at it (exit 2, the message says so).
OVER_CAP = ("toml-over-cap-",)
# `report` writes a report of what it can read: exit 0 is fine too.
REPORTS = ("report-", "extract-")
SCENARIO_BYTES = 16 * 1024 * 1024 - 4096  # just under the scenario limit
TOML_BYTES = 4 * 1024 * 1024 - 4096  # just under the TOML cap
JSON_BYTES = 60 << 20  # under the 64 MiB JSON limit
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
    """A valid scenario of 10,000 small agents (the agent limit; ~90 bytes
    an agent): what the validated model costs."""
    head = ('format = "tubecert-scenario/v1"\nname = "agents"\ndimension = 2\n'
            'arena = { lo = [0, 0], hi = [40004, 10] }\n[defaults]\ndeadline = 10\n'
            'min_width = 0.1\nmax_width = 0.2\ndynamics = { model = "single_integrator" }\n')
    agent = '[[agents]]\nname="a%d"\nstart={lo=[%d,1],hi=[%d,2]}\ntarget={lo=[%d,8],hi=[%d,9]}\n'
    return head + "".join(agent % (i, 4 * i, 4 * i + 1, 4 * i, 4 * i + 1) for i in range(10_000))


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
    return '{"format": "tubecert-falsify/v1", "junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


def shard_shards() -> str:
    return '{"shards": [' + repeat("0", JSON_BYTES) + "]}"


PUBKEY = f"{ROOT}/certificates/TEST-ONLY-signing-key.pub.pem"


def envelope_with(member: str) -> str:
    """A DSSE envelope whose member `member` is a list of tiny objects (a
    forged one is read without a tree, its signatures bounded)."""
    head = '{"payloadType":"application/vnd.in-toto+json","payload":"e30=","signatures":[]'
    if member == "signatures":
        head = head[: -len("[]")]
        return head + "[" + repeat('{"a":0}', JSON_BYTES) + "]}"
    if member == "sig":  # one signature whose `sig` is the list
        head = head[: -len("[]")]
        return head + '[{"sig": [' + repeat('{"a":0}', JSON_BYTES) + "]}]}"
    return head + f', "{member}": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


def cert_junk() -> str:
    base = json.load(open(CERT))
    return json.dumps(base)[:-1] + ', "junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}"


def cert_detail() -> str:
    base = json.load(open(CERT))
    base["obligations"][0]["detail"]["junk"] = "__junk__"
    return json.dumps(base).replace('"__junk__"', "[" + repeat("[0]", JSON_BYTES) + "]", 1)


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


def cases(tubecert: str):
    validate = lambda p: [tubecert, "validate", p]
    check = lambda p: [tubecert, "check", SCENARIO, p]
    merge = lambda p: [tubecert, "falsify", SCENARIO, PLAN, "--merge", p, "--quiet"]
    report = lambda p: [tubecert, "report", p, "-o", p + ".html"]
    imports = lambda p: [tubecert, "import", p, "-o", p + ".plan.json"]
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
        ("replay-junk", lambda: '{"junk": [' + repeat('{"a":0}', JSON_BYTES) + "]}", "json",
         replay),
        ("replay-state", lambda: '{"format": "tubecert-counterexample/v1", "initial_state": ['
         + repeat("0", JSON_BYTES) + "]}", "json", replay),
        ("plan-segments", plan_segments, "json", check),
        ("shard-junk", shard_junk, "json", merge),
        ("shard-numbers", shard_shards, "json", merge),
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


# GNU time measures a command from a small process. A child of this script
# starts from the script's own size at fork (ru_maxrss counts it), which
# hides what a small file costs: without GNU time, peaks are upper bounds.
GNU_TIME = "/usr/bin/time" if os.path.exists("/usr/bin/time") else None


def peak_of(command: list, output: str = os.devnull) -> tuple:
    """The peak resident size of `command` and its exit code."""
    report = output + ".peak" if output != os.devnull else None
    if GNU_TIME and report:
        command = [GNU_TIME, "-f", "%M", "-o", report] + command
    with open(output, "w") as out:
        child = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(child.pid, 0)
    peak = usage.ru_maxrss * 1024
    if GNU_TIME and report:
        with open(report) as f:
            peak = int(f.read().split()[-1]) * 1024
        os.remove(report)
    return peak, os.waitstatus_to_exitcode(status)


def main() -> int:
    if sys.argv[1] == "--make":  # a child writes one file
        name, path = sys.argv[2:4]
        make = next(m for n, m, _, _ in cases("") if n == name)
        with open(path, "w") as f:
            f.write(make())
        return 0
    tubecert, work = sys.argv[1:3]
    os.environ["TUBECERT"] = tubecert  # for the child that runs `gen`
    only = set(sys.argv[3:])
    failed = 0
    # The baseline: a small scenario read, validated and hashed (a child's
    # peak starts from its parent's size at fork, so this is measured here).
    out = f"{work}/baseline.out"
    baseline = min(peak_of([tubecert, "validate", SCENARIO], out)[0] for _ in range(3))
    how = "GNU time" if GNU_TIME else "wait4, an upper bound: no /usr/bin/time"
    print(f"baseline (validate {os.path.basename(SCENARIO)}): {baseline / 1e6:.1f} MB ({how})",
          flush=True)
    for name, _, ext, command in cases(tubecert):
        if only and name not in only:
            continue
        path = f"{work}/hostile-{name}.{ext}"
        # Made by a child: a child's peak (ru_maxrss) starts from its
        # parent's resident size at fork, so this process stays small.
        subprocess.run([sys.executable, __file__, "--make", name, path], check=True)
        size = os.path.getsize(path)
        start = time.monotonic()
        peak, code = peak_of(command(path), f"{path}.out")
        seconds = time.monotonic() - start
        said = " ".join(open(f"{path}.out", errors="replace").read().split())
        limit = LIMIT_FACTOR * size + LIMIT_EXTRA
        if name in VALID:
            codes = (0,)
        elif name.startswith(REPORTS):
            codes = (0, 1, 2)
        else:
            codes = (1, 2)
        ok = code in codes and peak <= limit
        over = max(peak - baseline, 0) / size
        if ext == "toml":  # and fast: linear in the file
            ok = ok and over <= TOML_FACTOR and seconds < 30
        if name.startswith(OVER_CAP):
            ok = ok and "limited to" in said and seconds < 5
        mark = "ok" if ok else "FAIL"
        print(f"{mark} {name}: {size / 1e6:.1f} MB, peak {peak / 1e6:.0f} MB ({peak / size:.1f}x; "
              f"{over:.1f}x over the baseline), {seconds:.1f} s, exit {code}: {said[:150]}",
              flush=True)
        if not os.environ.get("KEEP"):
            os.remove(path)
            for output in (".html", ".s.json", ".p.json", ".plan.json"):
                if os.path.exists(path + output):
                    os.remove(path + output)  # a report's, extract's or import's
            if os.path.isdir(path + ".cx"):
                shutil.rmtree(path + ".cx")
        if not ok:
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
