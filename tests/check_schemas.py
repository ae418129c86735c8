#!/usr/bin/env python3
"""Validates every shipped file and every JSON file the CLI writes against designs/schema/*.json.

Usage: python3 tests/check_schemas.py COUNTERPOISE_BINARY REPO_DIR SCRATCH_DIR

Needs python3 and python3-jsonschema (Draft 2020-12, jsonschema >= 4.0), nothing else. Runs in
about 30 s on two cores (small --samples, --threads 1, one tool process at a time). SCRATCH_DIR is created if missing; the
files this test writes go in SCRATCH_DIR/schema-check-run/, which it empties first.

What it checks, each failure printed on one line as
    FAIL <file>: <schema>: at <JSON pointer>: <message>
1. The schemas: each is a valid Draft 2020-12 schema, the $ids are unique, a $defs entry of the
   same name in two schemas is identical (optimise-result and report share their copies), and
   every schema is exercised by at least one file below.
2. Shipped files: designs/*.json (designs by "format", designs/motors.json as a catalogue),
   designs/parts/*.json, tests/data/*.json (designs and state files), reports/*/report.json.
3. What the CLI writes, run on the seed design and variants of it:
   - `optimise --out` for none, torsion, extension, counterweight, central, torsion+central,
     torsion+counterweight (whose torsion spring is not needed), a per_pair design with
     torsion limits, and --search none: the written design (design.schema.json) and the
     --json result (optimise-result.schema.json);
   - `torque --json`: every shipped design at home (the seed with all three models), every
     optimised design (installed compensation), the state fixtures through --points, and a
     round trip of torque's own output through --points (state.schema.json, $defs/torqueOutput);
     unreachable poses (torque-unreachable.schema.json);
   - `workspace --json` and its summary.json (identical; workspace-summary.schema.json) with a
     task that passes, one that fails, and none;
   - `report --out`'s report.json and `compare --json` (report.schema.json), with and without a
     motors section.
4. Negative checks: mutated copies of validated documents (an unknown key, a key removed, a
   wrong type, the old provenance keys, ...) must fail their schema, at the expected place; for
   input files the tool is run on the same copy too, and the table says whether it rejects it.
5. Key parity with the parser: for every object in the designs, state files and the motor
   catalogue exercised above, a copy with one unknown key is given to the tool, whose error lists
   the keys it allows there ("allowed here: ..."). That list must equal the schema's properties at
   the same path, and the tool must accept unknown keys exactly where the schema allows
   additional properties (EXPECTED_DIFFERENCES lists the deliberate exceptions).
Prints "N passed, M failed" and exits 1 on any failure.
"""
import copy
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import time

try:
    import jsonschema
except ImportError:
    print("check_schemas: python3-jsonschema is not installed (apt-get install python3-jsonschema)")
    print("0 passed, 1 failed")
    sys.exit(1)
try:  # jsonschema >= 4.18
    from referencing import Registry, Resource
except ImportError:  # older jsonschema: RefResolver with a store
    Registry = None

TIMEOUT_S = 180
PROBE_KEY = "zz_schema_probe"

# Objects where the tool and the schema deliberately differ about unknown keys (section 5).
# (schema file, JSON pointer with array indices as 0) -> why. Each must occur, so a stale entry fails.
EXPECTED_DIFFERENCES = {
    ("design.schema.json", "/compensation/installed/provenance"):
        "output-only: the tool checks only that it is an object; the schema expects exactly the keys optimise writes",
    ("state.schema.json", "/pose"):
        "output-only: the tool ignores the value; the schema expects exactly the keys torque --json writes",
}

failures = []
passed = 0


def fail(msg):
    failures.append(msg)
    print("FAIL " + msg, flush=True)


def ok():
    global passed
    passed += 1


def rel(path):
    for base in (SCRATCH, REPO):
        if path.startswith(base + os.sep):
            return os.path.relpath(path, base)
    return path


def pointer(parts):
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in parts) or "(root)"


# ---------------------------------------------------------------------------- schemas

def load_schemas():
    schemas = {}
    for path in sorted(glob.glob(os.path.join(REPO, "designs", "schema", "*.json"))):
        name = os.path.basename(path)
        try:
            s = json.load(open(path, encoding="utf-8"))
            jsonschema.Draft202012Validator.check_schema(s)
        except (ValueError, jsonschema.exceptions.SchemaError) as e:
            fail(f"designs/schema/{name}: not a valid Draft 2020-12 schema: {str(e).splitlines()[0]}")
            continue
        schemas[name] = s
        ok()
    ids = {}
    for name, s in schemas.items():
        sid = s.get("$id")
        if not sid:
            fail(f"designs/schema/{name}: no $id")
        elif sid in ids:
            fail(f"designs/schema/{name}: $id {sid} also used by {ids[sid]}")
        else:
            ids[sid] = name
            ok()
    # A definition copied into several schemas must stay one definition.
    seen = {}
    for name, s in schemas.items():
        for d, body in s.get("$defs", {}).items():
            if d in seen and seen[d][1] != body:
                fail(f"designs/schema/{name}: $defs/{d} differs from the copy in {seen[d][0]} (keep copies identical or rename one)")
            elif d in seen:
                ok()
            else:
                seen[d] = (name, body)
    return schemas


def make_validator(file, fragment=None):
    """A validator for a schema file, or for the definition at JSON pointer `fragment` inside it;
    references between the schema files go by $id."""
    root = SCHEMAS[file]
    if Registry is not None:
        reg = Registry().with_resources([(s["$id"], Resource.from_contents(s)) for s in SCHEMAS.values() if "$id" in s])
        schema = {"$ref": root["$id"] + "#" + fragment} if fragment else root
        return jsonschema.Draft202012Validator(schema, registry=reg)
    # jsonschema < 4.18 (Debian 12 has 4.10): RefResolver, with the file as the referrer so that
    # its "#/..." references resolve inside it.
    store = {s["$id"]: s for s in SCHEMAS.values() if "$id" in s}
    schema = root
    for tok in (fragment or "").split("/")[1:]:
        schema = schema[tok]
    resolver = jsonschema.RefResolver(base_uri=root.get("$id", ""), referrer=root, store=store)
    return jsonschema.Draft202012Validator(schema, resolver=resolver)


VALIDATORS = {}
USED = set()


def schema_for(name):
    """name: a schema file name, or 'file.json#/$defs/x' for a definition inside it."""
    if name not in VALIDATORS:
        f, _, frag = name.partition("#")
        VALIDATORS[name] = make_validator(f, frag or None)
    return VALIDATORS[name]


def errors_of(doc, schema):
    return sorted(schema_for(schema).iter_errors(doc), key=lambda e: list(e.absolute_path))


def describe(e):
    msg = e.message
    if e.context:  # oneOf/anyOf: say what the closest branch wanted
        best = jsonschema.exceptions.best_match(e.context)
        msg += f" (closest: at {pointer(best.absolute_path)}: {best.message})"
    return msg if len(msg) < 400 else msg[:400] + "..."


def validate(doc, schema, label):
    USED.add(schema.split("#")[0])
    errs = errors_of(doc, schema)
    for e in errs[:10]:
        fail(f"{label}: {schema}: at {pointer(e.absolute_path)}: {describe(e)}")
    if len(errs) > 10:
        fail(f"{label}: {schema}: {len(errs) - 10} more errors")
    if not errs:
        ok()
    return not errs


def load_json(path):
    try:
        return json.load(open(path, encoding="utf-8"))
    except (OSError, ValueError) as e:
        fail(f"{rel(path)}: cannot read as JSON: {e}")
        return None


def validate_file(path, schema):
    doc = load_json(path)
    if doc is not None:
        validate(doc, schema, rel(path))
    return doc


# ---------------------------------------------------------------------------- running the tool

def run(args, expect=0, label=None):
    """Runs the binary; returns (rc, stdout, stderr), or None after a failure was recorded."""
    cmd = [BINARY] + args
    label = label or " ".join(os.path.basename(a) if os.sep in a else a for a in args)
    try:
        p = subprocess.run(cmd, cwd=RUN, capture_output=True, text=True, timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        fail(f"counterpoise {label}: no answer within {TIMEOUT_S} s")
        return None
    if expect is not None and p.returncode != expect:
        fail(f"counterpoise {label}: exit code {p.returncode}, expected {expect}: {p.stderr.strip()[:400]}")
        return None
    return p.returncode, p.stdout, p.stderr


def run_json(args, schema, expect=0, label=None):
    r = run(args, expect, label)
    if r is None:
        return None
    label = label or "counterpoise " + " ".join(os.path.basename(a) if os.sep in a else a for a in args)
    try:
        doc = json.loads(r[1])
    except ValueError as e:
        fail(f"{label}: standard output is not JSON: {e}")
        return None
    validate(doc, schema, f"stdout of {label}")
    return doc


def write_json(name, doc):
    path = os.path.join(RUN, name)
    with open(path, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    return path


def design_variant(name, change):
    d = copy.deepcopy(SEED)
    change(d)
    return write_json(name, d)


# ---------------------------------------------------------------------------- 2. shipped files

FORMATS = {"counterpoise-design/1": "design.schema.json", "counterpoise-motors/2": "motors.schema.json",
           "counterpoise-state/1": "state.schema.json", "counterpoise-parts/1": "parts.schema.json"}


def schema_by_format(path, doc, default):
    fmt = doc.get("format") if isinstance(doc, dict) else None
    if fmt is None:
        return default
    if fmt not in FORMATS:
        fail(f"{rel(path)}: no schema for format {fmt!r}")
        return None
    return FORMATS[fmt]


def check_shipped():
    files = []
    for path in sorted(glob.glob(os.path.join(REPO, "designs", "*.json"))):
        doc = load_json(path)
        if doc is not None:
            files.append((path, schema_by_format(path, doc, "design.schema.json")))
    for path in sorted(glob.glob(os.path.join(REPO, "designs", "parts", "*.json"))):
        files.append((path, "parts.schema.json"))
    for path in sorted(glob.glob(os.path.join(REPO, "tests", "data", "*.json"))):
        doc = load_json(path)
        if doc is not None:
            default = "state.schema.json" if path.endswith(".state.json") else "design.schema.json"
            files.append((path, schema_by_format(path, doc, default)))
    for path in sorted(glob.glob(os.path.join(REPO, "reports", "*", "report.json"))):
        files.append((path, "report.schema.json"))
    if not any(s == "parts.schema.json" for _, s in files):
        fail("designs/parts/: no parts file found")
    for path, schema in files:
        if schema:
            validate_file(path, schema)


# ---------------------------------------------------------------------------- 3. outputs

OPT = ["--samples", "2000", "--threads", "1", "--quiet"]
STRATEGIES = ["none", "torsion", "extension", "counterweight", "central", "torsion+central", "torsion+counterweight"]


def check_optimise():
    """Returns ({label: written design path}, {label: --json result})."""
    written, results = {}, {}
    # Catalogue parts (the buildable block) for the single crank springs; the rest --parts ideal, for time.
    runs = [(s, SEED_PATH, s, [] if s in ("torsion", "extension") else ["--parts", "ideal"]) for s in STRATEGIES]
    pp = design_variant("seed-per-pair.json", lambda d: (d["compensation"].update(sharing="per_pair"),
                                                         d["compensation"]["torsion_spring"].update(max_deflection=170, max_torque_Nm=0.05)))
    runs.append(("per-pair-torsion+counterweight", pp, "torsion+counterweight", []))
    runs.append(("torsion-search-none", SEED_PATH, "torsion", ["--search", "none"]))
    for label, design, strategy, extra in runs:
        out = os.path.join(RUN, f"opt-{label}.json")
        res = run_json(["optimise", design, "--strategy", strategy, "--json", "--out", out] + OPT + extra, "optimise-result.schema.json",
                       label=f"optimise {os.path.basename(design)} --strategy {strategy} {' '.join(extra)}".strip())
        if res is None:
            continue
        results[label] = res
        if res.get("design_file") != out:
            fail(f"optimise --strategy {strategy}: design_file is {res.get('design_file')!r}, expected {out!r}")
        doc = validate_file(out, "design.schema.json")
        if doc is not None:
            written[label] = out
    if "torsion+counterweight" in written:
        prov = load_json(written["torsion+counterweight"])["compensation"]["installed"]["provenance"]
        if not prov.get("not_needed"):
            print("note: torsion+counterweight no longer leaves an element out; the not_needed branch of the provenance is not exercised")
    return written, results


def check_torque(optimised):
    outputs = []
    t = "state.schema.json#/$defs/torqueOutput"
    for path in sorted(glob.glob(os.path.join(REPO, "designs", "*.json"))):
        doc = load_json(path)
        if not doc or doc.get("format", "counterpoise-design/1") != "counterpoise-design/1":
            continue
        models = ["exact", "fda", "seed-fda"] if path == SEED_PATH else ["exact"]
        for m in models:
            o = run_json(["torque", path, "--json", "--model", m], t)
            if o is not None:
                outputs.append(o)
    for label, path in optimised.items():
        o = run_json(["torque", path, "--json"], t)
        if o is None:
            continue
        installed = load_json(path)["compensation"]["installed"]["strategy"]
        if o.get("compensation", "none") != installed:
            fail(f"torque --json on {rel(path)}: compensation is {o.get('compensation')!r}, the design installs {installed!r}")
        outputs.append(o)
    for path in sorted(glob.glob(os.path.join(REPO, "tests", "data", "*.state.json"))):
        for m in ["exact", "fda", "seed-fda"]:
            run_json(["torque", "--points", path, "--json", "--model", m], t)
    # torque's own output, read back as a state file (docs/state-format.md: it round-trips)
    for k, o in enumerate(outputs[:4] + outputs[-1:]):
        p = write_json(f"torque-output-{k}.state.json", o)
        validate(o, "state.schema.json", rel(p))
        run_json(["torque", "--points", p, "--json"], t)
    # unreachable poses: not state files
    run_json(["torque", SEED_PATH, "--json", "--pose", "500,0,0,0,0,0"], "torque-unreachable.schema.json", expect=3)
    sing = design_variant("seed-singular.json", lambda d: d["workspace"].update(singularity_margin={"max_condition_number": 1}))
    o = run_json(["torque", sing, "--json"], "torque-unreachable.schema.json", expect=3)
    if o is not None and o.get("unreachable", {}).get("reason") != "near_singular":
        fail(f"torque --json on {rel(sing)}: expected a near_singular pose, got {o.get('unreachable')}")
    return outputs


def check_workspace():
    summaries = []
    fail_task = design_variant("seed-task-fails.json", lambda d: d["workspace"]["task"].update(box={"x": [-300, 300], "y": [-5, 5], "z": [-5, 5]}))
    no_task = os.path.join(REPO, "designs", "camera-positioner.json")
    cam = load_json(no_task)
    if cam and "task" in cam.get("workspace", {}):
        no_task = write_json("camera-no-task.json", {**cam, "workspace": {k: v for k, v in cam["workspace"].items() if k != "task"}})
    for label, design, extra in [("seed", SEED_PATH, ["--samples", "2000"]), ("task-fails", fail_task, ["--samples", "500"]),
                                 ("no-task-halton", no_task, ["--samples", "500", "--halton"])]:
        out = os.path.join(RUN, "workspace-" + label)
        shutil.rmtree(out, ignore_errors=True)
        o = run_json(["workspace", design, "--out", out, "--json", "--threads", "1", "--quiet"] + extra, "workspace-summary.schema.json")
        s = validate_file(os.path.join(out, "summary.json"), "workspace-summary.schema.json")
        if o is not None and s is not None and o != s:
            fail(f"workspace {label}: --json output differs from {rel(os.path.join(out, 'summary.json'))}")
        if s is not None:
            summaries.append(s)
    inside = [s.get("task_workspace_inside") for s in summaries]
    if not (True in inside and False in inside and None in inside):
        fail(f"workspace: expected runs with a task inside, a task not inside and no task; got task_workspace_inside {inside}")
    return summaries


def check_report():
    out = os.path.join(RUN, "report-seed")
    shutil.rmtree(out, ignore_errors=True)
    reports = []
    # --search none: the same keys as with the peak search (more: the tolerance corners), in a quarter of the time.
    if run(["report", SEED_PATH, "--out", out, "--search", "none"] + OPT) is not None:
        r = validate_file(os.path.join(out, "report.json"), "report.schema.json")
        if r is not None:
            reports.append(r)
    nm = design_variant("seed-no-motors.json", lambda d: d.pop("motors"))
    c = run_json(["compare", nm, "--json", "--search", "none", "--parts", "ideal", "--samples", "1000", "--threads", "1", "--quiet"], "report.schema.json")
    if c is not None:
        reports.append(c)
    return reports


# ---------------------------------------------------------------------------- 4. negative checks

def at(doc, ptr):
    for tok in [t for t in ptr.split("/") if t]:
        doc = doc[int(tok)] if isinstance(doc, list) else doc[tok]
    return doc


def mutate(doc, ops):
    d = copy.deepcopy(doc)
    for op, ptr, *val in ops:
        parent_ptr, _, key = ptr.rpartition("/")
        parent = at(d, parent_ptr)
        key = int(key) if isinstance(parent, list) else key
        if op == "set":
            parent[key] = val[0]
        elif op == "del":
            del parent[key]
    return d


def negative(name, doc, schema, ops, where, tool=None):
    """doc with ops must fail schema with an error at or below pointer `where`. tool: (args with
    {file}, expected exit code) to run the tool on the same file."""
    if doc is None:
        fail(f"negative check {name}: no document to mutate (an earlier step failed)")
        return
    if errors_of(doc, schema):
        fail(f"negative check {name}: the document to mutate does not validate against {schema} itself, so the check proves nothing")
        return
    bad = mutate(doc, ops)
    errs = errors_of(bad, schema)
    paths = [pointer(e.absolute_path) for e in errs]
    want = where or "(root)"
    if not errs:
        fail(f"negative check {name}: {schema} accepts the mutated document ({ops})")
    elif not any(p == want or p.startswith(want.rstrip("/") + "/") for p in paths):
        fail(f"negative check {name}: {schema} rejects it, but at {', '.join(sorted(set(paths)))} instead of {want}")
    else:
        ok()
    if tool:
        args, code = tool
        p = write_json(f"negative-{name}.json", bad)
        run([a.replace("{file}", p) for a in args], expect=code, label=f"{' '.join(args[:1])} on negative-{name}.json (expected exit {code})")


def check_negatives(optimised, results, torque_outputs, summaries, reports):
    tq = (["torque", "{file}"], 2)
    tq_accepts = (["torque", "{file}"], 0)
    seed = SEED
    opt = load_json(optimised["torsion+central"]) if "torsion+central" in optimised else None
    d = "design.schema.json"
    negative("design-unknown-top-key", seed, d, [("set", "/colour", "red")], "", tq)
    negative("design-unknown-crank-key", seed, d, [("set", "/crank/lenght", 49.4)], "/crank", tq)
    negative("design-mass-as-string", seed, d, [("set", "/platform/mass_kg", "0.1")], "/platform/mass_kg", tq)
    negative("design-name-with-slash", seed, d, [("set", "/name", "a/b")], "/name", tq)
    negative("design-empty-singularity-margin", seed, d, [("set", "/workspace/singularity_margin", {})], "/workspace/singularity_margin", tq)
    negative("design-torsion-max-deflection-zero", seed, d, [("set", "/compensation/torsion_spring/max_deflection", 0)],
             "/compensation/torsion_spring/max_deflection", tq)
    negative("design-torsion-max-torque-string", seed, d, [("set", "/compensation/torsion_spring/max_torque_Nm", "1")],
             "/compensation/torsion_spring/max_torque_Nm", tq)
    negative("design-installed-unknown-key", opt, d, [("set", "/compensation/installed/torsion_spring/0/k", 1)],
             "/compensation/installed/torsion_spring/0", tq)
    negative("design-installed-strategy-twice", opt, d, [("set", "/compensation/installed/strategy", "torsion+torsion")],
             "/compensation/installed/strategy", tq)
    negative("design-installed-central-missing", opt, d, [("del", "/compensation/installed/central_spring")], "/compensation", tq)
    negative("design-installed-torsion-bounds-missing", opt, d, [("del", "/compensation/torsion_spring")], "/compensation", tq)
    negative("design-installed-sets-per-pair", opt, d, [("set", "/compensation/sharing", "per_pair")], "/compensation/installed/torsion_spring", tq)
    negative("design-provenance-certified-key", opt, d, [("set", "/compensation/installed/provenance/certified_peak_torque_Nm", 0.02)],
             "/compensation/installed/provenance", tq_accepts)
    negative("design-provenance-no-worst-case", opt, d, [("del", "/compensation/installed/provenance/worst_case_peak_torque_Nm")],
             "/compensation/installed/provenance", tq_accepts)
    motors = load_json(os.path.join(REPO, "designs", "motors.json"))
    cat = (["compare", SEED_PATH, "--catalogue", "{file}", "--search", "none", "--parts", "ideal", "--samples", "50", "--threads", "1", "--quiet"], 2)
    negative("motors-no-stall-torque", motors, "motors.schema.json", [("del", "/motors/0/ratings/0/stall_torque_Nm")], "/motors/0/ratings/0", cat)
    negative("motors-unknown-key", motors, "motors.schema.json", [("set", "/motors/0/price", 3)], "/motors/0", cat)
    state = load_json(os.path.join(REPO, "tests", "data", "seed-symmetric.state.json"))
    pts = (["torque", "--points", "{file}"], 2)
    negative("state-five-legs", state, "state.schema.json", [("del", "/legs/5")], "/legs", pts)
    negative("state-unknown-leg-key", state, "state.schema.json", [("set", "/legs/0/tip", [0, 0, 0])], "/legs/0", pts)
    t = "state.schema.json#/$defs/torqueOutput"
    comp = next((o for o in torque_outputs if "compensation" in o), None)
    negative("torque-output-no-torque", torque_outputs[0] if torque_outputs else None, t, [("del", "/legs/0/torque_Nm")], "/legs/0",
             (["torque", "--points", "{file}"], 0))
    negative("torque-output-no-peak", torque_outputs[0] if torque_outputs else None, t, [("del", "/peak_torque_Nm")], "")
    negative("torque-output-no-motor-torque", comp, t, [("del", "/legs/2/motor_torque_Nm")], "/legs/2")
    negative("torque-output-pose-extra-key", torque_outputs[0] if torque_outputs else None, t, [("set", "/pose/offset_m", [0, 0, 0])], "/pose")
    negative("torque-unreachable-says-reachable", {"design": "x", "model": "exact", "reachable": False,
                                                   "unreachable": {"leg": 1, "message": "m", "reason": "crank_limit"}},
             "torque-unreachable.schema.json", [("set", "/reachable", True)], "/reachable")
    negative("torque-unreachable-singular-with-leg", {"design": "x", "model": "exact", "reachable": False,
                                                      "unreachable": {"leg": None, "message": "m", "reason": "near_singular"}},
             "torque-unreachable.schema.json", [("set", "/unreachable/leg", 2)], "/unreachable/leg")
    res = results.get("torsion")
    o = "optimise-result.schema.json"
    negative("optimise-no-worst-case", res, o, [("del", "/peak_torque_Nm/worst_case")], "/peak_torque_Nm")
    negative("optimise-certified-key", res, o, [("set", "/certified_peak_torque_Nm", 0.02)], "")
    negative("optimise-no-seconds", res, o, [("del", "/seconds")], "")
    negative("optimise-strategy-not-canonical", res, o, [("set", "/strategy", "central+torsion")], "/strategy")
    negative("optimise-unknown-parameter", res, o, [("set", "/parameters/torsion_spring.k", {"value": 0, "unit": "N m/rad", "lower": 0,
                                                                                               "upper": 1, "at_bound": False})], "/parameters")
    negative("optimise-leg-zero", res, o, [("set", "/worst_pose/leg", 0)], "/worst_pose/leg")
    rep = reports[0] if reports else None
    r = "report.schema.json"
    negative("report-no-models", rep, r, [("del", "/models")], "")
    negative("report-no-sizing", rep, r, [("del", "/strategies/1/sizing")], "/strategies/1")
    negative("report-seconds", rep, r, [("set", "/strategies/0/seconds", 1.0)], "/strategies/0")
    negative("report-history-seconds", rep, r, [("set", "/strategies/1/summary/history/0/seconds", 1.0)], "/strategies/1/summary/history/0")
    negative("report-samples-string", rep, r, [("set", "/samples", "2000")], "/samples")
    negative("report-no-parts", rep, r, [("del", "/strategies/2/parts")], "/strategies/2")
    negative("report-no-recommended-motor", rep, r, [("del", "/recommended_motor")], "")
    negative("report-unknown-spring-key", rep, r, [("set", "/strategies/0/springs/gas", {})], "/strategies/0/springs")
    ws = summaries[0] if summaries else None
    w = "workspace-summary.schema.json"
    negative("workspace-no-near-singular", ws, w, [("del", "/rejected/near_singular")], "/rejected")
    negative("workspace-extra-key", ws, w, [("set", "/extra", 1)], "")
    negative("workspace-task-null-with-failures", ws, w, [("set", "/task_workspace_inside", None)], "")
    negative("workspace-fraction-above-one", ws, w, [("set", "/reachable_fraction", 1.5)], "/reachable_fraction")
    parts = {os.path.basename(p): load_json(p) for p in glob.glob(os.path.join(REPO, "designs", "parts", "*.json"))}
    p = "parts.schema.json"
    ext = parts.get("extension-springs.json")
    if ext:
        cat_i = next(i for i, e in enumerate(ext["parts"]) if not e.get("made_to_order"))
        mto_i = next(i for i, e in enumerate(ext["parts"]) if e.get("made_to_order"))
        negative("parts-unknown-key", ext, p, [("set", f"/parts/{cat_i}/price_EUR", 1.0)], f"/parts/{cat_i}")
        negative("parts-catalogue-without-number", ext, p, [("set", f"/parts/{cat_i}/part_number", None)], f"/parts/{cat_i}")
        negative("parts-made-to-order-without-coils", ext, p, [("del", f"/parts/{mto_i}/active_coils")], f"/parts/{mto_i}")
        negative("parts-missing-source", ext, p, [("del", f"/parts/{cat_i}/source")], f"/parts/{cat_i}")
        negative("parts-kind-mismatch", ext, p, [("set", "/kind", "torsion_spring")], "/parts")
        negative("parts-negative-rate", ext, p, [("set", f"/parts/{cat_i}/rate_N_per_mm", -1)], f"/parts/{cat_i}/rate_N_per_mm")
    gas = parts.get("gas-springs.json")
    if gas:
        i = next(i for i, e in enumerate(gas["parts"]) if "force_F1_N" in e)
        negative("parts-gas-two-forces", gas, p, [("set", f"/parts/{i}/force_F1_range_N", {"min": 1, "max": 2, "step": 1})], f"/parts/{i}")


# ---------------------------------------------------------------------------- 5. key parity

ALLOWED_RE = re.compile(r'at (\S*): unknown key "' + PROBE_KEY + r'".*\(allowed here: ([^)]*)\)')


def object_pointers(doc, ptr=""):
    out = []
    if isinstance(doc, dict):
        out.append(ptr)
        for k, v in doc.items():
            out += object_pointers(v, ptr + "/" + k)
    elif isinstance(doc, list) and doc:
        out += object_pointers(doc[0], ptr + "/0")
    return out


def deref(schema_name, node):
    while isinstance(node, dict) and "$ref" in node:
        ref = node["$ref"]
        if not ref.startswith("#/"):
            break
        target = SCHEMAS[schema_name]
        for tok in ref[2:].split("/"):
            target = target[tok]
        merged = dict(target)
        merged.update({k: v for k, v in node.items() if k != "$ref"})
        if "properties" in node and "properties" in target:
            merged["properties"] = {**target["properties"], **node["properties"]}
        node = merged
    return node


def schema_at(schema_name, ptr):
    node = deref(schema_name, SCHEMAS[schema_name])
    for tok in [t for t in ptr.split("/") if t]:
        if tok.isdigit():
            pre = node.get("prefixItems", [])
            node = pre[int(tok)] if int(tok) < len(pre) else node.get("items")
        else:
            node = node.get("properties", {}).get(tok)
        if node is None:
            return None
        node = deref(schema_name, node)
    return node


def probe(schema_name, doc, ptr, args, seen):
    key = (schema_name, re.sub(r"/\d+", "/0", ptr))
    if key in seen:
        return
    seen.add(key)
    node = schema_at(schema_name, ptr)
    if node is None:
        fail(f"key parity: {schema_name} has no schema for {ptr or '(root)'}")
        return
    props = set(node.get("properties", {}))
    schema_closed = node.get("additionalProperties") is False
    bad = copy.deepcopy(doc)
    at(bad, ptr)[PROBE_KEY] = "probe"  # a string: objects of free text (sources) take any key with a string value
    path = write_json("probe.json", bad)
    r = run([a.replace("{file}", path) for a in args], expect=None)
    if r is None:
        return
    m = ALLOWED_RE.search(r[2])
    where = f"{schema_name} at {ptr or '(root)'}"
    expected = EXPECTED_DIFFERENCES.get(key)
    if expected:
        PROBED_DIFFERENCES.add(key)
    if m and m.group(1) != ptr + "/" + PROBE_KEY:
        fail(f"key parity: {where}: the tool reported the unknown key at {m.group(1)}")
        return
    tool_keys = set(m.group(2).split()) if m else None
    if tool_keys is None and r[0] != 0:
        fail(f"key parity: {where}: the tool rejected the probe without listing the allowed keys: {r[2].strip()[:300]}")
        return
    if tool_keys is None:  # the tool accepts any key here
        if schema_closed and not expected:
            fail(f"key parity: {where}: the tool accepts unknown keys, the schema does not (additionalProperties false)")
        elif not schema_closed and expected:
            fail(f"key parity: {where}: listed in EXPECTED_DIFFERENCES but tool and schema agree now; remove the entry")
        else:
            ok()
        return
    diff = []
    if tool_keys - props:
        diff.append("the tool allows " + ", ".join(sorted(tool_keys - props)) + " which the schema does not list")
    if props - tool_keys:
        diff.append("the schema lists " + ", ".join(sorted(props - tool_keys)) + " which the tool rejects")
    if not schema_closed:
        diff.append("the tool rejects unknown keys but the schema allows them (no additionalProperties false)")
    if diff and not expected:
        fail(f"key parity: {where}: " + "; ".join(diff))
    elif not diff and expected:
        fail(f"key parity: {where}: listed in EXPECTED_DIFFERENCES but tool and schema agree now; remove the entry")
    else:
        ok()


PROBED_DIFFERENCES = set()
_section_start = [0, 0]


def section(name):
    print(f"{name}: {passed - _section_start[0]} passed, {len(failures) - _section_start[1]} failed", flush=True)
    _section_start[:] = [passed, len(failures)]


def check_key_parity(optimised, torque_outputs):
    seen = set()
    designs = [SEED_PATH, os.path.join(REPO, "designs", "camera-positioner.json"), os.path.join(REPO, "designs", "motion-sim-rotary.json")]
    designs += sorted(p for p in glob.glob(os.path.join(REPO, "tests", "data", "*.json")) if not p.endswith(".state.json"))
    designs += [optimised[k] for k in sorted(optimised)]
    docs = [load_json(p) for p in designs]
    with_objective = copy.deepcopy(SEED)
    with_objective["compensation"]["objective"] = {}
    docs.append(with_objective)
    for doc in docs:
        if doc is None:
            continue
        for ptr in object_pointers(doc):
            probe("design.schema.json", doc, ptr, ["torque", "{file}"], seen)
    states = [load_json(p) for p in sorted(glob.glob(os.path.join(REPO, "tests", "data", "*.state.json")))]
    states += [o for o in torque_outputs if "compensation" in o][:1] + [o for o in torque_outputs if o.get("model") == "exact"][:1]
    for doc in states:
        if doc is None:
            continue
        for ptr in object_pointers(doc):
            probe("state.schema.json", doc, ptr, ["torque", "--points", "{file}"], seen)
    motors = load_json(os.path.join(REPO, "designs", "motors.json"))
    if motors is not None:
        for ptr in object_pointers(motors):
            probe("motors.schema.json", motors, ptr, ["compare", SEED_PATH, "--catalogue", "{file}", "--search", "none", "--parts", "ideal", "--samples", "50",
                                                      "--threads", "1", "--quiet"], seen)
    for key, why in EXPECTED_DIFFERENCES.items():
        if key not in PROBED_DIFFERENCES:
            fail(f"key parity: EXPECTED_DIFFERENCES entry {key} was never probed ({why}); remove it or add a file that has it")


# ---------------------------------------------------------------------------- main

def main():
    global BINARY, REPO, SCRATCH, RUN, SCHEMAS, SEED, SEED_PATH
    if len(sys.argv) != 4:
        print(__doc__.split("\n\n")[1])
        sys.exit(2)
    BINARY, REPO, SCRATCH = (os.path.abspath(a) for a in sys.argv[1:])
    RUN = os.path.join(SCRATCH, "schema-check-run")
    shutil.rmtree(RUN, ignore_errors=True)
    os.makedirs(RUN)
    start = time.time()
    SCHEMAS = load_schemas()
    SEED_PATH = os.path.join(REPO, "designs", "seed-6rss.json")
    SEED = load_json(SEED_PATH)
    if SEED is None or not SCHEMAS:
        print(f"{passed} passed, {len(failures)} failed")
        sys.exit(1)
    section("schemas")
    check_shipped()
    section("shipped files")
    optimised, results = check_optimise()
    section("optimise --out and --json")
    torque_outputs = check_torque(optimised)
    section("torque --json")
    summaries = check_workspace()
    section("workspace summary.json and --json")
    reports = check_report()
    section("report.json and compare --json")
    check_negatives(optimised, results, torque_outputs, summaries, reports)
    section("negative checks")
    check_key_parity(optimised, torque_outputs)
    section("key parity with the parser")
    for name in sorted(set(SCHEMAS) - USED):
        fail(f"designs/schema/{name}: no file was validated against it")
    print(f"check_schemas: {passed} passed, {len(failures)} failed ({time.time() - start:.1f} s)")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
