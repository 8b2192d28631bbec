"""Mutation score of the modules that carry the paper's claims (mutmut 3.x), per module.

Each module runs in its own mutmut project under ``.mutmut/<module>/`` (git-ignored): the
package, ``tests/`` and ``pipeline/`` linked in, and a ``pyproject.toml`` whose
``[tool.mutmut]`` is the repository's with ``only_mutate`` set to that module and the test
selection set to that module's tests (``[tool.mutmut.score.tests]``). mutmut then runs, per
mutant, only those of the tests that call the mutated function, in one worker process.

A module with more mutants than ``[tool.mutmut.score] sample`` has a fixed seeded sample of
them run (``--all``: every one); the table marks it. Results stay in ``.mutmut/`` between
runs: a second run goes on where the first stopped (``--fresh`` starts over, e.g. after
the sources changed). ``--report`` prints the table from what is there, running nothing.
A module whose every function is decorated (mutmut mutates none) is scored with cosmic-ray
instead (``[tool.mutmut.score] cosmic_ray``), in a snapshot of the tree under ``.mutmut/``.

    python benchmarks/mutation_score.py                      # every module, then the table
    python benchmarks/mutation_score.py --module stats       # one (a suffix of its path)
    python benchmarks/mutation_score.py --report --survivors # the table and each survivor
    python benchmarks/mutation_score.py --retest-with tests/test_new.py  # survivors again

Not part of the test suite: a full run takes about an hour on two cores (docs/testing.md).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORK = ROOT / ".mutmut"
#: Linked into each module's mutmut project (mutmut copies them into its ``mutants/``).
LINKED = ("sparsepilot", "tests", "pipeline")

#: mutmut's exit code -> status (mutmut.stats.status_by_exit_code, folded into the columns).
STATUS = {
    1: "killed",
    3: "killed",
    0: "survived",
    5: "no tests",
    33: "no tests",
    34: "skipped",
    36: "timeout",
    24: "timeout",
    -24: "timeout",
    152: "timeout",
    255: "timeout",
    -11: "segfault",
    -9: "segfault",
    37: "type check",
}


def settings() -> tuple[dict, dict]:
    """The repository's ``[tool.mutmut]`` (what mutmut reads) and its ``score`` table."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    mutmut = dict(data["tool"]["mutmut"])
    score = mutmut.pop("score")
    return mutmut, score


def key_of(module: str) -> str:
    """``sparsepilot/env/reward.py`` -> ``env.reward`` (the project's folder name)."""
    return module.removeprefix("sparsepilot/").removesuffix(".py").replace("/", ".")


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def _toml_table(name: str, table: dict) -> str:
    lines = [f"[{name}]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in table.items() if not isinstance(v, dict)]
    return "\n".join(lines) + "\n"


def stage(module: str, tests: list[str], base: dict, fresh: bool, suffix: str = "") -> Path:
    """The module's mutmut project: links, and a pyproject.toml of its own."""
    folder = WORK / (key_of(module) + suffix)
    if fresh and folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name in LINKED:
        link = folder / name
        if not link.exists():
            link.symlink_to(ROOT / name, target_is_directory=True)
    root = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    config = {**base, "only_mutate": [module], "pytest_add_cli_args_test_selection": tests}
    text = (
        _toml_table("tool.pytest.ini_options", root["tool"]["pytest"]["ini_options"])
        + "\n"
        + _toml_table("tool.mutmut", config)
    )
    (folder / "pyproject.toml").write_text(text, encoding="utf-8")
    return folder


def mutant_names(folder: Path, module: str) -> list[str]:
    """Every mutant mutmut generates for ``module``, in its order (generated here, in
    ``folder``'s configuration, without running anything)."""
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from mutmut.mutation.file_mutation import mutate_file_contents\n"
        "from mutmut.utils.format_utils import get_mutant_name\n"
        "p = Path(sys.argv[1])\n"
        "m = mutate_file_contents(str(p), p.read_text(encoding='utf-8'))\n"
        "print('\\n'.join(get_mutant_name(p, n) for n in m.mutant_names))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, module], cwd=folder, check=True, capture_output=True, text=True
    ).stdout
    return [line for line in out.splitlines() if line.strip()]


def current_lines(folder: Path, module: str) -> dict[str, int]:
    """Mutant -> its first line in the module as it is now (a run's own record of lines
    goes stale when the file is only reformatted; the mutants of one AST keep their names)."""
    code = (
        "import json, sys\n"
        "from pathlib import Path\n"
        "from mutmut.mutation.file_mutation import mutate_file_contents\n"
        "from mutmut.utils.format_utils import get_mutant_name\n"
        "p = Path(sys.argv[1])\n"
        "m = mutate_file_contents(str(p), p.read_text(encoding='utf-8'))\n"
        "print(json.dumps({get_mutant_name(p, n): s.start_line\n"
        "                  for n, s in m.source_span_by_mutant_name.items()}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, module], cwd=folder, check=True, capture_output=True, text=True
    ).stdout
    return json.loads(out)


def meta(folder: Path, module: str) -> dict:
    path = folder / "mutants" / (module + ".meta")
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError:
        return {}


def sample_size(score: dict, module: str) -> int:
    """``[tool.mutmut.score] sample``, or the module's own in ``sample_by_module``."""
    return int(score.get("sample_by_module", {}).get(module, score["sample"]))


def chosen(names: list[str], module: str, sample: int, seed: int, every: bool) -> list[str]:
    """The mutants to run: all, or a fixed sample: the first ``sample`` of the module's
    mutants shuffled with the seed (a larger sample keeps a smaller one's mutants)."""
    if every or len(names) <= sample:
        return list(names)
    order = sorted(names)
    random.Random(f"{seed}:{module}").shuffle(order)
    picked = set(order[:sample])
    return [n for n in names if n in picked]


def mutmut_run(folder: Path, module: str, names: list[str]) -> None:
    """``mutmut run`` in ``folder``, one worker: ``names`` (none: every mutant not yet run)."""
    start = time.monotonic()
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", "1", *names]
    log = folder / "mutmut-run.log"
    with open(log, "a", encoding="utf-8") as out:
        out.write(
            f"\n==== {time.strftime('%Y-%m-%d %H:%M:%S')} {' '.join(command[:6])} "
            f"(+{len(names)} names)\n"
        )
        out.flush()
        env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
        code = subprocess.run(
            command, cwd=folder, stdout=out, stderr=subprocess.STDOUT, env=env
        ).returncode
    print(
        f"{module}: mutmut exited {code} after {time.monotonic() - start:.0f} s "
        f"(log: {log.relative_to(ROOT)})",
        flush=True,
    )


def not_killed(folder: Path, module: str, names: list[str]) -> list[str]:
    codes = meta(folder, module).get("exit_code_by_key", {})
    return [n for n in names if STATUS.get(codes.get(n)) in ("survived", "no tests")]


def retest(module: str, tests: list[str], base: dict, score: dict, args) -> None:
    """The base run's surviving mutants again, with ``--retest-with`` tests added (in a
    project of their own, ``.mutmut/<module>.retest``: the base results stay as run)."""
    names = mutant_names(WORK / key_of(module), module)
    wanted = chosen(names, module, sample_size(score, module), score["seed"], args.all)
    survivors = not_killed(WORK / key_of(module), module, wanted)
    folder = stage(module, tests + args.retest_with, base, args.fresh, suffix=".retest")
    codes = meta(folder, module).get("exit_code_by_key", {})
    todo = [n for n in survivors if codes.get(n) is None]
    print(
        f"{module}: {len(survivors)} survivors, {len(todo)} to retest with "
        f"{' '.join(args.retest_with)}",
        flush=True,
    )
    if todo:
        mutmut_run(folder, module, todo)


def run_module(module: str, tests: list[str], base: dict, score: dict, args) -> None:
    folder = stage(module, tests, base, fresh=False)
    names = mutant_names(folder, module)
    if not names:
        print(
            f"{module}: no mutants (mutmut mutates the bodies of undecorated functions only)",
            flush=True,
        )
        return
    wanted = chosen(names, module, sample_size(score, module), score["seed"], args.all)
    done = {k for k, v in meta(folder, module).get("exit_code_by_key", {}).items() if v is not None}
    todo = [n for n in wanted if n not in done]
    print(
        f"{module}: {len(names)} mutants, {len(wanted)} to score, {len(todo)} left "
        f"(tests: {' '.join(tests)})",
        flush=True,
    )
    if todo:
        # With every mutant wanted, no names: mutmut skips the ones it already has.
        mutmut_run(folder, module, [] if len(wanted) == len(names) else todo)


# --- cosmic-ray, for a module whose every function is decorated -----------------------------
# mutmut leaves decorated functions alone (interaction.py's two are @lru_cache). cosmic-ray
# mutates the whole module, but in place on disk: it runs in a copy of the package and tests
# under .mutmut/cosmic-ray.<module>/, never in the working tree; one pytest process a mutant.


def cosmic_ray_folder(module: str) -> Path:
    return WORK / f"cosmic-ray.{key_of(module)}"


def snapshot(folder: Path) -> None:
    """A copy of the package, the tests, the parameters and pyproject.toml, taken together
    (a package and parameters from two moments of a tree being edited may not agree)."""
    folder.mkdir(parents=True, exist_ok=True)
    skip = shutil.ignore_patterns("__pycache__", "*.pyc")
    for name in ("sparsepilot", "tests", "pipeline"):
        if (folder / name).is_symlink():
            (folder / name).unlink()
        elif (folder / name).exists():
            shutil.rmtree(folder / name)
        shutil.copytree(ROOT / name, folder / name, ignore=skip)
    shutil.copy2(ROOT / "pyproject.toml", folder / "pyproject.toml")


def clean(folder: Path, command: str, module: str) -> bool:
    """Whether the unmutated tests pass in ``folder`` (else every mutant reads as killed)."""
    run = subprocess.run(shlex.split(command), cwd=folder, capture_output=True, text=True)
    if run.returncode != 0:
        print(
            f"{module}: the unmutated tests fail in {folder.relative_to(ROOT)}; nothing run:\n"
            f"{run.stdout[-2000:]}",
            flush=True,
        )
    return run.returncode == 0


def run_cosmic_ray(module: str, tests: list[str], args) -> None:
    folder = cosmic_ray_folder(module)
    if args.fresh and folder.exists():
        shutil.rmtree(folder)
    session = folder / "session.sqlite"
    if not session.exists():
        snapshot(folder)
    command = " ".join(
        [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    )
    if not session.exists() and not clean(folder, command, module):
        return
    (folder / "cosmic-ray.toml").write_text(
        "[cosmic-ray]\n"
        f"module-path = {json.dumps(module)}\n"
        "timeout = 120.0\n"
        "excluded-modules = []\n"
        f"test-command = {json.dumps(command)}\n"
        "\n[cosmic-ray.distributor]\n"
        'name = "local"\n',
        encoding="utf-8",
    )
    log = folder / "cosmic-ray.log"
    start = time.monotonic()
    with open(log, "a", encoding="utf-8") as out:
        if not session.exists():
            subprocess.run(
                ["cosmic-ray", "init", "cosmic-ray.toml", session.name],
                cwd=folder,
                stdout=out,
                stderr=subprocess.STDOUT,
                check=True,
            )
        n = len(cosmic_ray_results(module))
        print(f"{module}: cosmic-ray, {n} mutants (tests: {' '.join(tests)})", flush=True)
        code = subprocess.run(
            ["cosmic-ray", "exec", "cosmic-ray.toml", session.name],
            cwd=folder,
            stdout=out,
            stderr=subprocess.STDOUT,
        ).returncode
    print(
        f"{module}: cosmic-ray exited {code} after {time.monotonic() - start:.0f} s "
        f"(log: {log.relative_to(ROOT)})",
        flush=True,
    )


def retest_cosmic_ray(module: str, tests: list[str], args) -> None:
    """cosmic-ray's surviving mutants again, one by one, with ``--retest-with`` tests added
    (their outcomes in ``retest.json`` beside the session)."""
    folder = WORK / (cosmic_ray_folder(module).name + ".retest")
    snapshot(folder)
    command = " ".join(
        [
            sys.executable,
            "-m",
            "pytest",
            "-x",
            "-q",
            "-p",
            "no:cacheprovider",
            *tests,
            *args.retest_with,
        ]
    )
    path = cosmic_ray_folder(module) / "retest.json"
    done = json.loads(path.read_text()) if path.exists() else {}
    if not clean(folder, command, module):
        return
    for item, result in cosmic_ray_results(module):
        if not result or result.get("test_outcome") != "survived" or item["job_id"] in done:
            continue
        m = item["mutations"][0]
        out = subprocess.run(
            [
                "cosmic-ray",
                "mutate-and-test",
                m["module_path"],
                m["operator_name"],
                str(m["occurrence"]),
                command,
            ],
            cwd=folder,
            capture_output=True,
            text=True,
        ).stdout
        done[item["job_id"]] = json.loads(out).get("test_outcome")
        path.write_text(json.dumps(done, indent=1))
    print(f"{module}: cosmic-ray survivors retested with {' '.join(args.retest_with)}", flush=True)


def cosmic_ray_results(module: str) -> list[tuple[dict, dict | None]]:
    """(work item, result or None) per mutant of cosmic-ray's session."""
    session = cosmic_ray_folder(module) / "session.sqlite"
    if not session.exists():
        return []
    out = subprocess.run(
        ["cosmic-ray", "dump", session.name],
        cwd=session.parent,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return [tuple(json.loads(line)) for line in out.splitlines() if line.strip()]


def cosmic_ray_row(module: str) -> dict:
    results = cosmic_ray_results(module)
    counts = Counter()
    survivors = []
    for item, result in results:
        if result is None:
            continue
        outcome = result.get("test_outcome") or result.get("worker_outcome")
        if result.get("worker_outcome") == "no-test":
            outcome = "skipped"
        counts[outcome] += 1
        if outcome == "survived":
            m = item["mutations"][0]
            survivors.append(
                f"{m['module_path']}:{m['start_pos'][0]} {m['operator_name']} "
                f"#{m['occurrence']}\n{result.get('diff', '').rstrip()}"
            )
    tested = counts["killed"] + counts["survived"] + counts["incompetent"]
    path = cosmic_ray_folder(module) / "retest.json"
    again = json.loads(path.read_text()) if path.exists() else {}
    still = [
        i
        for i, r in results
        if r and r.get("test_outcome") == "survived" and again.get(i["job_id"]) != "killed"
    ]
    with_retest = (
        f"{100 * (tested - len(still)) / tested:.1f}"
        if tested and again and len(again) >= counts["survived"]
        else "–"
    )
    return {
        "module": module + " (cosmic-ray)",
        "mutants": len(results),
        "run": tested,
        "with retest": with_retest,
        "killed": counts["killed"],
        "survived": counts["survived"],
        "no tests": 0,
        "timeout/suspicious": counts["incompetent"],
        "score": f"{100 * (tested - counts['survived']) / tested:.1f}" if tested else "–",
        "survivors": [],
        "untested": [],
        "cosmic_ray_survivors": survivors,
    }


def rows(modules: dict, score: dict, every: bool) -> list[dict]:
    table = []
    for module in modules:
        if module in score.get("cosmic_ray", ()):
            table.append(cosmic_ray_row(module))
            continue
        folder = WORK / key_of(module)
        data = meta(folder, module)
        codes = data.get("exit_code_by_key", {})
        total = len(codes)
        if not total and folder.exists():
            total = len(mutant_names(folder, module))
        wanted = chosen(sorted(codes), module, sample_size(score, module), score["seed"], every)
        counts = Counter(STATUS.get(codes[n], "suspicious") for n in wanted if codes[n] is not None)
        tested = sum(counts.values())
        killed = counts["killed"] + counts["type check"]
        other = tested - killed - counts["survived"] - counts["no tests"] - counts["skipped"]
        scored = killed + counts["survived"] + counts["no tests"] + other
        table.append(
            {
                "module": module,
                "mutants": total,
                "run": f"{tested}" + (f" (sample of {total})" if len(wanted) < total else ""),
                "killed": killed,
                "survived": counts["survived"],
                "no tests": counts["no tests"],
                "timeout/suspicious": other,
                "score": f"{100 * (killed + other) / scored:.1f}" if scored else "–",
                "with retest": _retest_score(module, wanted, killed + other, scored),
                "survivors": sorted(n for n in wanted if codes.get(n) == 0),
                "untested": sorted(n for n in wanted if STATUS.get(codes.get(n)) == "no tests"),
                "durations": data.get("durations_by_key", {}),
            }
        )
    return table


def _retest_score(module: str, wanted: list[str], caught: int, scored: int) -> str:
    folder = WORK / (key_of(module) + ".retest")
    codes = meta(folder, module).get("exit_code_by_key", {})
    survivors = not_killed(WORK / key_of(module), module, wanted)
    if not scored or not survivors or any(codes.get(n) is None for n in survivors):
        return "–"
    now = sum(STATUS.get(codes[n]) not in ("survived", "no tests") for n in survivors)
    return f"{100 * (caught + now) / scored:.1f}"


def print_table(table: list[dict]) -> None:
    columns = [
        "module",
        "mutants",
        "run",
        "killed",
        "survived",
        "no tests",
        "timeout/suspicious",
        "score",
    ]
    if any(r.get("with retest", "–") != "–" for r in table):
        columns.append("with retest")
    heads = {"score": "score %", "with retest": "score % with --retest-with"}
    print("| " + " | ".join(heads.get(c, c) for c in columns) + " |")
    print("|" + "|".join(" --- " for _ in columns) + "|")
    for r in table:
        print("| " + " | ".join(str(r.get(c, "–")) for c in columns) + " |")
    print(
        "\nscore % = (killed + timeout/suspicious) / (run - skipped); a timed-out or "
        "crashing mutant counts as caught, a mutant no selected test calls as survived."
    )


def print_survivors(table: list[dict]) -> None:
    for r in table:
        if r.get("cosmic_ray_survivors"):
            print(f"\n## {r['module']}: {len(r['cosmic_ray_survivors'])} survived")
            print("\n".join(r["cosmic_ray_survivors"]))
        names = r["survivors"] + r["untested"]
        if not names:
            continue
        folder = WORK / key_of(r["module"])
        print(
            f"\n## {r['module']}: {len(r['survivors'])} survived, "
            f"{len(r['untested'])} not called by any selected test"
        )
        lines = current_lines(folder, r["module"])
        spans = meta(folder, r["module"]).get("source_span_by_key", {})
        again = meta(WORK / (key_of(r["module"]) + ".retest"), r["module"])
        again = again.get("exit_code_by_key", {})
        for name in names:
            line = lines.get(name)
            where = (
                f"{r['module']}:{line}"
                if line is not None
                else f"{r['module']}:{spans.get(name, ['?'])[0]} (line when run)"
            )
            diff = subprocess.run(
                [sys.executable, "-m", "mutmut", "show", name],
                cwd=folder,
                capture_output=True,
                text=True,
            ).stdout
            retested = STATUS.get(again.get(name))
            mark = f"  [with --retest-with: {retested}]" if retested else ""
            print(f"\n### {where}  {name}{mark}\n{diff.rstrip()}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--module",
        action="append",
        help="a module to run (a suffix of its path, e.g. stats or env/reward.py"
        "); repeatable; default: every module of [tool.mutmut.score.tests]",
    )
    parser.add_argument("--all", action="store_true", help="every mutant, no sample")
    parser.add_argument("--fresh", action="store_true", help="forget earlier results")
    parser.add_argument("--report", action="store_true", help="print the table, run nothing")
    parser.add_argument(
        "--survivors", action="store_true", help="also print each surviving mutant's diff"
    )
    parser.add_argument(
        "--retest-with",
        action="append",
        default=[],
        metavar="TESTS",
        help="after the run, the survivors again with these tests added "
        "(e.g. tests/test_mutation_gaps.py): the table's last column",
    )
    args = parser.parse_args(argv)

    base, score = settings()
    modules: dict[str, list[str]] = dict(score["tests"])
    if args.module:
        picked = {}
        for name in args.module:
            hits = [
                m
                for m in modules
                if m.removesuffix(".py").endswith(name.removesuffix(".py")) or m.endswith(name)
            ]
            if len(hits) != 1:
                parser.error(
                    f"--module {name!r} names {len(hits)} modules of "
                    f"[tool.mutmut.score.tests]: {', '.join(hits) or 'none'}"
                )
            picked[hits[0]] = modules[hits[0]]
        modules = picked
    if not args.report:
        start = time.monotonic()
        # Smallest first, so that a long run has whole modules' scores early on.
        size = {}
        for module, tests in modules.items():
            n = len(mutant_names(stage(module, tests, base, args.fresh), module))
            size[module] = n if args.all else min(n, sample_size(score, module))
        for module in sorted(modules, key=size.__getitem__):
            run_module(module, modules[module], base, score, args)
        for module in modules:
            if module in score.get("cosmic_ray", ()):
                if shutil.which("cosmic-ray"):
                    run_cosmic_ray(module, modules[module], args)
                    if args.retest_with:
                        retest_cosmic_ray(module, modules[module], args)
                else:
                    print(f"{module}: needs cosmic-ray (pip install cosmic-ray)", flush=True)
            elif args.retest_with:
                retest(module, modules[module], base, score, args)
        print(f"\nran in {(time.monotonic() - start) / 60:.1f} min", flush=True)
    table = rows(modules, score, args.all)
    print()
    print_table(table)
    if args.survivors:
        print_survivors(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
