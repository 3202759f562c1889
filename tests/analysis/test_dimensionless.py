"""Tables 2.1 and B.1 reproduced from the SI presets (docs/parameters.md, chapters 2 and 4)."""
from decimal import Decimal

import pytest

from drillcosim.analysis.dimensionless import table_2_1, table_b_1
from drillcosim.presets import chapter2, chapter4

# The thesis's printed values (as printed, so the number of digits is the tolerance).
TABLE_2_1 = {"L_star": "7.13e-4", "t_star": "0.45", "m_star": "0.92", "iota": "0.86",
             "gamma": "6.43e-3", "gamma_phi1": "2.05e-4", "gamma_phi2": "7.39e-6", "psi": "37.5",
             "chi": "0.96", "lambda": "16.15", "beta": "0.81", "kappa": "0.56", "nu": "50.64",
             "eta_b": "2.06", "gamma_b": "0.45"}
TABLE_B_1 = {"L_star": "0.82e-3", "t_star": "0.45", "gamma": "6.4e-3", "gamma_phi": "2.13e-4",
             "m_star": "0.92", "iota": "0.86", "gamma_phi1": "2.05e-4", "gamma_phi2": "7.39e-6",
             "kappa": "0.56", "nu": "44.31", "eta_b": "2.06", "gamma_b": "0.45",
             "psi_bar": "31.83", "beta_nom": "0.64"}


def last_digit(printed: str) -> float:
    """One unit in the last printed digit.

    The tolerance of "reproduced to the printed digits": the thesis's printed values are
    rounded or truncated (gamma_phi1 = 2.0551e-4 is printed 2.05e-4, i.e. truncated), so a
    computed value within one unit of the last digit reproduces the print.
    """
    return 10.0 ** Decimal(printed).as_tuple().exponent


def off_by(value: float, printed: str) -> float:
    """|value - printed| in units of the last printed digit (<= 1: reproduced)."""
    return abs(value - float(printed)) / last_digit(printed)


# Not reproducible to the printed digit from the thesis's SI values:
# - nu (Tables 2.1 and B.1): alpha kappa / L* = 50.628 and 44.300 with alpha = r_sp tan(45 deg)
#   = 0.0640 m; the printed 50.64 and 44.31 are both 2.3e-4 (relative) higher, the same factor
#   in both tables, i.e. the thesis's alpha kappa is 2.3e-4 larger than Table B.3's; below
#   the precision of the printed inputs (r_sp = 0.064, iota = 0.86).
# - psi_bar (Table B.1): b = 22.2 mm gives 31.95 (and beta_nom = 0.634, within the last
#   digit of 0.64).  psi_bar = 31.83 needs a_z = 0.212 (b = 22.9 mm); rounding beta_nom to
#   0.64 would need a_z >= 0.25, where psi_bar <= 31.6: with a parabolic bit the two
#   printed values pull a_z apart.  Checked here against an explicit relative bound.
KNOWN_OFF = {("2.1", "nu"): 2.3e-4 * 1.2, ("B.1", "nu"): 2.3e-4 * 1.2,
             ("B.1", "psi_bar"): 0.004 * 1.2}


@pytest.mark.parametrize("table, computed, printed", [
    ("2.1", table_2_1(chapter2()), TABLE_2_1), ("B.1", table_b_1(chapter4()), TABLE_B_1)])
def test_table_reproduced(table, computed, printed):
    for key, p in printed.items():
        value = computed[key]
        if (table, key) in KNOWN_OFF:
            assert abs(value / float(p) - 1.0) <= KNOWN_OFF[(table, key)], (key, value, p)
            assert off_by(value, p) > 1.0, f"{key} now reproduces; drop it from KNOWN_OFF"
        else:
            assert off_by(value, p) <= 1.0, f"Table {table} {key}: {value:.6g} vs printed {p}"


def test_groups_follow_the_parameters():
    """A group is a function of the preset, not a constant: doubling C_p halves L*."""
    import dataclasses
    s = chapter2()
    s2 = dataclasses.replace(s, pipe=dataclasses.replace(s.pipe, C_p=2 * s.pipe.C_p))
    assert table_2_1(s2)["L_star"] == pytest.approx(2 * table_2_1(s)["L_star"], rel=1e-14)
    assert table_2_1(s2)["t_star"] == pytest.approx(table_2_1(s)["t_star"] / 2 ** 0.5, rel=1e-14)
