"""Mutation testing of nsmo's core maths with cosmic-ray: how many wrong versions of the code the tests catch.

cosmic-ray rewrites one operator, number or condition in a copy of the source file at a time (a *mutant*), runs
that module's tests on it, and restores the file. A mutant is *killed* when a test fails (or times out), and
*survives* when every test passes: either the tests miss a real bug there, or the change is *equivalent* (the
program computes the same thing, e.g. ``x >= 0`` for ``x > 0`` where x is never 0). Because rewriting a file
changes the compiled numba kernels too, every mutant runs with a fresh numba cache: a copy of the cache of the
unchanged code without the mutated module's kernels (and the control kernels' when it is the observer's or the
flag's, which the fused period inlines; all kernels when the mutant is in ``nsmo/_numba.py``, whose helpers are
inlined into the others).

Usage::

    pip install cosmic-ray
    python tools/mutation.py                      # a seeded sample of 30 mutants per module (~1 h on 2 cores)
    python tools/mutation.py --sample 0           # every mutant (~8000; a day)
    python tools/mutation.py --modules nsmo/control/_kernels.py --sample 60 --jobs 2

It works in copies of the tracked files under ``--workdir`` (default a temporary folder; the checkout is never
modified), prints one line per module, and writes the scores per module and every survivor (with its diff) to
``docs/mutation.json`` (``--out``). ``--retest DIR`` re-tests the survivors of an earlier run kept with
``--workdir DIR`` against the current code and tests (each mutated module must be unchanged, so that every
mutant is still the same edit; its killed mutants stay killed as long as tests are only added). ``docs/testing.md`` reports the scores and the survivors judged equivalent.
Equivalent survivors are listed in ``tools/mutation_equivalent.json`` (module, the line, the mutated line, why it
computes the same); the score leaves them out, and ``docs/testing.md`` lists them.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COSMIC_RAY = str(Path(sys.executable).parent / "cosmic-ray")

#: Module -> the tests that check it (a module's own folder first: a killed mutant stops at its first failure).
MODULES = {
    "nsmo/estimation/observer.py": ["tests/estimation/test_observer.py", "tests/control/test_cycle.py"],
    "nsmo/estimation/_kernels.py": ["tests/estimation", "tests/control/test_cycle.py"],
    "nsmo/estimation/momentum.py": ["tests/estimation/test_momentum.py", "tests/report/test_bench.py"],
    "nsmo/control/controller.py": ["tests/control/test_controller.py", "tests/control/test_cycle.py"],
    "nsmo/detect/params.py": ["tests/control/test_protection.py", "tests/detect", "tests/sim/test_scenario.py"],
    "nsmo/detect/flag.py": ["tests/control/test_protection.py", "tests/detect", "tests/control/test_cycle.py"],
    "nsmo/detect/_kernels.py": ["tests/detect", "tests/control/test_protection.py", "tests/control/test_cycle.py"],
    "nsmo/control/reaction.py": ["tests/control/test_protection.py", "tests/control/test_cycle.py"],
    "nsmo/control/_kernels.py": ["tests/control"],
    "nsmo/control/cycle.py": ["tests/control/test_cycle.py", "tests/control"],
    "nsmo/design/descriptor.py": ["tests/design", "tests/estimation/test_observer.py"],
    "nsmo/design/gains.py": ["tests/design", "tests/estimation/test_observer.py", "tests/control/test_controller.py"],
    "nsmo/design/placement.py": ["tests/design", "tests/estimation/test_observer.py"],
    "nsmo/design/recommended.py": ["tests/design", "tests/estimation/test_observer.py", "tests/control/test_controller.py"],
    "nsmo/design/lmi.py": ["tests/design"],
    "nsmo/design/lipschitz.py": ["tests/design"],
    "nsmo/switching.py": ["tests/design/test_gains.py", "tests/estimation/test_observer.py",
                          "tests/control/test_controller.py"],
    "nsmo/_numba.py": ["tests/test_shared.py", "tests/estimation/test_observer.py", "tests/control/test_cycle.py"],
}

#: Modules whose kernels nsmo/control/_kernels.py calls (inlined into its compiled code): a mutant there makes the
#: control kernels' cached code stale too.
INLINED_INTO_CONTROL = ("nsmo/estimation/_kernels.py", "nsmo/detect/_kernels.py")

_ARITH = ("Add", "Sub", "Mul", "Div", "Pow")
_COMPARE = ("Eq", "NotEq", "Lt", "LtE", "Gt", "GtE")


def kept_operator(name: str) -> bool:
    """The operators that make a plausible bug in numerical code: arithmetic among + − × ÷ **, comparisons among
    themselves, unary minus and not, and/or, True/False, break/continue, numbers, loops that never run.
    Left out: bit and floor-division operators on floats, ``is`` comparisons, removing decorators (``@njit``
    off computes the same), exception and variable replacers (mostly equivalent or syntax noise)."""
    op = name.split("/")[-1]
    parts = op.split("_")
    if op.startswith("ReplaceBinaryOperator_"):
        return parts[1] in _ARITH and parts[2] in _ARITH
    if op.startswith("ReplaceComparisonOperator_"):
        return parts[1] in _COMPARE and parts[2] in _COMPARE
    if op.startswith("ReplaceUnaryOperator_"):
        return "Invert" not in op
    return op in {"AddNot", "ReplaceTrueWithFalse", "ReplaceFalseWithTrue", "ReplaceAndWithOr", "ReplaceOrWithAnd",
                  "ReplaceBreakWithContinue", "ReplaceContinueWithBreak", "NumberReplacer", "ZeroIterationForLoop"}


# ---------------------------------------------------------------------------- the per-mutant test command


def run_tests(module: str, tests: list[str], pristine: Path, cwd: Path | None = None) -> int:
    """Run ``tests`` against the mutated tree (``cwd``, default the current folder) with a fresh numba cache;
    the exit status."""
    cwd = str(cwd or os.getcwd())
    cache = Path(tempfile.mkdtemp(prefix="nsmo-numba-"))
    try:
        if module != "nsmo/_numba.py":
            drop = {(Path(module).parent.name, Path(module).stem + ".")}
            if module in INLINED_INTO_CONTROL:             # the fused period's kernels inline these modules' kernels
                drop.add(("control", "_kernels."))
            for sub in pristine.iterdir():
                keep_dir = cache / sub.name
                keep_dir.mkdir()
                for f in sub.iterdir():
                    if not any(sub.name.startswith(d + "_") and f.name.startswith(stem) for d, stem in drop):
                        shutil.copy2(f, keep_dir / f.name)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=cwd)
        return subprocess.call([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests],
                               cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    finally:
        shutil.rmtree(cache, ignore_errors=True)


# ---------------------------------------------------------------------------- driver


def tracked() -> list[str]:
    return subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()


def copy_tree(dst: Path) -> None:
    for f in tracked():
        if (ROOT / f).is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, dst / f)


def write_config(work: Path, module: str, pristine: Path, timeout: float) -> tuple[Path, Path]:
    """The cosmic-ray config of a module's session (its test command runs MODULES[module]) and the session file."""
    tag = module.replace("/", "-").removesuffix(".py")
    cfg, db = work / f".cr-{tag}.toml", work / f".cr-{tag}.sqlite"
    tests = " ".join(MODULES[module])
    cfg.write_text(f"""[cosmic-ray]
module-path = "{module}"
timeout = {timeout}
excluded-modules = []
test-command = "{sys.executable} {ROOT / 'tools' / 'mutation.py'} --run-tests {module} --pristine {pristine} {tests}"

[cosmic-ray.distributor]
name = "local"
""")
    return cfg, db


def prepare_session(work: Path, module: str, sample: int, seed: int, pristine: Path, timeout: float) -> Path:
    """A cosmic-ray session for one module, with the kept operators and (if sample > 0) a seeded sample of them."""
    cfg, db = write_config(work, module, pristine, timeout)
    db.unlink(missing_ok=True)
    subprocess.run([COSMIC_RAY, "init", str(cfg), str(db)], cwd=work, check=True, capture_output=True)
    con = sqlite3.connect(db)
    rows = con.execute("select job_id, operator_name from mutation_specs").fetchall()
    keep = [j for j, op in rows if kept_operator(op)]
    if sample > 0 and len(keep) > sample:
        keep = random.Random(f"{seed}:{module}").sample(sorted(keep), sample)
    drop = [j for j, _ in rows if j not in set(keep)]
    con.executemany("delete from mutation_specs where job_id = ?", [(j,) for j in drop])
    con.executemany("delete from work_items where job_id = ?", [(j,) for j in drop])
    con.commit()
    con.close()
    return cfg, db, len(rows)


def results(work: Path, db: Path, module: str) -> list[dict]:
    """Each mutant of a session: operator, line, outcome ``killed`` (a test failed or timed out), ``survived``
    or ``incompetent`` (the mutant could not run: counted as killed, as cosmic-ray does), and its diff."""
    con = sqlite3.connect(db)
    out = []
    lines = (work / module).read_text().splitlines()
    for job, op, row, wo, to, diff in con.execute(
            "select s.job_id, s.operator_name, s.start_pos_row, r.worker_outcome, r.test_outcome, r.diff "
            "from mutation_specs s left join work_results r on s.job_id = r.job_id"):
        outcome = "untested" if to is None else "killed" if str(wo).lower() == "timeout" else str(to).lower()
        plus = [x[1:].strip() for x in (diff or "").splitlines() if x.startswith("+") and not x.startswith("+++")]
        out.append(dict(module=module, operator=op.split("/")[-1], line=row, text=lines[row - 1].strip(),
                        mutant=plus[0] if plus else None, outcome=outcome, diff=diff))
    con.close()
    return out


def run_module(work: Path, module: str, args, pristine: Path) -> tuple[list[dict], int]:
    t0 = time.time()
    if args.retest and args.report_only:                                  # the sessions as they are
        db = work / f".cr-{module.replace('/', '-').removesuffix('.py')}.sqlite"
        if not db.exists():
            return [], 0
        total = json.loads((work / ".cr-totals.json").read_text())[module]
    elif args.retest:
        cfg, db = write_config(work, module, pristine, args.timeout)     # today's test list for the module
        if not db.exists():
            return [], 0
        if (work / module).read_bytes() != (ROOT / module).read_bytes():
            raise SystemExit(f"tools/mutation.py: {module} changed since the run in {work}: run it again, not --retest")
        copy_tree(work)                                        # the current code and tests, the module unchanged
        con = sqlite3.connect(db)
        total = json.loads((work / ".cr-totals.json").read_text())[module]
        con.execute("delete from work_results where lower(test_outcome) = 'survived'")
        con.commit()
        con.close()
    else:
        cfg, db, total = prepare_session(work, module, args.sample, args.seed, pristine, args.timeout)
        totals = work / ".cr-totals.json"
        known = json.loads(totals.read_text()) if totals.exists() else {}
        totals.write_text(json.dumps({**known, module: total}))
    if not args.report_only:
        if run_tests(module, MODULES[module], pristine, cwd=work) != 0:   # the baseline: unmutated code passes
            raise SystemExit(f"tools/mutation.py: the tests of {module} fail on the unmutated code ({work})")
        subprocess.run([COSMIC_RAY, "exec", str(cfg), str(db)], cwd=work, check=True, capture_output=True)
    res = results(work, db, module)
    killed = sum(r["outcome"] in ("killed", "incompetent") for r in res)
    print(f"{module}: {killed}/{len(res)} killed ({time.time() - t0:.0f} s; {total} mutants in all)", flush=True)
    for r in res:
        if r["outcome"] == "survived":
            print(f"    survived: line {r['line']} {r['operator']}: {r['text']}", flush=True)
    return res, total


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson interval of a proportion k/n (the score of a sample)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / d
    return max(0.0, c - h), min(1.0, c + h)


def markdown(report: dict) -> str:
    """The score table of docs/testing.md, from a report (``docs/mutation.json``)."""
    rows = ["| module | mutants (all operators) | sampled | killed | equivalent | score | 95 % interval |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for module, m in report["modules"].items():
        score = "—" if m["score"] is None else f"{100 * m['score']:.0f} %"
        rows.append(f"| `{module}` | {m['mutants']} | {m['tested']} | {m['killed']} | {m['equivalent']} | {score} | "
                    f"{100 * m['ci95'][0]:.0f}–{100 * m['ci95'][1]:.0f} % |")
    t = report["total"]
    rows.append(f"| **all** | | {sum(m['tested'] for m in report['modules'].values())} | {t['killed']} | "
                f"{sum(m['equivalent'] for m in report['modules'].values())} | **{100 * t['score']:.1f} %** | "
                f"{100 * t['ci95'][0]:.0f}–{100 * t['ci95'][1]:.0f} % |")
    return "\n".join(rows)


def equivalent_list() -> str:
    """The Markdown list of the survivors judged equivalent (tools/mutation_equivalent.json)."""
    items = json.loads((ROOT / "tools" / "mutation_equivalent.json").read_text())
    return "\n".join(f"* `{e['module']}`: `{e['text']}` → `{e['mutant']}` — {e['why']}" for e in items)


def write_docs(report: dict, path: Path = ROOT / "docs" / "testing.md") -> str:
    """docs/testing.md with its score table and equivalent list replaced by the report's (returns the text)."""
    text = path.read_text()
    for start, end, body in (("<!-- mutation table", "<!-- end of mutation table -->", markdown(report)),
                             ("<!-- equivalent mutants", "<!-- end of equivalent mutants -->", equivalent_list())):
        a = text.index(start)
        a = text.index("\n", a) + 1
        b = text.index(end)
        text = text[:a] + body + "\n" + text[b:]
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sample", type=int, default=30, help="mutants per module, seeded (0: all)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--modules", nargs="+", default=list(MODULES), choices=list(MODULES), metavar="MODULE")
    ap.add_argument("--jobs", type=int, default=1, help="modules run in parallel, each in its own copy")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant before it counts as killed")
    ap.add_argument("--out", default=str(ROOT / "docs" / "mutation.json"))
    ap.add_argument("--workdir", help="keep the copies and sessions here (for --retest)")
    ap.add_argument("--retest", metavar="DIR", help="re-test the survivors kept in DIR with the current tests")
    ap.add_argument("--report-only", action="store_true", help="with --retest: report the sessions as they are")
    ap.add_argument("--update", metavar="JSON", help="merge this run's modules into an earlier report (e.g. one module "
                                                      "run again after a change) and write the result to --out")
    ap.add_argument("--markdown", metavar="JSON", help="print the score table of a report and exit")
    ap.add_argument("--write-docs", metavar="JSON", help="put a report's table and the equivalent list into docs/testing.md")
    ap.add_argument("--run-tests", help=argparse.SUPPRESS)
    ap.add_argument("--pristine", help=argparse.SUPPRESS)
    ap.add_argument("tests", nargs="*", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.run_tests:
        return run_tests(args.run_tests, args.tests, Path(args.pristine))
    if args.markdown:
        print(markdown(json.loads(Path(args.markdown).read_text())))
        return 0
    if args.write_docs:
        (ROOT / "docs" / "testing.md").write_text(write_docs(json.loads(Path(args.write_docs).read_text())))
        return 0
    if not Path(COSMIC_RAY).exists():
        print("tools/mutation.py: cosmic-ray is not installed (pip install cosmic-ray)", file=sys.stderr)
        return 2
    base = Path(args.retest or args.workdir or tempfile.mkdtemp(prefix="nsmo-mutation-"))
    copies = []
    if args.retest:
        copies = sorted((w, base / w.name.replace("tree", "numba")) for w in base.glob("tree*"))
        args.jobs = len(copies)
    for i in range(0 if args.retest else max(1, args.jobs)):
        work, pristine = base / f"tree{i}", base / f"numba{i}"
        work.mkdir(parents=True)
        pristine.mkdir()
        copy_tree(work)
        # The unchanged code's kernels, compiled once per copy (their paths are part of numba's cache keys).
        env = dict(os.environ, NUMBA_CACHE_DIR=str(pristine), PYTHONPATH=str(work))
        subprocess.run([sys.executable, "-c", "from nsmo.estimation import _kernels as e; from nsmo.control import "
                        "_kernels as c; from nsmo.detect import _kernels as d; import nsmo.sim._kernels; e.warm_up(); "
                        "c.warm_up(); d.warm_up()"], cwd=work, env=env, check=True)
        copies.append((work, pristine))
    if args.retest:
        args.modules = [m for m in args.modules if any((w / f".cr-{m.replace('/', '-').removesuffix('.py')}.sqlite").exists()
                                                 for w, _ in copies)]
    print(f"mutation run in {base}: {len(args.modules)} modules, sample {args.sample or 'all'}, seed {args.seed}",
          flush=True)
    if args.retest:   # each module where its session is
        chunks = [[m for m in args.modules if (w / f".cr-{m.replace('/', '-').removesuffix('.py')}.sqlite").exists()]
                  for w, _ in copies]
    else:
        chunks = [args.modules[i::len(copies)] for i in range(len(copies))]

    def worker(i):
        return [(m, *run_module(copies[i][0], m, args, copies[i][1])) for m in chunks[i]]

    with ThreadPoolExecutor(len(copies)) as ex:
        done = [x for part in ex.map(worker, range(len(copies))) for x in part]
    equivalent = json.loads((ROOT / "tools" / "mutation_equivalent.json").read_text())
    report = {"command": "python tools/mutation.py " + " ".join(argv if argv is not None else sys.argv[1:]),
              "sample": args.sample, "seed": args.seed, "modules": {}}
    for module, res, total in sorted(done, key=lambda x: list(MODULES).index(x[0])):
        surv = [r for r in res if r["outcome"] == "survived"]
        eq = [r for r in surv if any(e["module"] == module and e["text"] == r["text"] and e["mutant"] == r["mutant"]
                                     for e in equivalent)]
        n = len(res) - len(eq)
        killed = sum(r["outcome"] in ("killed", "incompetent") for r in res)
        lo, hi = wilson(killed, n)
        report["modules"][module] = dict(mutants=total, tested=len(res), killed=killed, equivalent=len(eq),
                                         score=round(killed / n, 3) if n else None, ci95=[round(lo, 3), round(hi, 3)],
                                         survived=[r for r in surv if r not in eq])
    if args.update:                                  # an earlier report, with this run's modules replaced
        old = json.loads(Path(args.update).read_text())
        merged = {**old["modules"], **report["modules"]}
        report["modules"] = {m: merged[m] for m in MODULES if m in merged}
        report["command"] = old["command"] + " ; " + report["command"]
    k = sum(m["killed"] for m in report["modules"].values())
    n = sum(m["tested"] - m["equivalent"] for m in report["modules"].values())
    report["total"] = dict(killed=k, non_equivalent=n, score=round(k / n, 3) if n else None,
                           ci95=[round(x, 3) for x in wilson(k, n)])
    Path(args.out).write_text(json.dumps(report, indent=1) + "\n")
    print(f"total: {k}/{n} non-equivalent mutants killed ({report['total']['score']}); wrote {args.out}")
    if not (args.workdir or args.retest):
        shutil.rmtree(base, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
