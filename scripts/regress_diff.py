#!/usr/bin/env python3
"""Helper of scripts/regress.sh (Python 3.11 standard library only).

    regress_diff.py plan ROOT [--only PATTERN] [--skip-slow]
        Classifies every ROOT/studies/**/*.toml by its content and prints the plan:
        one tab-separated line `KEY STUDY COMMAND SLOW` per (study, command) to run,
        and `#skip STUDY<TAB>REASON` for every file or command that is not run.

    regress_diff.py compare OUT_DIR PLAN [--only PATTERN]
        Compares OUT_DIR/base and OUT_DIR/new for every planned (study, command), prints
        one line each and a summary. Exit status 0 only if everything is the same.

What is excluded from the comparison (docs/outputs.md, "Determinism"):
  * in every *.json: the values of the timing keys in TIMING_KEYS, at any depth
    (metrics.json run.wall_time_s, run.real_time_factor and the MPC's
    controller.mean_solve_time_s / max_solve_time_s; controller.json solve_time);
  * in report.html: the contents of the key/value rows "generated", "wall time",
    "real-time factor", "timing", the seconds of "solve", and the "in X ms (real-time
    factor Y)" part of compare's per-configuration summary lines;
  * the marker files `.ridelab-output*` that newer binaries add to every output dir;
  * stderr (progress and timing lines); only exit status and, on failure, the first
    stderr line are compared. stdout is compared with the output path replaced by <OUT>.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import json
import os
import re
import sys
import tomllib
from pathlib import Path

# Commands whose runs take long (seconds to tens of seconds on 2 cores); slow_reason adds
# the half car's `ts synthesize` and everything that runs MPC.
SLOW_COMMANDS = {"train-nn", "tune-pid"}

# JSON keys whose values are wall-clock timings.
TIMING_KEYS = (
    "wall_time_s",
    "real_time_factor",
    "solve_time",
    "mean_solve_time_s",
    "max_solve_time_s",
)
JSON_TIMING_RE = re.compile(
    r'("(?:' + "|".join(TIMING_KEYS) + r')"\s*:\s*)(-?[0-9][0-9.eE+-]*|null)'
)
# report.html key/value rows that hold timestamps or timings.
HTML_KV_RE = re.compile(
    r'(<tr><th scope="row">(?:generated|wall time|real-time factor|timing)</th><td>)'
    r"[^<]*(</td></tr>)"
)
HTML_SOLVE_RE = re.compile(
    r'(<tr><th scope="row">solve</th><td>[0-9]+ iterations, )[0-9.eE+-]+ s(</td></tr>)'
)
# "NAME: 4 s simulated in 0.967 ms (real-time factor 4139), 410 steps, ..."
HTML_SUMMARY_RE = re.compile(
    r"( s simulated in )[0-9.]+ ms \(real-time factor [0-9.infNa]+\)"
)
MARKER_PREFIX = ".ridelab-output"


def key_of(study: str) -> str:
    return study.replace("/", "__")


def matches(study: str, pattern: str | None) -> bool:
    if not pattern:
        return True
    if any(c in pattern for c in "*?["):
        return fnmatch.fnmatch(study, pattern) or fnmatch.fnmatch(study, "*" + pattern + "*")
    return pattern in study


# --------------------------------------------------------------------------- plan


def is_table_array(v) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def classify(doc: dict) -> tuple[list[str], list[str]]:
    """(commands, reasons for commands or files not run) of one parsed TOML file."""
    keys = set(doc)
    skips: list[str] = []
    if is_table_array(doc.get("config")):
        return ["compare"], skips
    if isinstance(doc.get("optimize"), dict) and is_table_array(doc.get("parameter")):
        return ["optimize"], skips
    if "runs" in doc and isinstance(doc.get("scenario"), str):
        return ["montecarlo"], skips
    if is_table_array(doc.get("parameter")):
        return ["sweep"], skips
    if isinstance(doc.get("damper"), dict) and isinstance(doc.get("test"), dict):
        return ["characterize"], skips
    if isinstance(doc.get("inputs"), list) and isinstance(doc.get("outputs"), list):
        n = len(doc["inputs"])
        if n == 2:
            return ["fis-surface"], skips
        return [], [f"FIS file with {n} inputs: `fis surface` needs exactly two (only `fis eval` reads it)"]
    if isinstance(doc.get("model"), dict) and is_table_array(doc.get("tests")):
        cmds = ["ts-build", "ts-validate"]
        if isinstance(doc.get("synthesis"), dict):
            cmds.append("ts-synthesize")
        else:
            skips.append("T-S model without [synthesis]: `ts synthesize` not run")
        return cmds, skips
    if is_table_array(doc.get("case")):
        if isinstance(doc.get("network"), dict) and isinstance(doc.get("training"), dict):
            return ["train-nn"], skips
        if isinstance(doc.get("pid"), dict) and isinstance(doc.get("tuning"), dict):
            return ["tune-pid"], skips
        return [], ["has [[case]] but neither [network]+[training] (train nn) nor [pid]+[tuning] (tune pid)"]
    if {"vehicle", "road", "simulation"} <= keys:
        cmds = ["run", "linear", "freq"]
        design = doc.get("design")
        if isinstance(design, dict) and isinstance(design.get("lqr"), dict):
            cmds.append("design-lqr")
        return cmds, skips
    return [], [
        "no ridelab command reads a file with these top-level keys: "
        + (", ".join(sorted(keys)) or "(none)")
    ]


def control_type(scenario: Path, sets: dict) -> str | None:
    """`control.type` of a scenario file after a study's overrides (None if unreadable)."""
    try:
        with open(scenario, "rb") as fh:
            doc = tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError):
        return None
    control = doc.get("control")
    ctype = control.get("type") if isinstance(control, dict) else None
    if isinstance(sets.get("control"), dict):
        ctype = sets["control"].get("type", ctype)
    if "control.type" in sets:
        ctype = sets["control.type"]
    return ctype if isinstance(ctype, str) else None


def slow_reason(path: Path, doc: dict, cmd: str) -> str | None:
    """Why a (study, command) is slow: the long commands, and anything that runs MPC
    (a QP per controller sample: seconds per simulated second)."""
    if cmd == "ts-synthesize":
        model = doc.get("model") if isinstance(doc.get("model"), dict) else {}
        if model.get("type") == "affine":
            return None  # a small model written in TOML: milliseconds
        return "`ts synthesize` of the half car: H-infinity LMIs with a gamma bisection"
    if cmd in SLOW_COMMANDS:
        return f"`{cmd.replace('-', ' ', 1)}` is slow"
    runs: list[tuple[Path, dict]] = []
    if cmd == "run":
        runs = [(path, {})]
    elif cmd == "compare":
        runs = [
            (path.parent / c.get("scenario", ""), c.get("set") or {})
            for c in doc.get("config", [])
            if isinstance(c, dict)
        ]
    elif cmd in ("sweep", "optimize", "montecarlo") and isinstance(doc.get("scenario"), str):
        runs = [(path.parent / doc["scenario"], doc.get("set") or {})]
    if any(control_type(f, s) == "mpc" for f, s in runs):
        return "runs the MPC controller, a QP per sample"
    return None


def cmd_plan(args: list[str]) -> int:
    root = Path(args[0])
    only, skip_slow = None, False
    rest = args[1:]
    while rest:
        a = rest.pop(0)
        if a == "--only":
            only = rest.pop(0)
        elif a == "--skip-slow":
            skip_slow = True
        else:
            print(f"regress_diff.py plan: unknown argument {a}", file=sys.stderr)
            return 2
    files = sorted(p.relative_to(root).as_posix() for p in (root / "studies").rglob("*.toml"))
    for study in files:
        if not matches(study, only):
            continue
        try:
            with open(root / study, "rb") as fh:
                doc = tomllib.load(fh)
        except (OSError, tomllib.TOMLDecodeError) as e:
            print(f"#skip\t{study}\tnot readable as TOML: {e}")
            continue
        cmds, skips = classify(doc)
        for reason in skips:
            print(f"#skip\t{study}\t{reason}")
        for c in cmds:
            why = slow_reason(root / study, doc, c)
            if why and skip_slow:
                print(f"#skip\t{study}\t`{c.replace('-', ' ', 1)}` skipped (--skip-slow: {why})")
                continue
            print(f"{key_of(study)}\t{study}\t{c}\t{int(why is not None)}")
    return 0


# --------------------------------------------------------------------------- compare


def read_text(p: Path) -> str | None:
    try:
        return p.read_text(errors="replace")
    except OSError:
        return None


def first_line(text: str | None) -> str:
    for line in (text or "").splitlines():
        if line.strip():
            return line.strip()
    return "(no stderr)"


def list_files(d: Path) -> set[str]:
    out = set()
    if not d.is_dir():
        return out
    for dirpath, dirnames, filenames in os.walk(d):
        for f in filenames:
            if f.startswith(MARKER_PREFIX):
                continue
            out.add(Path(dirpath, f).relative_to(d).as_posix())
    return out


def mask_json(b: bytes) -> bytes:
    return JSON_TIMING_RE.sub(lambda m: m.group(1) + '"<timing>"', b.decode("utf-8", "replace")).encode()


def mask_html(b: bytes) -> bytes:
    t = b.decode("utf-8", "replace")
    t = HTML_KV_RE.sub(r"\1<masked>\2", t)
    t = HTML_SOLVE_RE.sub(r"\1<masked> s\2", t)
    t = HTML_SUMMARY_RE.sub(r"\1<masked>", t)
    return t.encode()


def csv_detail(name: str, a: bytes, b: bytes) -> str:
    ra = list(csv.reader(io.StringIO(a.decode("utf-8", "replace"))))
    rb = list(csv.reader(io.StringIO(b.decode("utf-8", "replace"))))
    if not ra or not rb:
        return f"{name}: one side is empty"
    ha, hb = ra[0], rb[0]
    if ha != hb:
        for j in range(max(len(ha), len(hb))):
            x = ha[j] if j < len(ha) else "(none)"
            y = hb[j] if j < len(hb) else "(none)"
            if x != y:
                return f"{name}: header column {j + 1}: {x} vs {y}"
    for i in range(1, max(len(ra), len(rb))):
        if i >= len(ra) or i >= len(rb):
            return f"{name}: base has {len(ra) - 1} rows, new {len(rb) - 1} (first extra row {i})"
        if ra[i] != rb[i]:
            for j in range(max(len(ra[i]), len(rb[i]))):
                x = ra[i][j] if j < len(ra[i]) else "(none)"
                y = rb[i][j] if j < len(rb[i]) else "(none)"
                if x != y:
                    col = ha[j] if j < len(ha) else f"#{j + 1}"
                    at = f" ({ha[0]}={ra[i][0]})" if j > 0 and ha and ra[i] and ra[i][0] == rb[i][0] else ""
                    return f"{name}: row {i}{at} column {col}: {x} vs {y}"
    return f"{name}: differs in bytes only (line endings or quoting)"


def json_first_diff(a, b, path=""):
    if type(a) is not type(b):
        return path, a, b
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}.{k}".lstrip("."), a.get(k, "(missing)"), b.get(k, "(missing)")
            r = json_first_diff(a[k], b[k], f"{path}.{k}")
            if r:
                return r
        return None
    if isinstance(a, list):
        for i in range(max(len(a), len(b))):
            if i >= len(a) or i >= len(b):
                return f"{path}[{i}]", "(missing)" if i >= len(a) else a[i], "(missing)" if i >= len(b) else b[i]
            r = json_first_diff(a[i], b[i], f"{path}[{i}]")
            if r:
                return r
        return None
    return None if a == b else (path, a, b)


def json_detail(name: str, a: bytes, b: bytes) -> str:
    try:
        # Numbers as their text, so that 1.0 and 1 differ as they do in the bytes.
        ja = json.loads(a, parse_float=str, parse_int=str)
        jb = json.loads(b, parse_float=str, parse_int=str)
    except ValueError as e:
        return f"{name}: not JSON ({e})"
    r = json_first_diff(ja, jb)
    if r is None:
        return f"{name}: differs in formatting only"
    p, x, y = r

    def short(v):
        s = json.dumps(v) if not isinstance(v, str) else v
        return s if len(s) <= 80 else s[:77] + "..."

    return f"{name}: {p.lstrip('.') or '(top level)'}: {short(x)} vs {short(y)}"


def text_detail(name: str, a: bytes, b: bytes) -> str:
    la = a.decode("utf-8", "replace").splitlines()
    lb = b.decode("utf-8", "replace").splitlines()
    for i in range(max(len(la), len(lb))):
        x = la[i] if i < len(la) else "(end of file)"
        y = lb[i] if i < len(lb) else "(end of file)"
        if x != y:
            def short(s):
                return s if len(s) <= 100 else s[:97] + "..."
            return f"{name}: line {i + 1}: {short(x)!r} vs {short(y)!r}"
    return f"{name}: differs in line endings only"


def compare_dirs(da: Path, db: Path) -> tuple[list[str], list[str], list[str]]:
    """(differing data files, differing report files, details)."""
    fa, fb = list_files(da), list_files(db)
    data, report, details = [], [], []
    for rel in sorted(fa | fb):
        name = rel
        if rel not in fa or rel not in fb:
            data.append(f"{name} (only in {'new' if rel not in fa else 'base'})")
            continue
        a, b = (da / rel).read_bytes(), (db / rel).read_bytes()
        if a == b:
            continue
        base = rel.rsplit("/", 1)[-1]
        if base.endswith(".json"):
            if mask_json(a) == mask_json(b):
                continue
            data.append(name)
            details.append(json_detail(name, mask_json(a), mask_json(b)))
        elif base.endswith(".html"):
            ma, mb = mask_html(a), mask_html(b)
            if ma == mb:
                continue
            report.append(name)
            details.append(text_detail(name, ma, mb))
        elif base.endswith(".csv"):
            data.append(name)
            details.append(csv_detail(name, a, b))
        elif base.endswith((".toml", ".svg", ".txt")):
            data.append(name)
            details.append(text_detail(name, a, b))
        else:
            data.append(name)
            details.append(f"{name}: binary files differ ({len(a)} vs {len(b)} bytes)")
    return data, report, details


def fmt_time(p: Path) -> str:
    t = read_text(p)
    try:
        return f"{int(t) / 1000:.2f} s"
    except (TypeError, ValueError):
        return "?"


def cmd_compare(args: list[str]) -> int:
    out = Path(args[0])
    plan = Path(args[1])
    only = None
    if len(args) >= 4 and args[2] == "--only":
        only = args[3]
    pairs, skips = [], []
    for line in plan.read_text().splitlines():
        if not line.strip():
            continue
        f = line.split("\t")
        if f[0] == "#skip":
            if matches(f[1], only):
                skips.append((f[1], f[2]))
            continue
        key, study, cmd, slow = f
        if matches(study, only):
            pairs.append((key, study, cmd, slow == "1"))
    for study, reason in skips:
        print(f"skipped   {study}: {reason}")
    counts = {"same": 0, "same (both fail)": 0, "differs": 0, "report only": 0, "fails": 0, "not run": 0}
    width = max((len(f"{s} {c}") for _, s, c, _ in pairs), default=20)
    for key, study, cmd, _slow in pairs:
        label = f"{study} {cmd.replace('-', ' ', 1)}".ljust(width + 1)
        logs = {s: out / "logs" / s / key for s in ("base", "new")}
        rc = {s: read_text(logs[s] / f"{cmd}.rc") for s in logs}
        times = f"[base {fmt_time(logs['base'] / f'{cmd}.time')}, new {fmt_time(logs['new'] / f'{cmd}.time')}]"
        if rc["base"] is None or rc["new"] is None:
            missing = " and ".join(s for s in ("base", "new") if rc[s] is None)
            print(f"{label}: not run on {missing}")
            counts["not run"] += 1
            continue
        rc = {s: int(rc[s].strip() or "1") for s in rc}
        err = {s: first_line(read_text(logs[s] / f"{cmd}.stderr")) for s in logs}
        outdir = {s: f"{out.as_posix()}/{s}/{key}/{cmd}" for s in logs}
        err_n = {s: err[s].replace(outdir[s], "<OUT>") for s in logs}
        if rc["base"] != 0 or rc["new"] != 0:
            if rc["base"] != 0 and rc["new"] != 0:
                if err_n["base"] == err_n["new"]:
                    print(f"{label}: same (both fail: {err['new']}) {times}")
                    counts["same (both fail)"] += 1
                else:
                    print(f"{label}: differs: both fail, base: {err['base']} | new: {err['new']} {times}")
                    counts["differs"] += 1
            else:
                side = "base" if rc["base"] != 0 else "new"
                print(f"{label}: fails on {side}: {err[side]} (exit {rc[side]}) {times}")
                counts["fails"] += 1
            continue
        data, report, details = compare_dirs(out / "base" / key / cmd, out / "new" / key / cmd)
        if cmd not in ("linear", "design-lqr"):
            so = {}
            for s in logs:
                t = (read_text(logs[s] / f"{cmd}.stdout") or "")
                so[s] = t.replace(str((Path.cwd() / outdir[s])), "<OUT>").replace(outdir[s], "<OUT>")
            if so["base"] != so["new"]:
                data.append("(stdout)")
                details.append(text_detail("(stdout)", so["base"].encode(), so["new"].encode()))
        if data:
            print(f"{label}: differs: {', '.join(data + report)} {times}")
            counts["differs"] += 1
        elif report:
            print(f"{label}: differs (report only): {', '.join(report)} {times}")
            counts["report only"] += 1
        else:
            print(f"{label}: same {times}")
            counts["same"] += 1
        for d in details:
            print(f"    {d}")
    total = len(pairs)
    summary = ", ".join(f"{v} {k}" for k, v in counts.items() if v or k == "same")
    print(f"\n{total} (study, command) pairs: {summary}; {len(skips)} skipped")
    bad = counts["differs"] + counts["report only"] + counts["fails"] + counts["not run"]
    print("RESULT: all same" if bad == 0 and total > 0 else "RESULT: DIFFERENCES" if bad else "RESULT: nothing compared")
    return 0 if bad == 0 and total > 0 else 1


def main() -> int:
    if len(sys.argv) < 3 or sys.argv[1] not in ("plan", "compare"):
        print(__doc__, file=sys.stderr)
        return 2
    if sys.argv[1] == "plan":
        return cmd_plan(sys.argv[2:])
    return cmd_compare(sys.argv[2:])


if __name__ == "__main__":
    sys.exit(main())
