"""Every DVC stage declares the code it runs, and only that code.

Every stage runs one ``sparsepilot`` command, never a script of ``benchmarks/``. A stage's
code is what its command imports of the package, followed statically through every
``import`` (the lazy ones inside functions included, and the environment's module where
``gymnasium.make`` builds it): the CLI module of the command and,
for ``sparsepilot eval --study NAME``, the module of that study in the registry
(:mod:`sparsepilot.studies.registry`, which imports it only when it runs); a ``foreach``
stage runs the union over its items. Each such module must lie under one of the stage's
``deps`` (a file or a folder), so that changing it marks the stage; and each code dep
must hold one of them, so that changing something the stage does not run leaves it alone.
Modules that decide no result are exempt: the package's ``__init__`` (its version) and the
studies' (a docstring), the errors (messages) and the executors (how tasks are spread,
byte-identical results: tests/test_executor.py).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import gymnasium
import pytest
import yaml

from sparsepilot.env import ENV_ID
from sparsepilot.studies.registry import STUDIES

REPO = Path(__file__).resolve().parents[1]
NEUTRAL = {
    "sparsepilot/__init__.py",
    "sparsepilot/errors.py",
    "sparsepilot/executor.py",
    "sparsepilot/studies/__init__.py",
    "sparsepilot/studies/executors.py",
}
COMMANDS = {
    "scenes": "cli/scenes.py",
    "radiomap": "cli/radiomap.py",
    "train": "cli/train.py",
    "eval": "cli/evaluate.py",
    "figures": "cli/figures.py",
    "report": "cli/report.py",
}


def _module_file(name: str) -> Path | None:
    path = REPO / Path(*name.split("."))
    if (path / "__init__.py").is_file():
        return path / "__init__.py"
    return path.with_suffix(".py") if path.with_suffix(".py").is_file() else None


#: The module ``gymnasium.make(ENV_ID)`` imports: the registered entry point's.
_ENVIRONMENT = gymnasium.spec(ENV_ID).entry_point.partition(":")[0]


def _imports(path: Path) -> set[str]:
    """Every ``sparsepilot`` module ``path`` imports, anywhere in it (a ``TYPE_CHECKING``
    import included: the closure may hold a module too many, never one too few), and the
    environment's where it makes one (``gymnasium.make(ENV_ID, ...)``)."""
    out: set[str] = set()
    package = list(path.relative_to(REPO).with_suffix("").parts)[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "make"
            and node.args
            and isinstance(node.args[0], ast.Name)
            and node.args[0].id == "ENV_ID"
        ):
            out.add(_ENVIRONMENT)  # gymnasium.make(ENV_ID, ...) imports the environment
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("sparsepilot")}
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            if module.startswith("sparsepilot"):
                out.add(module)
                out |= {
                    f"{module}.{a.name}" for a in node.names if _module_file(f"{module}.{a.name}")
                }
    return out


def code_of(*entries: Path) -> set[str]:
    """The package's files that ``entries`` import, directly or not (repository-relative).

    Importing a module runs its packages' ``__init__``; the CLI package's is left out, since
    it registers every command and a stage runs one."""
    seen: set[Path] = set()
    todo = list(entries)
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        names = set(_imports(path))
        for name in list(names):
            parts = name.split(".")
            names |= {".".join(parts[:i]) for i in range(2, len(parts))}
        todo += [f for n in names if n != "sparsepilot.cli" and (f := _module_file(n))]
    return {str(p.relative_to(REPO)) for p in seen}


def _variables() -> dict:
    """What dvc.yaml's ``${...}`` read: pipeline/run.yaml and params.yaml's sac and eval."""
    params = yaml.safe_load((REPO / "pipeline" / "params.yaml").read_text(encoding="utf-8"))
    return {
        **yaml.safe_load((REPO / "pipeline" / "run.yaml").read_text(encoding="utf-8")),
        "sac": params["sac"],
        "eval": params["eval"],
    }


def _value(expression: str, variables: dict):
    value = variables
    for key in expression.split("."):
        value = value[key]
    return value


def _stages() -> list[tuple[str, list[str], list[str]]]:
    """(name, the command of each item, the deps with every ``${...}`` as ``X``)."""
    dvc = yaml.safe_load((REPO / "dvc.yaml").read_text(encoding="utf-8"))
    variables = _variables()
    out = []
    for name, stage in dvc["stages"].items():
        body = stage.get("do", stage)
        items = _value(stage["foreach"].strip("${}"), variables) if "foreach" in stage else [None]
        commands = [
            re.sub(
                r"\$\{([^}]+)\}",
                lambda m, item=item: str(item if m[1] == "item" else _value(m[1], variables)),
                body["cmd"],
            )
            for item in items
        ]
        deps = [re.sub(r"\$\{[^}]+\}", "X", d) for d in body.get("deps", [])]
        out.append((name, commands, deps))
    return out


def _entries(cmd: str) -> list[Path]:
    """The modules a ``sparsepilot`` command runs: its CLI module, and a study's own."""
    command = re.match(r"sparsepilot (\w+)", cmd)
    assert command and command.group(1) in COMMANDS, f"unknown stage command: {cmd}"
    entries = [REPO / "sparsepilot" / COMMANDS[command.group(1)]]
    study = re.search(r"--study (\S+)", cmd)
    if command.group(1) == "eval":
        name = study.group(1) if study else "cross-city"
        entries.append(_module_file(STUDIES[name].module))
    return entries


def _code(commands: list[str]) -> set[str]:
    return set().union(*(code_of(*_entries(cmd)) for cmd in commands))


def _covers(dep: str, path: str) -> bool:
    return path == dep or path.startswith(dep.rstrip("/") + "/")


STAGES = _stages()


@pytest.mark.parametrize(("stage", "commands", "deps"), STAGES, ids=[s[0] for s in STAGES])
def test_a_stage_declares_exactly_the_code_it_runs(stage, commands, deps):
    code = _code(commands) - NEUTRAL
    missing = sorted(p for p in code if not any(_covers(d, p) for d in deps))
    assert not missing, f"{stage}: runs code it does not declare: {missing}"
    spurious = [
        d
        for d in deps
        if d.startswith(("sparsepilot/", "benchmarks/")) and not any(_covers(d, p) for p in code)
    ]
    assert not spurious, f"{stage}: declares code it does not run: {spurious}"


@pytest.mark.parametrize(("stage", "commands", "deps"), STAGES, ids=[s[0] for s in STAGES])
def test_no_stage_runs_a_benchmark_script(stage, commands, deps):
    for cmd in commands:
        assert cmd.startswith("sparsepilot "), f"{stage}: {cmd}"
        assert "benchmarks/" not in cmd, f"{stage}: {cmd}"
    assert not [d for d in deps if d.startswith("benchmarks/")], stage


def test_a_study_runs_its_own_module_only():
    # The registry imports a study's module when it runs: an evaluation stage does not
    # run the theory study's code, nor the theory stage the belief-value study's.
    evaluation = _code(["sparsepilot eval --study cross-city"])
    assert "sparsepilot/evaluation/stage.py" in evaluation
    assert "sparsepilot/studies/theory.py" not in evaluation
    theory = _code(["sparsepilot eval --study theory"])
    assert {"sparsepilot/studies/theory.py", "sparsepilot/evaluation/theory.py"} <= theory
    assert "sparsepilot/studies/belief_value.py" not in theory


def test_the_closure_follows_a_study_to_its_siblings():
    # A belief-value evaluation takes its configurations from the trainings' module.
    code = _code(["sparsepilot eval --study belief-value --belief-config default"])
    assert {
        "sparsepilot/studies/belief_configs.py",
        "sparsepilot/studies/belief_contrasts.py",
        "sparsepilot/evaluation/stats.py",
    } <= code
    # An interval is the evaluation's: no model is trained again for it.
    assert "sparsepilot/evaluation/stats.py" not in _code(
        ["sparsepilot train --belief-config default"]
    )


def test_the_closure_follows_lazy_imports():
    # cli/train.py imports the trainings only inside its command's function.
    code = code_of(REPO / "sparsepilot" / "cli" / "train.py")
    assert {"sparsepilot/agents/train.py", "sparsepilot/studies/belief_training.py"} <= code
    assert "sparsepilot/cli/evaluate.py" not in code  # not through the CLI package's __init__
