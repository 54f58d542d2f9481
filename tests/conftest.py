import os

import pytest
import torch

# deterministic, single-threaded torch keeps CPU results bit-identical across runs
torch.set_num_threads(1)
os.environ.setdefault("WANDB_MODE", "disabled")
os.environ.setdefault("WANDB_SILENT", "true")


def _backends():
    try:
        import mujoco_warp  # noqa: F401
    except ImportError:
        return ["mjbatch", pytest.param("warp", marks=pytest.mark.skip(reason="mujoco-warp not installed"))]
    return ["mjbatch", "warp"]


BACKENDS = _backends()


@pytest.fixture(params=BACKENDS)
def backend(request):
    """Each env contract test runs on both physics backends (Warp on its CPU device here)."""
    return request.param


@pytest.fixture
def whole_body_env(backend):
    from locomanip import make_env

    env = make_env("whole_body", 4, seed=0, env__nan_actions="raise", env__backend=backend)
    yield env
    env.close()


@pytest.fixture(scope="session")
def exported_pretrained(tmp_path_factory):
    """The shipped delta and the upper and lower policies it was trained over (its pinned
    chain, what ``export checkpoint=pretrained:delta`` writes) exported to ONNX once per test
    session (the folder holds upper.onnx, lower.onnx, delta.onnx and their JSON)."""
    pytest.importorskip("onnxruntime")
    from locomanip.export import export, frozen_chain

    out = tmp_path_factory.mktemp("pretrained_onnx")
    chain = frozen_chain("pretrained:delta")
    for ref in (chain["upper"], chain["lower"], "pretrained:delta"):
        export(ref, out)
    return out
