"""The layers: the task, planning, vision and kinematics code never imports the simulator or the GUI, and the
hardware, vision and kinematics code never imports the tasks or the planner (read from the source with ``ast``,
imports inside functions included)."""

import ast
from pathlib import Path

import pytest

import armlab

PACKAGE = Path(armlab.__file__).parent
BELOW_SIM_AND_GUI = ("tasks", "planning", "station/perception.py", "station/routines.py", "station/statemachine.py",
                     "station/arm_control.py", "vision", "kinematics")
SIM_AND_GUI = ("armlab.hardware.sim", "armlab.gui")
BELOW_TASKS = ("hardware", "vision", "kinematics")
TASKS_AND_PLANNER = ("armlab.tasks", "armlab.planning")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported(source: str, module: str, is_package: bool = False) -> set[str]:
    """Absolute names of the modules ``source`` (of ``module``) imports, relative imports resolved."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = module.split(".")[: len(module.split(".")) - node.level + (1 if is_package else 0)]
                base = ".".join([*package, base] if base else package)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def sources(parts):
    for part in parts:
        path = PACKAGE / part
        yield from sorted(path.rglob("*.py")) if path.is_dir() else [path]


def violations(parts, forbidden) -> list[str]:
    found = []
    for path in sources(parts):
        module = module_name(path)
        for name in sorted(imported(path.read_text(encoding="utf-8"), module, path.name == "__init__.py")):
            if any(name == f or name.startswith(f"{f}.") for f in forbidden):
                found.append(f"{path.relative_to(PACKAGE.parent)} imports {name}")
    return found


@pytest.mark.parametrize(("parts", "forbidden"), [(BELOW_SIM_AND_GUI, SIM_AND_GUI),
                                                  (BELOW_TASKS, TASKS_AND_PLANNER)])
def test_no_import_runs_up_the_layers(parts, forbidden):
    assert all(any(True for _ in sources([p])) for p in parts)
    assert violations(parts, forbidden) == []


def test_every_kind_of_import_is_seen():
    source = "import armlab.gui.startup\nfrom armlab.hardware.sim import world\ndef f():\n    from ..gui import x\n"
    assert {"armlab.gui.startup", "armlab.hardware.sim.world", "armlab.gui.x"} <= imported(source, "armlab.tasks.y")
