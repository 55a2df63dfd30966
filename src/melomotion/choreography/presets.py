"""Mapping presets: the parameters that turn an Analysis into motion.

``thesis`` reproduces Sunardi (2010) exactly (Free mode, section 5.3.3): displacement in units of
``maxrange`` (1400 ASC16 counts) becomes ``maxrange_deg`` (60 degrees, the thesis's "1400 ~ 60
degrees"), joints with both directions alternate +/- (first event adds), positive/negative joints
only add/subtract, everything clamped to the joint limits (the thesis's 1000..2660 counts on the
AL5A). ``expressive`` (the default) is described in :mod:`melomotion.choreography.expressive`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ..errors import InputError


@dataclass(frozen=True, slots=True)
class ThesisPreset:
    name: str = "thesis"
    maxrange_deg: float = 60.0  # 1400 ASC16 counts
    first_sign: int = +1  # the first event adds its displacement on "both" joints

    def to_dict(self) -> dict:
        return asdict(self)


def _presets():
    from .expressive import ExpressivePreset

    return {"expressive": ExpressivePreset(), "thesis": ThesisPreset()}


PRESETS = ("expressive", "thesis")
DEFAULT_PRESET = "expressive"


def get_preset(name: str):
    try:
        return _presets()[name]
    except KeyError:
        raise InputError(
            None, f"unknown preset {name!r}; available: {', '.join(PRESETS)}"
        ) from None
