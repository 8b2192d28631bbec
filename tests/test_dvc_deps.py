"""Every DVC stage declares the code it runs, and only that code.

A stage's code is what its command imports of the package, followed statically through
every ``import`` (the lazy ones inside functions included): the CLI module of a
``sparsepilot`` command, or the script of a ``python benchmarks/...`` one (and the
scripts beside it that it imports). Each such module must lie under one of the stage's
``deps`` (a file or a folder), so that changing it marks the stage; and each code dep
must hold one of them, so that changing something the stage does not run leaves it alone.
Modules that decide no result are exempt: the package's
``__init__`` (its version), the errors (messages) and the executor (how tasks are spread,
byte-identical results: tests/test_executor.py).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
NEUTRAL = {"sparsepilot/__init__.py", "sparsepilot/errors.py", "sparsepilot/executor.py"}
COMMANDS = {"scenes": "cli/scenes.py", "radiomap": "cli/radiomap.py", "train": "cli/train.py",
            "eval": "cli/evaluate.py", "figures": "cli/figures.py", "report": "cli/report.py"}


def _module_file(name: str) -> Path | None:
    path = REPO / Path(*name.split("."))
    if (path / "__init__.py").is_file():
        return path / "__init__.py"
    return path.with_suffix(".py") if path.with_suffix(".py").is_file() else None


def _imports(path: Path) -> set[str]:
    """Every ``sparsepilot`` module ``path`` imports, anywhere in it (a ``TYPE_CHECKING``
    import included: the closure may hold a module too many, never one too few)."""
    out: set[str] = set()
    package = list(path.relative_to(REPO).with_suffix("").parts)[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("sparsepilot")}
        elif (isinstance(node, ast.ImportFrom) and package == ["benchmarks"] and node.module
              and _module_file(f"benchmarks.{node.module}")):
            out.add(f"benchmarks.{node.module}")  # a script's sibling, on its sys.path
        elif isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            if module.startswith("sparsepilot"):
                out.add(module)
                out |= {f"{module}.{a.name}" for a in node.names
                        if _module_file(f"{module}.{a.name}")}
    return out


def code_of(entry: Path) -> set[str]:
    """The package's files that ``entry`` imports, directly or not (repository-relative).

    Importing a module runs its packages' ``__init__``; the CLI package's is left out, since
    it registers every command and a stage runs one."""
    seen: set[Path] = set()
    todo = [entry]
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


def _stages() -> list[tuple[str, str, list[str]]]:
    dvc = yaml.safe_load((REPO / "dvc.yaml").read_text(encoding="utf-8"))
    out = []
    for name, stage in dvc["stages"].items():
        body = stage.get("do", stage)
        deps = [re.sub(r"\$\{[^}]+\}", "X", d) for d in body.get("deps", [])]
        out.append((name, body["cmd"], deps))
    return out


def _entry(cmd: str) -> Path:
    script = re.match(r"python (benchmarks/\S+\.py)", cmd)
    if script:
        return REPO / script.group(1)
    command = re.match(r"sparsepilot (\w+)", cmd)
    assert command and command.group(1) in COMMANDS, f"unknown stage command: {cmd}"
    return REPO / "sparsepilot" / COMMANDS[command.group(1)]


def _covers(dep: str, path: str) -> bool:
    return path == dep or path.startswith(dep.rstrip("/") + "/")


@pytest.mark.parametrize(("stage", "cmd", "deps"), _stages(), ids=[s[0] for s in _stages()])
def test_a_stage_declares_exactly_the_code_it_runs(stage, cmd, deps):
    entry = _entry(cmd)
    code = code_of(entry) - NEUTRAL
    missing = sorted(p for p in code if not any(_covers(d, p) for d in deps))
    assert not missing, f"{stage}: runs code it does not declare: {missing}"
    spurious = [d for d in deps if d.startswith(("sparsepilot/", "benchmarks/"))
                and not any(_covers(d, p) for p in code)]
    assert not spurious, f"{stage}: declares code it does not run: {spurious}"


def test_the_closure_follows_a_script_to_its_siblings():
    # The belief-value evaluation takes its configurations from the trainings' script.
    code = code_of(REPO / "benchmarks" / "belief_value.py")
    assert {"benchmarks/belief_value_models.py", "sparsepilot/agents/train.py"} <= code
    assert "sparsepilot/evaluation/stats.py" not in code_of(
        REPO / "benchmarks" / "belief_value_models.py")


def test_the_closure_follows_lazy_imports():
    # cli/evaluate.py imports the evaluation stage only inside its command's function.
    code = code_of(REPO / "sparsepilot" / "cli" / "evaluate.py")
    assert "sparsepilot/evaluation/stage.py" in code
    assert "sparsepilot/cli/train.py" not in code  # not through the CLI package's __init__
