"""Figures like the SLaTe-PRO paper's: F1 against window length, against availability, by
consistency group. Each takes the results dict written by `hearth eval` and writes one PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hearth.model.base import WINDOWS  # noqa: E402

from .breakdown import GROUPS  # noqa: E402
from .protocol import HEADLINE_WINDOW  # noqa: E402


def _avails(results: dict) -> list[str]:
    return sorted(results["availability"], key=float)


def f1_by_window(results: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    minutes = 10 * np.arange(1, WINDOWS + 1)
    for p in _avails(results):
        run = results["availability"][p]
        ax.plot(minutes, run["macro"]["f1"], marker="o", label=f"macro, {p} % labels")
        if len(results["availability"]) == 1:
            for h, s in run["households"].items():
                ax.plot(minutes, s["f1"], ls="--", alpha=0.7, label=f"household {h}")
    ax.set(xlabel="prediction window (minutes)", ylabel="F1", ylim=(0, 1), xticks=minutes,
           title=f"{results['model']}: F1 against window length")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def f1_by_availability(results: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    ps = _avails(results)
    x = [float(p) for p in ps]
    w = HEADLINE_WINDOW - 1
    ax.plot(x, [results["availability"][p]["macro"]["f1"][w] for p in ps], marker="o", lw=2, label="macro")
    for h in results["availability"][ps[0]]["households"]:
        ax.plot(x, [results["availability"][p]["households"][h]["f1"][w] for p in ps], ls="--", marker=".",
                alpha=0.7, label=f"household {h}")
    ax.set(xlabel="activity label availability (%)", ylabel=f"F1 ({10 * HEADLINE_WINDOW}-minute window)",
           ylim=(0, 1), xticks=x, title=f"{results['model']}: F1 against activity availability")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def f1_by_group(results: dict, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(6, 4))
    ps = _avails(results)
    groups = [g for g in GROUPS if g != "never_moved"]
    width = 0.8 / len(ps)
    for i, p in enumerate(ps):
        g = results["availability"][p]["macro"].get("groups", {})
        vals = [g.get(name, {}).get("f1", [0] * WINDOWS)[HEADLINE_WINDOW - 1] for name in groups]
        ax.bar(np.arange(len(groups)) + i * width, vals, width, label=f"{p} % labels")
    ax.set_xticks(np.arange(len(groups)) + width * (len(ps) - 1) / 2, [f"{g}" for g in groups])
    ax.set(ylabel=f"F1 ({10 * HEADLINE_WINDOW}-minute window, macro)", ylim=(0, 1),
           title=f"{results['model']}: F1 by activity consistency")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def all_figures(results: dict, out: Path) -> list[Path]:
    out = Path(out)
    paths = [f1_by_window(results, out / "f1_by_window.png"), f1_by_group(results, out / "f1_by_consistency.png")]
    if len(results["availability"]) > 1:
        paths.append(f1_by_availability(results, out / "f1_by_availability.png"))
    return paths
