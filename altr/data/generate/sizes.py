"""Size presets of the embedded world (a name -> preset registry)."""

from __future__ import annotations

from dataclasses import dataclass

from altr.data.generate.layout import LayoutSpec


@dataclass(frozen=True)
class WorldSize:
    """How many houses and paths a generated world has. Train houses carry train, val_seen
    and augmented paths; val_unseen and test each get their own held-out houses."""

    name: str
    train_houses: int
    val_unseen_houses: int
    test_houses: int
    train_paths: int
    val_seen_paths: int
    val_unseen_paths: int
    test_paths: int
    aug_paths: int
    layout: LayoutSpec


SIZES: dict[str, WorldSize] = {
    size.name: size
    for size in (
        # Used by the tests: generates in a few seconds.
        WorldSize("smoke", 4, 1, 1, 150, 24, 40, 40, 150, LayoutSpec(floors=(2,), rooms_per_side=(2, 3))),
        # The main job's world.
        WorldSize("default", 20, 4, 4, 1500, 120, 300, 300, 3000, LayoutSpec(floors=(2, 3), rooms_per_side=(2, 3))),
        # R2R's counts: 61 / 11 / 18 houses; 4,675 / 340 / 783 / 1,391 paths.
        WorldSize("large", 61, 11, 18, 4675, 340, 783, 1391, 14000, LayoutSpec(floors=(2, 3), rooms_per_side=(2, 4))),
    )
}


def get_size(name: str) -> WorldSize:
    try:
        return SIZES[name]
    except KeyError:
        raise ValueError(f"unknown world size {name!r}; choose one of {sorted(SIZES)}") from None
