"""Figures (optional extra ``segrocket[plot]``): Fig. 3, Fig. 4 and the robustness study."""

from __future__ import annotations

from pathlib import Path

__all__ = ["plot_step_responses", "plot_chains", "plot_robustness", "save"]


def _pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("figures need matplotlib: pip install 'segrocket[plot]'") from exc
    return plt


def plot_step_responses(responses, outputs=None, *, t_max=None):
    """Fig. 4: one panel per pair, the step responses of every segment attitude.

    Parameters
    ----------
    responses : mapping of label -> StepResponse
    outputs : sequence of str, optional
        Default: the ``alpha*`` outputs.
    t_max : float, optional
        Time axis limit (default 10 s, or the simulated time if shorter).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(responses), figsize=(4.2 * len(responses), 3.4), sharey=True,
                             squeeze=False)
    for ax, (label, resp) in zip(axes[0], responses.items()):
        names = outputs or [n for n in resp.y if n.startswith("alpha")]
        for name in names:
            style = "-" if name == resp.sensor else "--"
            ax.plot(resp.t, resp.y[name], style, lw=1.4,
                    label=name + (" (sensor)" if name == resp.sensor else ""))
        ax.axhline(resp.reference, color="0.6", lw=0.8)
        ax.set_xlim(0, min(t_max or 10.0, resp.t[-1]))
        ax.set_title(label)
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("attitude / reference")
    fig.suptitle("WBC step responses (paper Fig. 4)")
    fig.tight_layout()
    return fig


def plot_chains(chains):
    """Fig. 3: each equivalent chain drawn as masses (area ~ mass) joined by springs."""
    import numpy as np
    plt = _pyplot()
    fig, axes = plt.subplots(len(chains), 1, figsize=(7.5, 1.6 * len(chains)), squeeze=False)
    for ax, (label, chain) in zip(axes[:, 0], chains.items()):
        n = chain.n
        x = np.arange(n) * 2.0
        rel = chain.masses / chain.masses.max()
        for i in range(n - 1):  # zig-zag springs
            xs = np.linspace(x[i] + 0.35, x[i + 1] - 0.35, 13)
            ys = np.where(np.arange(13) % 2 == 0, 0.0, 0.12) * np.r_[0, np.ones(11), 0]
            ax.plot(xs, ys - 0.06 * (np.arange(13) % 2 == 1), color="0.3", lw=1)
            ax.text((x[i] + x[i + 1]) / 2, 0.32, f"k{i + 1} = {chain.springs[i]:.4g}",
                    ha="center", fontsize=8)
        for i in range(n):
            size = 0.25 + 0.3 * np.sqrt(rel[i])
            ax.add_patch(plt.Rectangle((x[i] - size / 2, -size / 2), size, size, color="C0"))
            ax.text(x[i], -0.65, f"m{i + 1} = {chain.masses[i]:.4g}", ha="center", fontsize=8)
        ax.annotate("", xy=(x[0] - 0.45, 0), xytext=(x[0] - 1.3, 0),
                    arrowprops={"arrowstyle": "->", "color": "C3"})
        ax.text(x[0] - 1.3, 0.15, "f, sensor x1", fontsize=8, color="C3")
        ax.set_xlim(-1.6, x[-1] + 0.8)
        ax.set_ylim(-0.9, 0.6)
        ax.set_title(label, fontsize=10, loc="left")
        ax.axis("off")
    fig.suptitle("Equivalent mass-spring chains (paper Fig. 3)")
    fig.tight_layout()
    return fig


def plot_robustness(study):
    """Settling time vs sensor delay and vs stiffness error, for the sensor and the far segment."""
    plt = _pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.4))
    a.plot(study.delays * 1e3, study.delay_sensor, "o-", label=f"{study.output} (sensor)")
    a.plot(study.delays * 1e3, study.delay_far, "s--", label=f"{study.far} (far)")
    a.set_xlabel("sensor delay [ms]")
    b.plot(study.stiffness_errors * 100, study.stiffness_sensor, "o-", label=f"{study.output} (sensor)")
    b.plot(study.stiffness_errors * 100, study.stiffness_far, "s--", label=f"{study.far} (far)")
    b.set_xlabel("plant stiffness error [%]")
    for ax in (a, b):
        ax.set_ylabel("2 % settling time [s]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Robustness of WBC for ({study.input}, {study.output}); missing points: unstable")
    fig.tight_layout()
    return fig


def save(fig, path, dpi=120) -> Path:
    """Save a figure as PNG (creating the folder) and close it; returns the path."""
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
