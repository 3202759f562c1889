"""Time-response plots in the layout of Figs. 5.7-5.9 and 5.13 (one panel per model)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# (file stem, title, [(column, label, scale, colour)], y label, draw the window mean)
FIGURES = (
    ("fig5_7_axial_velocity", "Axial bit velocity (Fig. 5.7)",
     [("V_b", "$V_b$", 1e3, "tab:blue")], "$V_b$ [mm/s]", True),
    ("fig5_8_angular_velocity", "Angular bit velocity (Fig. 5.8)",
     [("Omega_b", r"$\Omega_b$", 60 / (2 * np.pi), "tab:blue")], r"$\Omega_b$ [rpm]", True),
    ("fig5_9_contact_force", "Wear-flat contact force (Fig. 5.9)",
     [("W_f", "$W_f$", 1e-3, "tab:blue")], "$W_f$ [kN]", True),
    ("fig5_13_torques", "Torque on bit and on interface (Fig. 5.13)",
     [("T_b", "$T_b$", 1e-3, "tab:blue"), ("T_L", "$T_L$", 1e-3, "tab:red")], "torque [kNm]", False),
)


def plot_runs(runs: dict, out_dir: Path, t_start: float, t_span: float | None = None) -> list[Path]:
    """Write one PNG per figure, a panel per run (label -> DataFrame with column 't').

    Only t >= t_start is drawn (the steady-state window), at most ``t_span`` seconds of it;
    dashed lines are the window means, as in the thesis's figures.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, title, series, ylabel, with_mean in FIGURES:
        fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.6 * len(runs)), sharex=True,
                                 squeeze=False)
        for ax, (label, df) in zip(axes[:, 0], runs.items()):
            t = df["t"].to_numpy()
            m = t >= t_start
            if t_span is not None:
                m &= t <= t_start + t_span
            for col, name, scale, colour in series:
                y = df[col].to_numpy() * scale
                ax.plot(t[m], y[m], color=colour, lw=0.9, label=name)
                if with_mean:
                    ax.axhline(y[t >= t_start].mean(), color="k", ls="--", lw=0.9,
                               label="mean")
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
