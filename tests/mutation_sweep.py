#!/usr/bin/env python3
"""Mutation sweep of the shipped studies: the acceptance check of the reliability issue
(Python 3.11 standard library only).

    python3 tests/mutation_sweep.py [--ridelab PATH] [--limit N] [--jobs J]
                                    [--only PATTERN] [--keep DIR] [--strict-messages]
                                    [--timeout S] [--records FILE] [--baseline]

Takes every studies/**/*.toml, decides which command reads it (the rules of
scripts/regress_diff.py `classify()`, imported from there), and runs the CLI on
deterministic mutations of it (`random.Random(0)`), --limit of them (default 2000) in
all, spread round-robin over the files and, inside a file, over the kinds of
mutation:

  * value:     every numeric leaf (also array elements, `name[i]`) replaced by each of
               0, -1, nan, inf, -inf, 1e300, 1e-300, "abc", [1.0, 2.0];
  * delete:    every key deleted, leaves and tables (also inside arrays of tables);
  * unknown:   an unknown key `zz_unknown_key = 1` added at the root and in every table;
  * truncate:  the file's text cut at 8 byte offsets (5 random, 3 at line starts).

Before mutating, every file is parsed with tomllib, written back with the small TOML
serializer below (tables, arrays of tables, inline tables inside arrays, quoted keys,
nan/inf literals) and parsed again: the sweep refuses to start if that round trip changes
a value. Mutated files are written by that serializer (comments are lost); truncations
cut the original bytes.

Each worker (--jobs, default 2) has its own copy of the whole studies tree in a temporary
directory, so relative references (`scenario = "x.toml"`, a FIS `file`, NN weights JSON)
resolve; a mutation is written in place into the copy, run from the copy's root with a
fresh output directory outside it, and the file is restored afterwards.

Commands and caps (a debug build renders every PNG plot slowly: ~0.5 s each):
  * scenario ([vehicle]+[road]+[simulation])  -> `run FILE --out DIR
                 --set simulation.duration=0.05` (the --set is left out when the mutation
                 is at simulation.duration or deletes [simulation], or when the mutated
                 file no longer has simulation.duration, e.g. after a truncation);
  * [[config]]                                -> `compare FILE --out DIR`;
  * [[parameter]]                             -> `sweep FILE --out DIR`;
  * [damper]+[test]                           -> `characterize FILE --out DIR`;
  * FIS, two inputs                           -> `fis surface FILE --out DIR --points 5`;
  * [model]+[[tests]]                         -> `ts validate FILE --out DIR
                 --set validation.duration=0.05` (same rule for leaving the --set out).
  compare and sweep take no --set: in every worker's copy the scenario files are capped
  at rest instead (their [simulation] duration rewritten to 0.05 s; a file being mutated
  is mutated from its original text), so the runs they start are short; and a compare or
  sweep study is mutated from a copy that plots one channel (`[plots] channels` cut to
  its first entry, or `["body.heave"]` added), since the PNG plots, not the
  simulations, are what a debug build spends its time on.
Skipped (inherently slow in a debug build): optimize, montecarlo, train nn, tune pid,
ts synthesize, and any file whose runs use the MPC controller (regress_diff.slow_reason).
`linear`, `freq` and `design lqr` are not run (they read the same scenarios as `run`).
With --baseline every selected file is first run once unmutated (capped as above), and a
file whose unmutated run fails is skipped and listed.

Checks of every mutation (categories in the summary):
  panic       exit status 101 or 134, killed by a signal, or stderr containing
              "panicked at", "RUST_BACKTRACE", "memory allocation of" or
              "fatal runtime error";
  hang        still running after --timeout seconds (default 20): the process group is
              killed;
  nan-inf     exit 0 and a NaN or an infinity written as a value into an output file:
              CSV fields, JSON values (NaN/Infinity tokens and "nan"/"inf" strings), TOML
              floats, HTML table cells and SVG <text>, and NaN/inf words in numeric
              contexts of HTML/SVG/TXT ("real-time factor inf", ">NaN<");
  partial     any entry left beside the output directory once the process has exited
              (`.out.partial-PID`, `.out.old-PID`, a lock file), or an output directory
              left behind by a failed run;
  no-key      exit 1 (a refusal) whose stderr does not name the key: value and delete
              mutations need the dotted path or its last key (for a deleted table also
              any key inside it); unknown keys need the unknown key's name; a truncation
              that is no longer TOML needs a syntax message with "line", one that still
              parses needs a key it lost or changed. The input file's path is removed from
              stderr before matching. Always listed; fails the script only with
              --strict-messages.
Also listed, not failures: unknown keys that were accepted (exit 0), and exit statuses
other than 0 and 1.

Exit status: 1 if there is any panic, hang, nan-inf or partial (or, with
--strict-messages, no-key); 2 for a setup error; else 0. The output is a summary table
(per category and per command, with the runs' wall and CPU seconds), every failure with a
one-line repro (the command line and the mutation), and the total wall time. --keep DIR keeps every output directory and the
mutated input under DIR/<n>/; --records FILE writes one JSON line per mutation.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import io
import json
import math
import os
import queue
import random
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import regress_diff  # noqa: E402  (classify, slow_reason, matches)

CAP_DURATION = 0.05
UNKNOWN_KEY = "zz_unknown_key"
VALUES: list[tuple[str, object]] = [
    ("0", 0),
    ("-1", -1),
    ("nan", math.nan),
    ("inf", math.inf),
    ("-inf", -math.inf),
    ("1e300", 1e300),
    ("1e-300", 1e-300),
    ('"abc"', "abc"),
    ("[1.0, 2.0]", [1.0, 2.0]),
]
N_TRUNC_RANDOM = 5
N_TRUNC_LINES = 3
PANIC_MARKERS = ("panicked at", "RUST_BACKTRACE", "memory allocation of", "fatal runtime error")
OUTPUT_SUFFIXES = (".csv", ".json", ".html", ".toml", ".svg", ".txt")

# --------------------------------------------------------------------------- TOML writer

BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def toml_key(k: str) -> str:
    return k if BARE_KEY.match(k) else toml_str(k)


def toml_str(s: str) -> str:
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ch == "\r":
            out.append("\\r")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def toml_float(x: float) -> str:
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    r = repr(x)
    if "e" in r or "E" in r:
        mant, exp = r.lower().split("e")
        if "." not in mant:
            mant += ".0"
        return f"{mant}e{exp}"
    return r if "." in r else r + ".0"


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return toml_float(v)
    if isinstance(v, str):
        return toml_str(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if hasattr(v, "isoformat"):
        return v.isoformat()
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def is_aot(v) -> bool:
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _emit_table(lines: list[str], prefix: list[str], table: dict, header: str | None) -> None:
    if header is not None:
        if lines:
            lines.append("")
        lines.append(header)
    subs = []
    for k, v in table.items():
        if isinstance(v, dict) or is_aot(v):
            subs.append((k, v))
        else:
            lines.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v in subs:
        path = prefix + [toml_key(k)]
        if isinstance(v, dict):
            _emit_table(lines, path, v, "[" + ".".join(path) + "]")
        else:
            for el in v:
                _emit_table(lines, path, el, "[[" + ".".join(path) + "]]")


def dumps(doc: dict) -> str:
    lines: list[str] = []
    _emit_table(lines, [], doc, None)
    return "\n".join(lines) + "\n"


def same(a, b) -> bool:
    """Deep equality with nan == nan and float/int kept apart."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


# --------------------------------------------------------------------------- paths

def fmt_path(segs: list) -> str:
    out = ""
    for s in segs:
        if isinstance(s, int):
            out += f"[{s}]"
        else:
            out += ("." if out else "") + toml_key(s)
    return out


def last_key(segs: list) -> str | None:
    for s in reversed(segs):
        if isinstance(s, str):
            return s
    return None


def get_at(doc, segs):
    for s in segs:
        doc = doc[s]
    return doc


def has_path(doc, segs) -> bool:
    try:
        get_at(doc, segs)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def walk(node, segs, numeric, keys, tables):
    """Collects numeric leaves, every key, and every table (dicts) of a parsed doc."""
    if isinstance(node, dict):
        tables.append(list(segs))
        for k, v in node.items():
            keys.append(segs + [k])
            walk(v, segs + [k], numeric, keys, tables)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            walk(v, segs + [i], numeric, keys, tables)
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        numeric.append(list(segs))


def subtree_keys(node) -> set[str]:
    out = set()
    if isinstance(node, dict):
        for k, v in node.items():
            out.add(k)
            out |= subtree_keys(v)
    elif isinstance(node, list):
        for v in node:
            out |= subtree_keys(v)
    return out


def diff_keys(a, b, segs=None) -> set[str]:
    """Key names (and dotted paths) that differ between the original a and a truncated b."""
    segs = segs or []
    out = set()
    if isinstance(a, dict):
        for k, v in a.items():
            if not isinstance(b, dict) or k not in b:
                out |= {k, fmt_path(segs + [k])}
            elif not same(v, b[k]):
                out |= {k, fmt_path(segs + [k])}
                out |= diff_keys(v, b[k], segs + [k])
    elif isinstance(a, list) and isinstance(b, list):
        for i, v in enumerate(a):
            if i >= len(b) or not same(v, b[i]):
                if i < len(b):
                    out |= diff_keys(v, b[i], segs + [i])
                else:
                    out |= subtree_keys(v)
    return out


# --------------------------------------------------------------------------- plan

@dataclass
class Study:
    rel: str  # studies/... relative to the tree root
    command: str  # one of the keys of COMMANDS
    text: bytes
    doc: dict
    cap_path: list | None  # path capped with --set, if any


@dataclass
class Mutation:
    idx: int
    study: Study
    kind: str  # value | delete | unknown | truncate
    desc: str
    segs: list | None
    content: bytes
    accept: set[str] = field(default_factory=set)  # words that name the key
    syntax_ok: bool = False  # a "line N" message counts
    cap: bool = True


COMMANDS = {
    "run": lambda f, o: ["run", f, "--out", o],
    "compare": lambda f, o: ["compare", f, "--out", o],
    "sweep": lambda f, o: ["sweep", f, "--out", o],
    "characterize": lambda f, o: ["characterize", f, "--out", o],
    "fis-surface": lambda f, o: ["fis", "surface", f, "--out", o, "--points", "5"],
    "ts-validate": lambda f, o: ["ts", "validate", f, "--out", o],
}
CAPS = {"run": ["simulation", "duration"], "ts-validate": ["validation", "duration"]}


def plan(root: Path, only: str | None) -> tuple[list[Study], list[tuple[str, str]]]:
    studies, skipped = [], []
    for p in sorted((root / "studies").rglob("*.toml")):
        rel = p.relative_to(root).as_posix()
        if not regress_diff.matches(rel, only):
            continue
        text = p.read_bytes()
        try:
            doc = tomllib.loads(text.decode())
        except (UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
            skipped.append((rel, f"not TOML: {e}"))
            continue
        cmds, reasons = regress_diff.classify(doc)
        for r in reasons:
            skipped.append((rel, r))
        chosen = None
        for c in cmds:
            if c in ("linear", "freq", "design-lqr", "ts-build"):
                continue
            if c not in COMMANDS:
                skipped.append((rel, f"`{c.replace('-', ' ', 1)}` is slow in a debug build"))
                continue
            why = regress_diff.slow_reason(p, doc, c)
            if why:
                skipped.append((rel, f"`{c.replace('-', ' ', 1)}`: {why}"))
                continue
            chosen = c
        if chosen is None:
            continue
        cap = CAPS.get(chosen)
        if cap and not isinstance(get_at(doc, cap) if has_path(doc, cap) else None, (int, float)):
            cap = None
        if chosen in ("compare", "sweep"):
            text, doc = plot_capped(text, doc)
        studies.append(Study(rel, chosen, text, doc, cap))
    return studies, skipped


def capped_text(text: bytes) -> bytes | None:
    """A scenario's text with its [simulation] duration set to CAP_DURATION (or None)."""
    t = text.decode()
    m = re.search(r"(?m)^\[simulation\][ \t]*(#.*)?$", t)
    if not m:
        return None
    nxt = re.search(r"(?m)^\[", t[m.end():])
    end = m.end() + (nxt.start() if nxt else len(t) - m.end())
    sec = t[m.end():end]
    new, n = re.subn(r"(?m)^(duration[ \t]*=[ \t]*)[^#\n]+", rf"\g<1>{CAP_DURATION} ", sec, count=1)
    if n != 1:
        return None
    out = t[: m.end()] + new + t[end:]
    try:
        a, b = tomllib.loads(t), tomllib.loads(out)
    except tomllib.TOMLDecodeError:
        return None
    a["simulation"]["duration"] = CAP_DURATION
    return out.encode() if same(a, b) else None


def plot_capped(text: bytes, doc: dict) -> tuple[bytes, dict]:
    """A compare or sweep study with one plotted channel (`[plots] channels`), the cap of
    those commands: every plot is a PNG that a debug build encodes slowly."""
    plots = doc.get("plots")
    t = text.decode()
    if plots is None:
        new = t + ("" if t.endswith("\n") else "\n") + '\n[plots]\nchannels = ["body.heave"]\n'
        want = _copy(doc)
        want["plots"] = {"channels": ["body.heave"]}
    elif isinstance(plots, dict) and isinstance(plots.get("channels"), list) and len(plots["channels"]) > 1 \
            and isinstance(plots["channels"][0], str):
        m = re.search(r"(?m)^\[plots\][ \t]*(#.*)?$", t)
        if not m:
            return text, doc
        nxt = re.search(r"(?m)^\[", t[m.end():])
        end = m.end() + (nxt.start() if nxt else len(t) - m.end())
        sec, n = re.subn(r"(?ms)^channels[ \t]*=[ \t]*\[.*?\]", "channels = " + toml_value(plots["channels"][:1]),
                         t[m.end():end], count=1)
        if n != 1:
            return text, doc
        new = t[: m.end()] + sec + t[end:]
        want = _copy(doc)
        want["plots"]["channels"] = plots["channels"][:1]
    else:
        return text, doc
    try:
        got = tomllib.loads(new)
    except tomllib.TOMLDecodeError:
        return text, doc
    return (new.encode(), got) if same(got, want) else (text, doc)


def mutations_of(st: Study, rng: random.Random) -> dict[str, list[Mutation]]:
    doc = st.doc
    numeric, keys, tables = [], [], []
    walk(doc, [], numeric, keys, tables)
    out: dict[str, list[Mutation]] = {"value": [], "delete": [], "unknown": [], "truncate": []}

    def mk(kind, desc, segs, newdoc=None, content=None):
        if content is None:
            content = dumps(newdoc).encode()
        m = Mutation(0, st, kind, desc, segs, content)
        if st.cap_path is not None:
            if segs is not None and st.cap_path[: len(segs)] == segs:
                m.cap = False
            elif newdoc is not None and not has_path(newdoc, st.cap_path):
                m.cap = False
        else:
            m.cap = False
        return m

    for segs in numeric:
        for label, v in VALUES:
            d = _copy(doc)
            parent = get_at(d, segs[:-1])
            parent[segs[-1]] = _copy(v)
            m = mk("value", f"set {fmt_path(segs)} = {label}", segs, d)
            m.accept = {fmt_path(segs), last_key(segs) or ""}
            out["value"].append(m)
    for segs in keys:
        d = _copy(doc)
        removed = get_at(d, segs)
        del get_at(d, segs[:-1])[segs[-1]]
        m = mk("delete", f"delete {fmt_path(segs)}" + (" (table)" if isinstance(removed, dict) or is_aot(removed) else ""), segs, d)
        m.accept = {fmt_path(segs), last_key(segs) or ""}
        if isinstance(removed, (dict, list)):
            m.accept |= subtree_keys(removed)
        out["delete"].append(m)
    for segs in tables:
        d = _copy(doc)
        get_at(d, segs)[UNKNOWN_KEY] = 1
        where = fmt_path(segs) or "(root)"
        m = mk("unknown", f"add {UNKNOWN_KEY} = 1 in {where}", segs + [UNKNOWN_KEY], d)
        m.accept = {UNKNOWN_KEY}
        out["unknown"].append(m)
    n = len(st.text)
    line_starts = [i + 1 for i, b in enumerate(st.text) if b == 0x0A and 0 < i + 1 < n]
    offsets = set(rng.sample(range(1, n), min(N_TRUNC_RANDOM, n - 1)))
    offsets |= set(rng.sample(line_starts, min(N_TRUNC_LINES, len(line_starts))))
    for off in sorted(offsets):
        content = st.text[:off]
        m = Mutation(0, st, "truncate", f"truncate at byte {off} of {n}", None, content)
        try:
            td = tomllib.loads(content.decode())
        except (UnicodeDecodeError, tomllib.TOMLDecodeError):
            m.syntax_ok = True
            m.cap = st.cap_path is not None
        else:
            m.accept = diff_keys(doc, td)
            m.cap = st.cap_path is not None and has_path(td, st.cap_path)
        out["truncate"].append(m)
    for lst in out.values():
        rng.shuffle(lst)
    return out


def _copy(v):
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_copy(x) for x in v]
    return v


def sample(studies: list[Study], limit: int) -> list[Mutation]:
    """Round-robin over files, and inside a file over the kinds, until `limit`."""
    rng = random.Random(0)
    pools = []
    for st in studies:
        by_kind = mutations_of(st, rng)
        kinds = [k for k in ("value", "delete", "unknown", "truncate") if by_kind[k]]
        pools.append([by_kind, kinds, 0])
    chosen: list[Mutation] = []
    while len(chosen) < limit and any(p[1] for p in pools):
        for p in pools:
            if len(chosen) >= limit:
                break
            by_kind, kinds, turn = p
            if not kinds:
                continue
            k = kinds[turn % len(kinds)]
            chosen.append(by_kind[k].pop())
            if not by_kind[k]:
                kinds.remove(k)
            p[2] = turn + 1
    for i, m in enumerate(chosen):
        m.idx = i
    return chosen


# --------------------------------------------------------------------------- checks

NONFINITE = re.compile(r"^[+-]?(nan|inf|infinity)$", re.I)
CELL_RE = re.compile(r"<(td|text)\b[^>]*>(.*?)</\1>", re.S | re.I)
TAG_RE = re.compile(r"<[^>]+>")
CELL_NONFINITE = re.compile(r"(?<![A-Za-z0-9_])[+-]?(nan|inf|infinity)(?![A-Za-z0-9_])", re.I)
PROSE_NONFINITE = re.compile(
    r"(?<![A-Za-z0-9_])NaN(?![A-Za-z0-9_])"
    r"|(?:[=:(,]|factor|is|of)\s*[+-]?(?:inf|Infinity|nan)(?![A-Za-z0-9_])"
    r"|(?<![A-Za-z0-9_.-])[+-]?inf(?![A-Za-z0-9_])"
)


def scan_nonfinite(out: Path) -> list[str]:
    """`FILE: where: token` for every NaN or infinity written as a value."""
    hits: list[str] = []
    if not out.is_dir():
        return hits
    for p in sorted(out.rglob("*")):
        if not p.is_file() or not p.name.endswith(OUTPUT_SUFFIXES):
            continue
        rel = p.relative_to(out).as_posix()
        try:
            t = p.read_text(errors="replace")
        except OSError:
            continue
        found = None
        if p.suffix == ".csv":
            for i, row in enumerate(csv.reader(io.StringIO(t))):
                for j, f in enumerate(row):
                    if NONFINITE.match(f.strip()):
                        found = f"row {i + 1} field {j + 1}: {f.strip()}"
                        break
                if found:
                    break
        elif p.suffix == ".json":
            bad = []

            def const(tok):
                bad.append(tok)
                return None

            try:
                v = json.loads(t, parse_constant=const)
            except ValueError as e:
                found = f"not JSON ({e})"
            else:
                if bad:
                    found = f"token {bad[0]}"
                else:
                    s = _nonfinite_leaf(v, "", floats=False)
                    if s:
                        found = s
        elif p.suffix == ".toml":
            try:
                v = tomllib.loads(t)
            except tomllib.TOMLDecodeError as e:
                found = f"not TOML ({e})"
            else:
                found = _nonfinite_leaf(v, "", floats=True)
        else:
            for m in CELL_RE.finditer(t):
                cell = TAG_RE.sub("", m.group(2))
                if CELL_NONFINITE.search(cell):
                    found = f"<{m.group(1)}> {cell.strip()[:80]}"
                    break
            if not found:
                text_only = TAG_RE.sub(" ", t) if p.suffix in (".html", ".svg") else t
                m = PROSE_NONFINITE.search(text_only)
                if m:
                    a = max(0, m.start() - 40)
                    found = "text: ..." + " ".join(text_only[a : m.end() + 20].split()) + "..."
        if found:
            hits.append(f"{rel}: {found}")
    return hits


def _nonfinite_leaf(v, path, floats):
    """The first leaf of a parsed document that is a non-finite number written as a
    string ("NaN", "inf"), or with `floats` also a non-finite float; its path and what."""
    if isinstance(v, dict):
        for k, x in v.items():
            r = _nonfinite_leaf(x, f"{path}.{k}", floats)
            if r:
                return r
    elif isinstance(v, list):
        for i, x in enumerate(v):
            r = _nonfinite_leaf(x, f"{path}[{i}]", floats)
            if r:
                return r
    elif floats and isinstance(v, float) and not math.isfinite(v):
        return f"{path.lstrip('.')}: {toml_float(v)}"
    elif isinstance(v, str) and NONFINITE.match(v.strip()):
        return f"{path.lstrip('.')}: string {v!r}"
    return None


def names_key(m: Mutation, stderr: str) -> bool:
    if m.syntax_ok:
        return re.search(r"\bline\b", stderr, re.I) is not None
    for w in m.accept:
        if not w:
            continue
        if re.search(r"(?<![A-Za-z0-9_])" + re.escape(w) + r"(?![A-Za-z0-9_])", stderr):
            return True
    return False


# --------------------------------------------------------------------------- runs

@dataclass
class Result:
    m: Mutation
    argv: list[str]
    rc: int | None
    wall: float
    cpu: float
    stderr: str
    first: str
    cats: list[str]
    details: list[str]


def first_line(s: str) -> str:
    for line in s.splitlines():
        if line.strip():
            return line.strip()
    return "(no stderr)"


def run_one(binary: str, m: Mutation, tree: Path, outroot: Path, timeout: float, keep: Path | None,
            rest: dict[str, bytes]) -> Result:
    st = m.study
    target = tree / st.rel
    parent = outroot / f"m{m.idx:05d}"
    if parent.exists():
        shutil.rmtree(parent)
    parent.mkdir(parents=True)
    outroot.mkdir(parents=True, exist_ok=True)
    out = parent / "out"
    argv = [binary] + COMMANDS[st.command](st.rel, str(out))
    if m.cap and st.cap_path is not None:
        argv += ["--set", f"{'.'.join(st.cap_path)}={CAP_DURATION}"]
    errf = outroot / f"m{m.idx:05d}.stderr"
    target.write_bytes(m.content)
    t0 = time.monotonic()
    rc: int | None = None
    cpu = 0.0
    try:
        with open(errf, "wb") as fh:
            proc = subprocess.Popen(argv, cwd=tree, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                    stderr=fh, start_new_session=True,
                                    env={**os.environ, "RUST_BACKTRACE": "0"})
        killed = False
        while True:
            pid, status, ru = os.wait4(proc.pid, 0 if killed else os.WNOHANG)
            if pid:
                proc.returncode = os.waitstatus_to_exitcode(status)
                cpu = ru.ru_utime + ru.ru_stime
                break
            if time.monotonic() - t0 > timeout:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                killed = True
                continue
            time.sleep(0.01)
        rc = None if killed else proc.returncode
    finally:
        wall = time.monotonic() - t0
        target.write_bytes(rest.get(st.rel, st.text))
    err_b = errf.read_bytes()
    errf.unlink()
    stderr = err_b.decode(errors="replace")
    clean = stderr.replace(str(out), "<OUT>").replace(st.rel, "<FILE>").replace(str(tree), "<TREE>")
    cats, details = [], []
    if rc is None:
        cats.append("hang")
        details.append(f"killed after {timeout:g} s")
    elif rc in (101, 134) or rc < 0 or any(s in stderr for s in PANIC_MARKERS):
        cats.append("panic")
        line = next((ln for ln in stderr.splitlines() if any(s in ln for s in PANIC_MARKERS)), "")
        details.append(f"exit {rc}" + (f": {line.strip()}" if line else ""))
    if rc == 0:
        hits = scan_nonfinite(out)
        if hits:
            cats.append("nan-inf")
            details += hits[:5]
        if m.kind == "unknown":
            cats.append("unknown-accepted")
    if rc is not None:
        left = sorted(e.name for e in parent.iterdir() if e.name != "out")
        if left:
            cats.append("partial")
            details.append("left beside the output: " + ", ".join(left))
        if rc != 0 and out.exists():
            cats.append("partial")
            details.append(f"output directory left after exit {rc}: " +
                           ", ".join(sorted(p.name for p in out.iterdir())[:8]))
    if rc == 1 and not names_key(m, clean):
        cats.append("no-key")
    if rc not in (None, 0, 1) and "panic" not in cats:
        cats.append("other-exit")
    if keep is not None:
        dest = keep / f"{m.idx:05d}"
        dest.mkdir(parents=True, exist_ok=True)
        (dest / Path(st.rel).name).write_bytes(m.content)
        (dest / "stderr.txt").write_text(stderr)
        (dest / "command.txt").write_text(shlex.join(argv) + f"\n# {m.desc}\n")
        if out.exists():
            shutil.move(str(out), str(dest / "out"))
    shutil.rmtree(parent, ignore_errors=True)
    return Result(m, argv, rc, wall, cpu, stderr, first_line(stderr), cats, details)


FAILING = ("panic", "hang", "nan-inf", "partial")


def repro(r: Result, tree: Path) -> str:
    cmd = [Path(r.argv[0]).name] + [("OUT" if a.endswith("/out") else a) for a in r.argv[1:]]
    return f"{r.m.study.rel}: {r.m.desc}  ->  {shlex.join(cmd)}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ridelab", default=str(ROOT / "target" / "debug" / "ridelab"))
    ap.add_argument("--limit", type=int, default=2000)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default=None)
    ap.add_argument("--keep", default=None)
    ap.add_argument("--strict-messages", action="store_true")
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--records", default=None, help="write one JSON line per mutation here")
    ap.add_argument("--baseline", action="store_true",
                    help="first run every file unmutated and skip the files whose run fails")
    a = ap.parse_args()
    t_start = time.monotonic()
    binary = str(Path(a.ridelab).resolve())
    if not os.access(binary, os.X_OK):
        print(f"mutation_sweep: {binary} is not an executable (build it with cargo test --workspace)", file=sys.stderr)
        return 2

    studies, skipped = plan(ROOT, a.only)
    if not studies:
        print("mutation_sweep: no study to mutate", file=sys.stderr)
        return 2
    # The serializer must give back every shipped file unchanged.
    for st in studies:
        back = tomllib.loads(dumps(st.doc))
        if not same(back, st.doc):
            print(f"mutation_sweep: TOML round trip changes {st.rel}", file=sys.stderr)
            return 2
    rest: dict[str, bytes] = {}
    for p in sorted((ROOT / "studies").rglob("*.toml")):
        rel = p.relative_to(ROOT).as_posix()
        try:
            d = tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            continue
        if {"vehicle", "road", "simulation"} <= set(d):
            c = capped_text(p.read_bytes())
            if c is not None:
                rest[rel] = c

    work = Path(tempfile.mkdtemp(prefix="ridelab-mutation-sweep."))
    keep = Path(a.keep).resolve() if a.keep else None
    trees: queue.Queue[tuple[Path, Path]] = queue.Queue()
    try:
        for j in range(max(1, a.jobs)):
            tree = work / f"tree{j}"
            shutil.copytree(ROOT / "studies", tree / "studies", symlinks=True)
            for rel, c in rest.items():
                (tree / rel).write_bytes(c)
            trees.put((tree, work / f"out{j}"))

        def task(m: Mutation) -> Result:
            tree, outroot = trees.get()
            try:
                return run_one(binary, m, tree, outroot, a.timeout, keep, rest)
            finally:
                trees.put((tree, outroot))

        # Baseline (--baseline): every study unmutated; a file whose own run fails is
        # not mutated.
        ok_studies = list(studies)
        if a.baseline:
            base = [Mutation(90000 + i, st, "baseline", "unmutated", None, st.text,
                             cap=st.cap_path is not None) for i, st in enumerate(studies)]
            with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
                base_res = list(ex.map(task, base))
            ok_studies = []
            for r in base_res:
                if r.rc == 0 and not r.cats:
                    ok_studies.append(r.m.study)
                else:
                    skipped.append((r.m.study.rel, f"unmutated run fails (exit {r.rc}, {r.first}; {', '.join(r.cats)})"))
        t_base = time.monotonic() - t_start

        muts = sample(ok_studies, a.limit)
        print(f"mutation_sweep: {len(muts)} mutations of {len(ok_studies)} files with {binary}, "
              f"{a.jobs} jobs (baseline {t_base:.0f} s)", flush=True)
        results: list[Result] = []
        done = 0
        lock = threading.Lock()
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
            futs = [ex.submit(task, m) for m in muts]
            for f in concurrent.futures.as_completed(futs):
                r = f.result()
                with lock:
                    results.append(r)
                    done += 1
                    if done % 200 == 0:
                        print(f"  {done}/{len(muts)} ({time.monotonic() - t_start:.0f} s)", flush=True)
        results.sort(key=lambda r: r.m.idx)
    finally:
        shutil.rmtree(work, ignore_errors=True)

    if a.records:
        with open(a.records, "w") as fh:
            for r in results:
                fh.write(json.dumps({
                    "idx": r.m.idx, "file": r.m.study.rel, "command": r.m.study.command,
                    "kind": r.m.kind, "mutation": r.m.desc,
                    "path": fmt_path(r.m.segs) if r.m.segs else None,
                    "argv": r.argv[1:], "exit": r.rc, "wall_s": round(r.wall, 3), "cpu_s": round(r.cpu, 3),
                    "stderr_first": r.first, "stderr": r.stderr[-4000:],
                    "categories": r.cats, "details": r.details,
                }) + "\n")

    # ------------------------------------------------------------------ report
    total = time.monotonic() - t_start
    for rel, why in skipped:
        print(f"skipped  {rel}: {why}")
    cats = ("panic", "hang", "nan-inf", "partial", "no-key", "unknown-accepted", "other-exit")
    cmds = sorted({r.m.study.command for r in results})
    rows = [("command", "runs", "exit 0", "exit 1", "wall s", "cpu s") + cats]
    for c in cmds + ["TOTAL"]:
        rs = [r for r in results if c == "TOTAL" or r.m.study.command == c]
        rows.append((c, str(len(rs)), str(sum(r.rc == 0 for r in rs)), str(sum(r.rc == 1 for r in rs)),
                     f"{sum(r.wall for r in rs):.0f}", f"{sum(r.cpu for r in rs):.0f}")
                    + tuple(str(sum(k in r.cats for r in rs)) for k in cats))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    print()
    for row in rows:
        print("  ".join(x.rjust(w) if i else x.ljust(w) for i, (x, w) in enumerate(zip(row, widths))))
    by_kind = {}
    for r in results:
        k = by_kind.setdefault(r.m.kind, [0, 0, 0])
        k[0] += 1
        k[1] += r.rc == 0
        k[2] += r.rc == 1
    print("\nby mutation kind: " + "; ".join(f"{k} {v[0]} ({v[1]} exit 0, {v[2]} exit 1)" for k, v in sorted(by_kind.items())))
    slowest = max(results, key=lambda r: r.wall, default=None)
    if slowest:
        print(f"slowest run: {slowest.wall:.1f} s, {repro(slowest, Path())}")

    def listing(cat: str, title: str, show_stderr: bool = False) -> None:
        rs = [r for r in results if cat in r.cats]
        if not rs:
            return
        print(f"\n== {title}: {len(rs)}")
        for r in rs:
            print(f"  [{r.m.idx}] {repro(r, Path())}")
            print(f"      exit {r.rc}, {r.wall:.1f} s; stderr: {r.first[:300]}")
            for d in r.details:
                print(f"      {d[:300]}")
            if show_stderr and r.stderr.count("\n") > 1:
                for ln in r.stderr.strip().splitlines()[1:4]:
                    print(f"      | {ln[:300]}")

    listing("panic", "PANICS", show_stderr=True)
    listing("hang", "HANGS")
    listing("nan-inf", "NaN OR INF WRITTEN")
    listing("partial", "PARTIAL DIRECTORIES")
    listing("no-key", "messages without the key" + ("" if a.strict_messages else " (not a failure without --strict-messages)"))
    listing("unknown-accepted", "unknown keys accepted (exit 0; not a failure)")
    listing("other-exit", "other exit statuses (not a failure)")
    bad = {c: sum(c in r.cats for r in results) for c in FAILING + ("no-key",)}
    failing = sum(bad[c] for c in FAILING) + (bad["no-key"] if a.strict_messages else 0)
    print(f"\n{len(results)} mutations in {total:.0f} s wall ({a.jobs} jobs; the runs took "
          f"{sum(r.cpu for r in results):.0f} s of CPU): "
          + ", ".join(f"{v} {k}" for k, v in bad.items()))
    print("RESULT: " + ("FAIL" if failing else "pass"))
    return 1 if failing else 0


if __name__ == "__main__":
    sys.exit(main())
