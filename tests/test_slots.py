"""The output slot layouts: declared once, numbered contiguously, the old numbers kept."""

from __future__ import annotations

import pytest

from rollover.models import full_car as FC
from rollover.models import separated as SEP
from rollover.runtime.slots import WHEELS, SlotLayout

# the hand-numbered slots the layouts replaced (cached kernels and replay fixtures read them)
FULL_CAR_SLOTS = {
    "AUX_FZ": 0,
    "AUX_FX": 4,
    "AUX_FY": 8,
    "AUX_SLIP_RATIO": 12,
    "AUX_SLIP_ANGLE": 16,
    "AUX_STEER": 20,
    "AUX_STEER_FL": 21,
    "AUX_STEER_FR": 22,
    "AUX_AX": 23,
    "AUX_AY": 24,
    "AUX_AX_BODY": 25,
    "AUX_AY_BODY": 26,
    "AUX_AZ_BODY": 27,
    "AUX_LTR": 28,
    "AUX_BANK": 29,
    "AUX_GRADE": 30,
    "AUX_CURVATURE": 31,
    "AUX_VX": 32,
    "AUX_VY": 33,
    "AUX_HANDWHEEL": 34,
    "AUX_DRIVE": 35,
    "AUX_BRAKE": 36,
    "AUX_SUSP_DEFL": 37,
    "AUX_TIRE_DEFL": 41,
    "AUX_ROLL_RATE_BODY": 45,
    "AUX_PITCH_RATE_BODY": 46,
    "AUX_YAW_RATE_BODY": 47,
}
SEPARATED_SLOTS = {
    "AUX_FZ_LEFT": 0,
    "AUX_FZ_RIGHT": 1,
    "AUX_FZ_FRONT": 2,
    "AUX_FZ_REAR": 3,
    "AUX_FY_FRONT": 4,
    "AUX_FY_REAR": 5,
    "AUX_FX_FRONT": 6,
    "AUX_FX_REAR": 7,
    "AUX_AX": 8,
    "AUX_AY": 9,
    "AUX_AY_BODY": 10,
    "AUX_LTR": 11,
    "AUX_VX": 12,
    "AUX_VY": 13,
    "AUX_STEER": 14,
    "AUX_HANDWHEEL": 15,
    "AUX_BANK": 16,
    "AUX_GRADE": 17,
    "AUX_CURVATURE": 18,
    "AUX_TIRE_DEFL_LEFT": 19,
    "AUX_TIRE_DEFL_RIGHT": 20,
    "AUX_SLIP_ANGLE_FRONT": 21,
    "AUX_SLIP_ANGLE_REAR": 22,
}


def _constants(module) -> dict[str, int]:
    return {k: v for k, v in vars(module).items() if k.startswith("AUX_") and isinstance(v, int)}


@pytest.mark.parametrize(
    ("module", "old", "n_aux"),
    [(FC, FULL_CAR_SLOTS, 48), (SEP, SEPARATED_SLOTS, 23)],
    ids=["full", "separated"],
)
def test_generated_slots_equal_the_old_numbers(module, old, n_aux):
    """Every AUX_* constant is a plain int equal to its old hand-set number, and N_AUX too."""
    constants = _constants(module)
    assert constants == old
    assert all(type(v) is int for v in constants.values())  # numba folds plain ints
    assert module.N_AUX == n_aux == len(module.AUX_LAYOUT)


@pytest.mark.parametrize("module", [FC, SEP], ids=["full", "separated"])
def test_each_block_has_one_constant_and_the_slots_are_contiguous(module):
    """The constants are the blocks' first slots, one each; the names fill 0..N_AUX-1 once."""
    layout = module.AUX_LAYOUT
    starts = sorted(_constants(module).values())
    assert starts == sorted(layout.offset(b) for b in layout.blocks)
    assert len(set(starts)) == len(starts)
    assert list(module.AUX_NAMES.values()) == list(range(module.N_AUX))
    assert tuple(module.AUX_NAMES) == layout.names
    edges = [layout.offset(b) for b in layout.blocks] + [module.N_AUX]
    assert all(edges[i + 1] - edges[i] == layout.width(b) for i, b in enumerate(layout.blocks))


def test_full_car_names_expand_per_wheel():
    """A wheel block names one slot a corner, FL, FR, RR, RL."""
    assert [FC.AUX_NAMES[f"fz_{w}"] for w in WHEELS] == [0, 1, 2, 3]
    assert FC.AUX_NAMES["tire_defl_rl"] == 44
    assert FC.AUX_NAMES["drive_torque"] == FC.AUX_DRIVE


def test_a_layout_refuses_a_name_twice():
    """Two blocks, or two expanded slots, of one name are an error."""
    with pytest.raises(ValueError, match="twice"):
        SlotLayout("a", "a")
    with pytest.raises(ValueError, match="share"):
        SlotLayout(("a", ("x",)), "a_x")
    with pytest.raises(ValueError, match="no slot"):
        SlotLayout(("a", ()))
