"""The command line: `drillcosim fmus build` and `drillcosim run SYSTEM`."""
import pandas as pd

from drillcosim.app.cli import main
from drillcosim.systems.chapter5 import system_description, write_system_file
from drillcosim.presets import chapter5


def test_fmus_build_and_run_a_system_file(tmp_path, capsys):
    fmus = tmp_path / "fmus"
    assert main(["fmus", "build", "--out", str(fmus)]) == 0
    path = write_system_file(system_description(chapter5(model="AST"), fmus, 0.2),
                             tmp_path / "ast.toml")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--t-start", "0.1"]) == 0
    assert "ok: 201 rows" in capsys.readouterr().out
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 201 and "bha.V_b" in table.columns
    csv = pd.read_csv(out / "results.csv")
    assert list(csv.columns) == list(table.columns)
    assert sorted(p.name for p in (out / "plots").glob("*.png")) == [
        "fig5_13_torques.png", "fig5_7_axial_velocity.png", "fig5_8_angular_velocity.png",
        "fig5_9_contact_force.png"]


def test_run_reports_a_failed_system_and_keeps_its_rows(tmp_path, capsys):
    fmus = tmp_path / "fmus"
    main(["fmus", "build", "--out", str(fmus)])
    capsys.readouterr()
    data = system_description(chapter5(model="AST"), fmus, 1.0, dV_b=5e-3)
    data["components"]["bha"]["parameters"]["prox_max_iter"] = 1
    path = write_system_file(data, tmp_path / "bad.toml")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 1
    text = capsys.readouterr().out
    assert text.startswith("failed:") and "bha" in text and "prox" in text
    assert 1 < len(pd.read_parquet(out / "results.parquet")) < 1001
