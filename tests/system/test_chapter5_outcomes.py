"""Chapter 5 at the nominal point (H_0 = 56.6 kN, 60 rpm, eps = sigma = 120 MPa, L = 1000 m):
the thesis's qualitative outcomes, reported, not tuned (the defaults were chosen from the
BM response alone: bench/calibrate_chapter5.py).

Thesis (Sec. 5.4.1): both models show axial stick-slip limit cycles; the AST raises the
averaged ROP and the drilling efficiency, lowers the contact force at the bit by about 25%,
and mitigates the torque-on-interface loading (Fig. 5.13).
"""
import pytest

from drillcosim.analysis.operating_point import compare_models, stick_fraction


@pytest.fixture(scope="module")
def nominal():
    return compare_models()


def test_bm_shows_the_axial_stick_slip_limit_cycle(nominal):
    r = nominal["BM"]["result"]
    assert r.ok, r.message
    assert r.metadata["bounce_steps"] == 0 and r.metadata["backward_steps"] == 0
    assert stick_fraction(r) > 0.3


def test_ast_outcomes_at_the_nominal_point(nominal, capsys):
    bm, ast = nominal["BM"]["kpis"], nominal["AST"]["kpis"]
    with capsys.disabled():
        print(f"\nnominal point: ROP BM {bm.rop * 3600:.1f} m/h, AST {ast.rop * 3600:.1f} m/h "
              f"(x{ast.rop / bm.rop:.3f}); efficiency {bm.efficiency:.3f} -> {ast.efficiency:.3f} "
              f"(x{ast.efficiency / bm.efficiency:.3f}); contact-force ratio "
              f"{bm.contact_ratio:.3f} -> {ast.contact_ratio:.3f} "
              f"({ast.contact_ratio / bm.contact_ratio - 1:+.1%}, thesis about -25%); "
              f"TOI ratio {bm.toi_ratio:.3f} -> {ast.toi_ratio:.3f}")
    meta = nominal["AST"]["result"].metadata
    assert meta["bounce_steps"] == 0 and meta["backward_steps"] == 0
    assert ast.rop > bm.rop
    assert ast.efficiency > bm.efficiency
    assert ast.contact_ratio < bm.contact_ratio
    assert ast.toi_ratio < bm.toi_ratio
