"""Parameter validation: one clear error naming field, value and allowed range."""
import math

import pytest

from drillcosim.fmus.bha_ast.params import BHAParams
from drillcosim.fmus.bitrock.params import BitParams, BitRockParams, RockLayer
from drillcosim.fmus.common.validation import ParameterError, check_range
from drillcosim.fmus.drillpipe.params import DrillPipeParams


def test_check_range_message_names_field_value_range():
    with pytest.raises(ParameterError, match=r"L = -1.0 is outside the allowed range \(0, inf\]"):
        check_range("L", -1.0, 0.0, None, lo_open=True)
    with pytest.raises(ParameterError, match="nan"):
        check_range("L", math.nan, 0.0)
    assert check_range("H", math.inf, 0.0, allow_inf=True) == math.inf


@pytest.mark.parametrize("cls, field, value", [
    (DrillPipeParams, "L", 0.0),
    (DrillPipeParams, "rho", -1.0),
    (BHAParams, "K_b", 0.0),
    (BHAParams, "beta", math.pi / 2),
    (BitParams, "a", -0.1),
    (RockLayer, "epsilon", 0.0),
])
def test_out_of_range_field_is_named(cls, field, value):
    with pytest.raises(ParameterError, match=rf"{cls.__name__}\.{field} = "):
        cls(**{field: value})


def test_inner_radius_must_be_below_outer():
    with pytest.raises(ParameterError, match="r_pi"):
        DrillPipeParams(r_pi=0.07)


def test_choice_field():
    with pytest.raises(ParameterError, match=r"BHAParams\.model = 'XYZ' is not allowed"):
        BHAParams(model="XYZ")


def test_layer_thinner_than_bit_is_rejected():
    with pytest.raises(ParameterError, match=r"layers\[0\]\.thickness = 0.1 m is thinner than the bit"):
        BitRockParams(bit=BitParams(b=0.222), layers=(RockLayer(thickness=0.1), RockLayer()))


def test_describe_lists_source_of_every_field():
    rows = BHAParams.describe()
    assert {r["field"] for r in rows} >= {"M_a", "K_b", "beta"}
    assert all(r["source"] for r in rows)
