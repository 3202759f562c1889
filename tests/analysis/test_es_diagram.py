"""Chapter-3 figures: files written, and the data obey the E-S diagram's physics."""
import numpy as np
import pandas as pd
import pytest

from drillcosim.app.cli import main
from drillcosim.analysis.es_diagram import W_LEVELS, W_RANGE, chapter3_data, soft_to_hard, \
    write_chapter3_figures

STEMS = ("fig3_9_es_surface", "fig3_10_friction_lines", "fig3_11_constant_weight",
         "fig3_12_efficiency", "fig3_13_profiles")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("es")
    return out, write_chapter3_figures(out / "figs")


def test_png_and_csv_for_each_figure(written):
    out, paths = written
    assert sorted(p.name for p in paths) == sorted(f"{s}.{x}" for s in STEMS for x in ("png", "csv"))
    for p in paths:
        assert p.parent == out / "figs"
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == PNG_MAGIC
        else:
            assert len(pd.read_csv(p)) > 0


def test_csv_data_are_physical(written):
    out, _ = written
    surface = pd.read_csv(out / "figs" / "fig3_9_es_surface.csv")
    tr = soft_to_hard()
    assert surface["W"].min() == W_RANGE[0] and surface["W"].max() == W_RANGE[1]
    assert np.all(surface["W"] > tr.wear_flat_force(surface["u"]))
    assert np.all(surface["d"] > 0.0)
    assert np.all((surface["eta"] > 0.0) & (surface["eta"] <= 1.0))
    assert np.all(surface["E"] >= surface["E_cp"])
    # eta = E_cp / E as written (CSV keeps 17 significant digits: round-trip exact to 1 ulp)
    np.testing.assert_allclose(surface["eta"], surface["E_cp"] / surface["E"], rtol=1e-15)
    # soft to hard at constant W: efficiency falls with u (Fig. 3.12)
    for _, g in surface.groupby("W"):
        assert np.all(np.diff(g.sort_values("u")["eta"].to_numpy()) < 0.0)


def test_friction_lines_start_at_cutting_point_with_slope_mu_xi():
    lines = chapter3_data()["fig3_10_friction_lines"]
    tr = soft_to_hard()
    for u, g in lines.groupby("u"):
        assert g["E"].iloc[0] == pytest.approx(g["E_cp"].iloc[0], rel=1e-14)
        if u in (0.0, tr.profile.u_max):  # homogeneous ends: slope mu xi of that layer
            mu = tr.upper.mu if u == 0.0 else tr.lower.mu
            slope = np.polyfit(g["S"], g["E"], 1)[0]
            assert slope == pytest.approx(mu * tr.profile.xi, rel=1e-12)


def test_profiles_figure_compares_both_bits():
    df = chapter3_data()["fig3_13_profiles"]
    assert set(df["profile"]) == {"parabolic", "linear"}
    assert set(df["W"]) == set(W_LEVELS)


def test_cli_es_diagram(tmp_path, capsys):
    assert main(["es-diagram", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.split()
    assert len(printed) == 2 * len(STEMS)
    assert all((tmp_path / f"{s}.png").exists() for s in STEMS)
