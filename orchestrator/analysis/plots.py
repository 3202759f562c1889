"""Time-response plots in the layout of Figs. 5.7-5.9 and 5.13 (one panel per run)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drillcosim.cosim.records import RunResult  # noqa: E402


def _torque_on_bit(v: dict) -> np.ndarray:
    """T_b = T_c + T_f (5.7b): the cutting torque of the law plus the realized wear-flat torque."""
    return v["bitrock.T_c"] + v["bha.T_f"]


# (file stem, title, [(signal, label, scale, colour)], y label, draw the window mean)
FIGURES = (
    ("fig5_7_axial_velocity", "Axial bit velocity (Fig. 5.7)",
     [("bha.V_b", "$V_b$", 1e3, "tab:blue")], "$V_b$ [mm/s]", True),
    ("fig5_8_angular_velocity", "Angular bit velocity (Fig. 5.8)",
     [("bha.Omega_b", r"$\Omega_b$", 60 / (2 * np.pi), "tab:blue")], r"$\Omega_b$ [rpm]", True),
    ("fig5_9_contact_force", "Wear-flat contact force (Fig. 5.9)",
     [("bha.W_f", "$W_f$", 1e-3, "tab:blue")], "$W_f$ [kN]", True),
    ("fig5_13_torques", "Torque on bit and on interface (Fig. 5.13)",
     [(_torque_on_bit, "$T_b$", 1e-3, "tab:blue"), ("pipe.T_L", "$T_L$", 1e-3, "tab:red")],
     "torque [kN m]", False),
)


def _signal(v: dict, key):
    return key(v) if callable(key) else v[key]


def plot_runs(runs: dict[str, RunResult], out_dir: Path, t_start: float,
              t_span: float | None = None) -> list[Path]:
    """Write one PNG per figure with a panel per run (label -> RunResult of chapter 5).

    Only t >= t_start is drawn (the steady-state window), at most ``t_span`` seconds of
    it; dashed lines are the window means, as in the thesis's figures.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, title, series, ylabel, with_mean in FIGURES:
        fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs)), sharex=True,
                                 squeeze=False)
        for ax, (label, run) in zip(axes[:, 0], runs.items()):
            t = run.time
            window = t >= t_start
            shown = window & (t <= t_start + t_span) if t_span is not None else window
            for key, name, scale, colour in series:
                y = _signal(run.values, key) * scale
                ax.plot(t[shown], y[shown], color=colour, lw=0.9, label=name)
                if with_mean:
                    ax.axhline(y[window].mean(), color="k", ls="--", lw=0.9, label="mean")
            ax.set_ylabel(ylabel)
            ax.set_title(label, fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        axes[-1, 0].set_xlabel("t [s]")
        fig.suptitle(title)
        fig.tight_layout()
        path = out_dir / f"{stem}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths
