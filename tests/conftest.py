import os

import pytest
import torch

# deterministic, single-threaded torch keeps CPU results bit-identical across runs
torch.set_num_threads(1)
os.environ.setdefault("WANDB_MODE", "disabled")
os.environ.setdefault("WANDB_SILENT", "true")


@pytest.fixture
def whole_body_env():
    from locomanip import make_env

    env = make_env("whole_body", 4, seed=0, env__nan_actions="raise")
    yield env
    env.close()
