"""The package's layers import one way: a module imports only its own layer and those below it.

The order, bottom to top, is ``LAYERS``; an import of a higher layer fails this test. The stages
register themselves in ``config/registry.py``, so the env, the trainer and the checkpoint
format reach a stage's hooks by name; ``factory`` (compose, the env factories, train) sits above
the stages and hands itself to the stages' evaluations and the trainer. A new upward import is
not listed anywhere: the code that needs it moves up a layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "locomanip"
# bottom to top; "base" is the package's plain helpers (the command-line error wrapper, the
# observation key names training and deploy share), which import nothing of it, and "top" the
# commands (train, eval, scenario, benchmark, export, ...)
LAYERS = ["base", "robot", "assets", "sim", "config", "log", "envs", "managers", "mdp", "transforms", "rl", "stages",
          "factory", "scenarios", "deploy", "top"]  # fmt: skip
MODULE_LAYER = {"cli": "base", "obs_names": "base", "cli_args": "config", "factory": "factory", "benchmark": "top"}
KNOWN: set[tuple[str, str]] = set()  # upward imports still to undo: none left; keep it so
# deploy is the robot side: its controller must not need the training code (only sim2sim, its
# in-process test bench, drives the training env too)
DEPLOY_TRAINING_SIDE = {"deploy/sim2sim.py", "deploy/__main__.py"}


def layer_of(module: str) -> str:
    parts = module.split(".")
    if len(parts) < 2:
        return "top"
    return MODULE_LAYER.get(parts[1]) or (parts[1] if parts[1] in LAYERS else "top")


def module_of(rel: str) -> str:
    """``stages/lower.py`` -> ``locomanip.stages.lower``."""
    return "locomanip." + rel.removesuffix(".py").removesuffix("/__init__").replace("/", ".")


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
        own = layer_of(module_of(rel)) if rel != "__init__.py" else "top"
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
    assert layer_of("locomanip.factory") == "factory" and layer_of("locomanip.benchmark.run") == "top"
    assert module_of("stages/__init__.py") == "locomanip.stages" and layer_of(module_of("cli.py")) == "base"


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


def test_every_module_imports_first():
    """Each module of the package imported first, in one fresh interpreter with every
    ``locomanip`` module dropped before the next (third-party packages stay loaded, so this is
    fast): a cycle that leaves a module half-initialised fails here, whichever module a user
    happens to import first."""
    import subprocess
    import sys

    modules = sorted(module_of(f.relative_to(PKG).as_posix()) for f in PKG.rglob("*.py")
                     if f.name != "__main__.py" and "assets" not in f.parts)  # fmt: skip
    code = (
        "import importlib, sys, traceback\n"
        f"bad = []\n"
        f"for m in {modules!r}:\n"
        "    for k in [k for k in sys.modules if k == 'locomanip' or k.startswith('locomanip.')]:\n"
        "        del sys.modules[k]\n"
        "    try:\n"
        "        importlib.import_module(m)\n"
        "    except Exception as exc:\n"
        "        bad.append(f'{m}: {type(exc).__name__}: {exc}')\n"
        "print('\\n'.join(bad) or 'ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=PKG.parent)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.strip().splitlines()[-1] == "ok", out.stdout
    assert len(modules) > 60  # the walk found the package
