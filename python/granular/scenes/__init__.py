"""Scenes: geometry + material + walls + operating point, solved."""

from granular.scenes.flat_bottom_silo import FlatBottomSilo
from granular.scenes.inclined_chute import InclinedChute
from granular.scenes.moving_bed import MovingBed
from granular.scenes.profiles import shear_band_width
from granular.scenes.shear_cell import ShearCellProfile
from granular.scenes.silo import Silo
from granular.scenes.silo_discharge import SiloDischarge
from granular.scenes.vertical_chute import VerticalChute
from granular.scenes.vertical_chute_2d import VerticalChute2D

__all__ = [
    "VerticalChute",
    "InclinedChute",
    "ShearCellProfile",
    "MovingBed",
    "Silo",
    "FlatBottomSilo",
    "SiloDischarge",
    "VerticalChute2D",
    "shear_band_width",
]
