"""The package's layers import one way: a module imports only its own layer and those below it.

The order, bottom to top, is ``LAYERS``. An import of a higher layer fails this test, unless it
is one of ``KNOWN`` (the knots the repository issue still has to undo: the config, envs and
trainer reaching up into the stage registry, the env factories in ``envs``, the stages' and
scenarios' use of eval's ``config_from_checkpoint``). A new knot is not added there: the code
that needs it moves up a layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "locomanip"
LAYERS = ["robot", "assets", "sim", "config", "log", "envs", "managers", "mdp", "transforms", "rl", "stages",
          "scenarios", "deploy", "benchmark", "top"]  # fmt: skip
KNOWN = {
    ("config/schema.py", "stages"), ("envs/__init__.py", "stages"), ("envs/__init__.py", "transforms"),
    ("rl/trainer.py", "stages"),
    ("rl/checkpoint.py", "top"), ("stages/lower.py", "top"), ("scenarios/training.py", "top"),
    ("scenarios/payload.py", "top"), ("scenarios/walk.py", "top"), ("benchmark/groups.py", "top"),
    ("benchmark/run.py", "top"), ("benchmark/__main__.py", "top"),
}  # fmt: skip
# deploy is the robot side: its controller must not need the training code (only sim2sim, its
# in-process test bench, drives the training env too)
DEPLOY_TRAINING_SIDE = {"deploy/sim2sim.py", "deploy/__main__.py"}


def layer_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "top"


def imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "locomanip":
            names = [node.module] if node.module != "locomanip" else [f"locomanip.{a.name}" for a in node.names]
            out.update(names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "locomanip")
    return out


def upward_imports() -> set[tuple[str, str]]:
    found = set()
    for f in PKG.rglob("*.py"):
        rel = f.relative_to(PKG).as_posix()
        own = rel.split("/")[0] if "/" in rel else "top"
        for target in imports(f):
            t = layer_of(target)
            if LAYERS.index(t) > LAYERS.index(own):
                if own == "deploy" and rel in DEPLOY_TRAINING_SIDE:
                    continue
                found.add((rel, t))
    return found


def test_no_new_upward_import():
    new = upward_imports() - KNOWN
    assert not new, f"upward imports (module, layer it reaches): {sorted(new)}; move the code up a layer"


def test_the_known_knots_are_still_there_or_are_removed_from_the_list():
    gone = KNOWN - upward_imports()
    assert not gone, f"these knots are undone: remove them from KNOWN: {sorted(gone)}"


def test_the_check_sees_an_upward_import(tmp_path):
    f = tmp_path / "x.py"
    f.write_text("def f():\n    from locomanip.stages import STAGES\n    from locomanip import eval\n")
    assert imports(f) == {"locomanip.stages", "locomanip.eval"}
    assert layer_of("locomanip.stages.lower") == "stages" and layer_of("locomanip.eval") == "top"


def test_the_deploy_controller_imports_without_the_training_stack():
    """The robot side (``locomanip.deploy``: controller, observations, policy, safety) runs with
    numpy and onnxruntime only: importing it with torch, TorchRL, Hydra and MuJoCo blocked works."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('torch', 'torchrl', 'tensordict', 'hydra', 'mujoco', 'mjbatch'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "from locomanip.deploy import Commands, Controller, RobotState\n"
        "print(sorted(m for m in sys.modules if m.startswith('locomanip')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "locomanip.deploy.controller" in out.stdout and "locomanip.stages" not in out.stdout
