"""Checkpoints are data, checked: a content hash verified on load (flipped bytes were loaded
silently), an embedded config that may not interpolate (``${oc.env:SECRET}`` was resolved into
exported metadata), plain ``pretrained:`` names (``../`` was accepted), an ``upgrade`` that asks
for ``--trust``, and a full disk reported in one line with the checkpoint left intact."""

from __future__ import annotations

import errno

import pytest
import torch

from locomanip.rl import checkpoint as ckpt_io


def _ckpt(**extra) -> dict:
    return {"format": 2, "stage": "upper", "iteration": 3, "config_yaml": "stage:\n  name: upper\n",
            "ppo": {"actor": {"w": torch.arange(12, dtype=torch.float32).reshape(3, 4)}}, **extra}  # fmt: skip


def test_every_saved_checkpoint_carries_a_hash_that_load_verifies(tmp_path):
    ckpt_io.save_atomic(_ckpt(), tmp_path / "a.pt")
    raw = torch.load(tmp_path / "a.pt", weights_only=True)
    assert raw[ckpt_io.HASH_KEY] == ckpt_io.content_sha256(raw) and len(raw[ckpt_io.HASH_KEY]) == 64
    assert ckpt_io.load(str(tmp_path / "a.pt"))["iteration"] == 3


@pytest.mark.parametrize("edit", ["tensor", "value", "key"])
def test_a_checkpoint_whose_content_changed_is_refused(tmp_path, edit):
    """One weight changed in the last bit, a number edited, a key added: each is caught
    (the file still unpickles fine, so nothing else would notice)."""
    ckpt_io.save_atomic(_ckpt(), tmp_path / "a.pt")
    raw = torch.load(tmp_path / "a.pt", weights_only=True)
    if edit == "tensor":
        w = raw["ppo"]["actor"]["w"]
        w.view(torch.int32)[1, 2] ^= 1  # one flipped bit in the mantissa
    elif edit == "value":
        raw["iteration"] = 4
    else:
        raw["extra"] = 1
    torch.save(raw, tmp_path / "a.pt")
    with pytest.raises(ckpt_io.CheckpointError, match="damaged: its content does not match its sha256"):
        ckpt_io.load(str(tmp_path / "a.pt"))


def test_a_damaged_last_checkpoint_falls_back_to_the_newest_good_milestone(tmp_path):
    run = tmp_path / "run"
    ckpt_io.save_atomic(_ckpt(iteration=499), run / "checkpoints" / "iter_000499.pt")
    ckpt_io.save_atomic(_ckpt(iteration=600), run / "checkpoints" / "last.pt")
    raw = torch.load(run / "checkpoints" / "last.pt", weights_only=True)
    raw["ppo"]["actor"]["w"][0, 0] += 1.0
    torch.save(raw, run / "checkpoints" / "last.pt")
    with pytest.warns(UserWarning, match="iter_000499.pt"):
        assert ckpt_io.load(str(run))["iteration"] == 499


def test_a_checkpoint_config_with_an_interpolation_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("LOCOMANIP_SECRET", "hunter2")
    for text in ("stage:\n  name: upper\n  orientation_encoding: ${oc.env:LOCOMANIP_SECRET}\n",
                 "stage:\n  name: upper\nseed: ${stage.name}\n",
                 "stage:\n  name: upper\n  obs: [a, '${oc.env:LOCOMANIP_SECRET}']\n"):  # fmt: skip
        ckpt_io.save_atomic(_ckpt(config_yaml=text), tmp_path / "a.pt")
        with pytest.raises(ckpt_io.CheckpointError, match="holds an interpolation") as e:
            ckpt_io.load(str(tmp_path / "a.pt"))
        assert "hunter2" not in str(e.value)


@pytest.mark.parametrize("name", ["../runs/upper/x/checkpoints/last", "sub/upper", "..", "/etc/passwd", "up\\per", ""])
def test_pretrained_takes_plain_names_only(name):
    with pytest.raises(ckpt_io.CheckpointError, match="plain name"):
        ckpt_io.resolve(f"pretrained:{name}")
    assert ckpt_io.resolve("pretrained:upper").name == "upper.pt"


def test_upgrade_asks_for_trust_and_says_it_runs_code(tmp_path, capsys):
    with pytest.raises(SystemExit, match="executes any code.*--trust"):
        ckpt_io.main(["upgrade", str(tmp_path / "old.pt")])
    ckpt_io.main(["upgrade", "--help"])
    assert "EXECUTES any" in capsys.readouterr().out


@pytest.mark.parametrize("how", ["oserror", "torch"])
def test_disk_full_during_a_save_says_so_in_one_line_and_keeps_the_last_checkpoint(tmp_path, monkeypatch, how):
    path = tmp_path / "checkpoints" / "last.pt"
    ckpt_io.save_atomic(_ckpt(iteration=7), path)
    before = path.read_bytes()

    def full(obj, f):
        f.write(b"partial")
        if how == "oserror":
            raise OSError(errno.ENOSPC, "No space left on device")
        raise RuntimeError("[enforce fail at inline_container.cc:664] . unexpected pos 64 vs 0: file write failed")

    monkeypatch.setattr(torch, "save", full)
    with pytest.raises(ckpt_io.CheckpointError) as e:
        ckpt_io.save_atomic(_ckpt(iteration=8), path)
    msg = str(e.value)
    assert msg.startswith(f"no space left on device while writing {str(path)!r}") and "\n" not in msg
    assert f"last good checkpoint: {str(path)!r} (unchanged)" in msg
    assert path.read_bytes() == before and [p.name for p in path.parent.iterdir()] == ["last.pt"]  # no temp file left


def _nan_policy(tmp_path):
    """pretrained:upper with one NaN weight, saved as a checkpoint of its own."""
    ckpt = ckpt_io.load("pretrained:upper")
    ckpt.pop("path")
    w = next(k for k in ckpt["ppo"]["actor"] if k.endswith("weight"))
    ckpt["ppo"]["actor"][w][0, 0] = float("nan")
    ckpt_io.save_atomic(ckpt, tmp_path / "nan.pt")
    return str(tmp_path / "nan.pt")


def test_eval_and_export_refuse_a_nan_policy(tmp_path):
    """Before, an all-NaN actor evaluated to finite-looking errors with a bare NaN in eval.json,
    and exported to ONNX without a word."""
    from locomanip import eval as eval_mod
    from locomanip.export import export

    ref = _nan_policy(tmp_path)
    with pytest.raises(ckpt_io.CheckpointError, match="is not finite"):
        export(ref, tmp_path / "exp")
    assert not (tmp_path / "exp" / "upper.onnx").exists()
    with pytest.raises(ckpt_io.CheckpointError, match="is not finite") as e:
        eval_mod.main(["stage=upper", f"checkpoint={ref}", "eval.num_goals=4", f"run_dir={tmp_path / 'ev'}"])
    assert "\n" not in str(e.value) and not (tmp_path / "ev" / "eval.json").exists()


def test_a_compressed_resumable_checkpoint_loads_whole_and_a_cut_one_is_refused(tmp_path):
    """``ship finish --resumable`` keeps ``last.pt.gz``: the run folder resolves to it, its
    content hash still verifies, the bytes are reproducible, and a truncated copy (a partial
    clone) is refused in one line naming the file."""
    from locomanip.log.metrics import compress

    run = tmp_path / "run"
    ckpt_io.save_atomic(_ckpt(iteration=7), run / "checkpoints" / "last.pt")
    packed = compress(run / "checkpoints" / "last.pt")
    assert packed.name == "last.pt.gz" and not (run / "checkpoints" / "last.pt").exists()
    ckpt = ckpt_io.load(str(run))
    assert ckpt["path"] == str(packed) and ckpt["iteration"] == 7
    assert torch.equal(ckpt["ppo"]["actor"]["w"], _ckpt()["ppo"]["actor"]["w"])
    again = tmp_path / "again"
    ckpt_io.save_atomic(_ckpt(iteration=7), again / "last.pt")
    assert compress(again / "last.pt").read_bytes() == packed.read_bytes()  # no timestamp inside
    packed.write_bytes(packed.read_bytes()[:-20])
    with pytest.raises(ckpt_io.CheckpointError, match=r"last.pt.gz' could not be read"):
        ckpt_io.load(str(run))
