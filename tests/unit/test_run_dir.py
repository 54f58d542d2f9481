"""Output folders of eval, scenario and sim2sim: two commands started in the same second
(two evals side by side, as the lower-stage branches are compared) must not share one, or the
later writer's eval.json replaces the other's (it happened: two 10-episode evals of different
checkpoints ended in one folder holding one result)."""

import time

from locomanip.log.run_dir import fresh_run_dir


def test_two_claims_in_the_same_second_get_two_folders(tmp_path, monkeypatch):
    monkeypatch.setattr(time, "strftime", lambda fmt: "2026-12-15_15-51-06")
    a = fresh_run_dir(tmp_path / "eval", "{stamp}_lower")
    b = fresh_run_dir(tmp_path / "eval", "{stamp}_lower")
    c = fresh_run_dir(tmp_path / "scenario", "letters_{stamp}")
    assert a.name == "2026-12-15_15-51-06_lower" and b.name == "2026-12-15_15-51-06_lower_2"
    assert c.name == "letters_2026-12-15_15-51-06"
    assert a.is_dir() and b.is_dir() and a != b



def test_a_claimed_training_folder_hands_the_next_claimant_a_fresh_one(tmp_path):
    from locomanip.log.run_dir import claim_run_dir

    d = tmp_path / "runs" / "upper" / "2026-12-17_15-00-00_seed-1"
    (d / ".hydra").mkdir(parents=True)  # Hydra made it in both processes
    (d / ".hydra" / "overrides.yaml").write_text("- seed=1\n")
    assert claim_run_dir(d) == d
    second = claim_run_dir(d)
    assert second.name == d.name + "_2" and (second / ".hydra" / "overrides.yaml").read_text() == "- seed=1\n"
    assert claim_run_dir(d).name == d.name + "_3"


def test_a_folder_in_use_by_a_training_is_refused(tmp_path):
    import pytest

    from locomanip.log.run_dir import RunFolderLock

    with RunFolderLock(tmp_path):
        with pytest.raises(RuntimeError, match="in use by another training"):
            with RunFolderLock(tmp_path):
                pass
    with RunFolderLock(tmp_path):  # released at exit
        pass


def test_a_lineage_whose_parent_is_gone_says_so(tmp_path):
    """A branch of a removed side run (git history keeps it) must not read as a short curve."""
    import json

    import pytest

    from locomanip.log.metrics import read_lineage

    run = tmp_path / "branch"
    run.mkdir()
    (run / "config.yaml").write_text(f"parent: {tmp_path / 'gone'}@9\n")
    (run / "metrics.jsonl").write_text(json.dumps({"iteration": 10}) + "\n")
    with pytest.raises(FileNotFoundError, match="parent run .*gone.* is not there"):
        read_lineage(run)


def test_run_folders_are_recorded_relative_to_the_working_directory(tmp_path, monkeypatch):
    from locomanip.log.run_dir import checkpoint_run_folder, portable

    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "upper" / "a" / "checkpoints").mkdir(parents=True)
    assert portable(tmp_path / "runs" / "upper" / "a") == "runs/upper/a"
    assert portable("/elsewhere/x") == "/elsewhere/x"
    assert checkpoint_run_folder("runs/upper/a/checkpoints/iter_000100.pt") == checkpoint_run_folder("runs/upper/a")


def test_a_branch_from_a_loose_checkpoint_file_names_the_file_as_its_parent(tmp_path, monkeypatch):
    """``resume=<exported .pt> run_dir=<new>`` recorded ``parent: <the folder two levels up>@N``
    (``/@N`` for a file near the root), a run that never existed; the file is the parent."""
    import json
    from types import SimpleNamespace

    import pytest

    from locomanip.log.metrics import read_lineage
    from locomanip.rl.trainer import _parent_of

    monkeypatch.chdir(tmp_path)
    (tmp_path / "archive").mkdir()
    loose = tmp_path / "archive" / "upper@1234abcd.pt"
    loose.write_bytes(b"")
    resume = {"iteration": 5599, "config_yaml": "parent: runs/upper/older@3999\n"}
    cfg = SimpleNamespace(resume=str(loose), run_dir=str(tmp_path / "runs" / "upper" / "new"))
    assert _parent_of(cfg, resume) == "archive/upper@1234abcd.pt@5599"

    # a checkpoint inside a run folder still names that run
    (tmp_path / "runs" / "upper" / "a" / "checkpoints").mkdir(parents=True)
    cfg.resume = "runs/upper/a/checkpoints/iter_000100.pt"
    assert _parent_of(cfg, resume) == "runs/upper/a@5599"

    run = tmp_path / "runs" / "upper" / "new"
    run.mkdir(parents=True)
    (run / "config.yaml").write_text("parent: archive/upper@1234abcd.pt@5599\n")
    (run / "metrics.jsonl").write_text(json.dumps({"iteration": 5600}) + "\n")
    with pytest.raises(FileNotFoundError, match="is a checkpoint file, not a run folder"):
        read_lineage(run)


def test_a_checkpoint_outside_a_run_folder_needs_a_folder_of_its_own(tmp_path, monkeypatch):
    """``resume=locomanip/pretrained/upper.pt`` without ``run_dir=`` continued "in place" in the
    folder two levels up (``locomanip/``), writing checkpoints and metrics into the package; and
    ``resume=pretrained:upper`` made a folder named ``pretrained:upper``. Both now stop before
    any work and ask for ``run_dir=``."""
    import pytest

    from locomanip.log.run_dir import checkpoint_run_folder
    from locomanip.train import _run_dir_for

    monkeypatch.chdir(tmp_path)
    (tmp_path / "pkg" / "pretrained").mkdir(parents=True)
    loose = tmp_path / "pkg" / "pretrained" / "upper.pt"
    loose.write_bytes(b"")
    run = tmp_path / "runs" / "upper" / "a"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "last.pt.gz").write_bytes(b"")
    assert checkpoint_run_folder(loose) is None
    assert checkpoint_run_folder("pretrained:upper") is None
    assert checkpoint_run_folder(run / "checkpoints" / "last.pt.gz") == run
    assert checkpoint_run_folder(run / "checkpoints" / "last.pt") == run  # resolved to last.pt.gz on load
    assert checkpoint_run_folder(run) == run
    for ref in (str(loose), "pretrained:upper"):
        with pytest.raises(ValueError, match=r"no run to continue in place.*run_dir=runs/<stage>/<name>") as err:
            _run_dir_for(ref, None, "runs/upper/default")
        assert repr(ref) in str(err.value)
    with pytest.raises(ValueError, match=r"resume='runs/upper/typo' does not exist"):
        _run_dir_for("runs/upper/typo", None, "runs/upper/default")
    assert _run_dir_for(str(loose), "runs/upper/new", "runs/upper/default") == "runs/upper/new"
    assert _run_dir_for(str(run), None, "runs/upper/default") == str(run)
    assert _run_dir_for(None, None, "runs/upper/default") == "runs/upper/default"


def test_a_branch_puts_hydras_files_in_its_own_folder_not_its_parents(tmp_path, monkeypatch):
    """``resume=<parent> run_dir=<new>`` gave Hydra the parent's folder, so each branch rewrote
    the parent's ``.hydra/`` with the branch's overrides."""
    from locomanip.train import _run_dir_for

    monkeypatch.chdir(tmp_path)
    (tmp_path / "runs" / "upper" / "parent" / "checkpoints").mkdir(parents=True)
    assert _run_dir_for("runs/upper/parent", "runs/upper/branch", "runs/upper/default") == "runs/upper/branch"
