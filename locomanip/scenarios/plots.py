"""The scenarios' PNG figures."""

from __future__ import annotations

from pathlib import Path

from locomanip.scenarios.base import TRANSIENT_S


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def heights(name: str, traces: dict, path: Path, pelvis: bool = False) -> None:
    """The hands' mean world height per arm and the torso's (and the pelvis with its h*)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 1, figsize=(7, 3.5))
    for mode, color in (("torso_frame_goal", "c"), ("without_delta", "b"), ("with_delta", "r")):
        if mode not in traces:
            continue
        tr = traces[mode]
        ax.plot(tr["t"], tr["hand_z"].mean(axis=1), color, label=f"hands, {mode.replace('_', ' ')}")
    tr = traces["without_delta"]
    ax.plot(tr["t"], tr["torso_z"], "k", label="torso")
    if pelvis:
        ax.plot(tr["t"], tr["pelvis_z"], "0.4", label="pelvis")
        ax.plot(tr["t"], tr["pelvis_cmd_z"], "0.4", ls="--", label="pelvis command h*")
    ax.axvline(TRANSIENT_S, color="gray", ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("height, world [m]")
    if pelvis:  # six lines over the whole height range: the legend goes beside them
        fig.set_size_inches(9, 3.5)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    else:
        ax.legend(loc="lower right", fontsize=8)
    _save(fig, plt, name, path)


def letters(result: dict, traces: dict, path: Path, sides=("left", "right")) -> None:
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(7, 4))
    for a, side in zip(ax, sides):
        letter = result[f"{side}_letter"]
        p, h = traces["paths"][side], traces["hand"][side]
        a.plot(p[:, 1], p[:, 2], "k--", lw=2, label=letter)
        if len(h):
            a.plot(h[:, 1], h[:, 2], "r", lw=1, label=f"{side} hand")
        a.set_aspect("equal")
        a.invert_xaxis()
        a.set_xlabel("y, torso [m]")
        a.set_ylabel("z, torso [m]")
        a.set_title(f"{side}: RMS {result[f'{side}_rms_m'] * 100:.1f} cm, "
                    f"coverage {result[f'{side}_coverage_rms_m'] * 100:.1f} cm", fontsize=9)  # fmt: skip
        a.legend()
    _save(fig, plt, "letters", path)


def _save(fig, plt, name: str, path: Path) -> None:
    fig.suptitle(f"scenario {name}")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
