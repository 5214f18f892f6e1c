"""What the embedded houses are made of: room types (with the real Matterport3D region labels),
the words instructions use for them, and the objects each room type holds.

The 31 region labels are the generic category list of Matterport3D's `region_label.txt`,
kept in the same order so that generated `house_panos_gt.json` indices mean the same thing
as the real ones. Object names use the REVERIE convention of joining words with '#'.
"""

from __future__ import annotations

from dataclasses import dataclass

# Line i of regions/region_label.txt is the label of room index i (same text, same order).
REGION_LABELS: tuple[str, ...] = (
    "a,bathroom",
    "b,bedroom",
    "c,closet",
    "d,dining room",
    "e,entryway/foyer/lobby",
    "f,familyroom/family room",
    "g,garage",
    "h,hallway",
    "i,library",
    "j,laundryroom/mudroom/laundry room",
    "k,kitchen",
    "l,living room",
    "m,meetingroom/conferenceroom/meeting room/conference room",
    "n,lounge",
    "o,office",
    "p,porch/terrace/deck/driveway",
    "r,rec/game",
    "s,stairs",
    "t,toilet",
    "u,utilityroom/toolroom/utility room/tool room",
    "v,tv",
    "w,workout/gym/exercise",
    "x,outdoor",
    "y,balcony",
    "z,other room",
    "B,bar",
    "C,classroom",
    "D,dining booth",
    "S,spa/sauna",
    "Z,junk",
    "-,no-label",
)
NO_LABEL = len(REGION_LABELS) - 1


@dataclass(frozen=True)
class ObjectKind:
    """An object type: REVERIE-style name, box size (width along the wall, depth, height, in
    metres) and where it goes: "wall" (on the floor, back to a wall), "centre" (free standing),
    "mounted" (on a wall at `base` metres), "ceiling"."""

    name: str
    size: tuple[float, float, float]
    placement: str
    base: float = 0.0


def _k(name: str, w: float, d: float, h: float, placement: str = "wall", base: float = 0.0):
    return ObjectKind(name, (w, d, h), placement, base)


@dataclass(frozen=True)
class RoomKind:
    """A room type: its region label, the phrases instructions use for it, its size range
    (metres along the corridor) and the objects it holds (`required` always, `optional`
    sampled)."""

    key: str
    label: str
    words: tuple[str, ...]
    width: tuple[float, float]
    required: tuple[ObjectKind, ...]
    optional: tuple[ObjectKind, ...]


def _label(letter_name: str) -> str:
    if letter_name not in REGION_LABELS:
        raise KeyError(f"unknown region label {letter_name!r}")
    return letter_name


PICTURE = _k("picture", 0.8, 0.05, 0.6, "mounted", 1.3)
WINDOW = _k("window", 1.2, 0.1, 1.2, "mounted", 0.9)
LIGHT = _k("light", 0.4, 0.4, 0.2, "ceiling", 2.5)
PLANT = _k("plant", 0.5, 0.5, 1.0)
CHAIR = _k("chair", 0.5, 0.5, 0.9, "centre")
LAMP = _k("lamp", 0.4, 0.4, 1.5)
MIRROR = _k("mirror", 0.7, 0.05, 1.0, "mounted", 1.0)
SINK = _k("sink", 0.7, 0.5, 0.9)
TOWEL = _k("towel", 0.5, 0.1, 0.8, "mounted", 0.8)
SHELF = _k("shelf", 1.0, 0.4, 1.6)

GENERIC_OBJECTS: tuple[ObjectKind, ...] = (
    PICTURE,
    WINDOW,
    LIGHT,
    PLANT,
    _k("vase", 0.3, 0.3, 0.5),
    _k("painting", 1.0, 0.05, 0.8, "mounted", 1.2),
    _k("cabinet", 1.0, 0.5, 1.0),
    _k("light#switch", 0.1, 0.05, 0.15, "mounted", 1.1),
)

ROOM_KINDS: dict[str, RoomKind] = {
    room.key: room
    for room in (
        RoomKind("bathroom", _label("a,bathroom"), ("bathroom",), (2.8, 4.0),
                 (_k("toilet", 0.5, 0.7, 0.8), _k("bathtub", 1.7, 0.8, 0.6), SINK, MIRROR),
                 (TOWEL, _k("bath#cabinet", 0.8, 0.4, 0.8), _k("shower#curtain", 1.2, 0.05, 1.8, "mounted", 0.3),
                  _k("toilet#paper", 0.15, 0.15, 0.15, "mounted", 0.7))),
        RoomKind("bedroom", _label("b,bedroom"), ("bedroom",), (3.6, 5.5),
                 (_k("bed", 1.6, 2.0, 0.6), _k("nightstand", 0.5, 0.45, 0.6), LAMP, _k("wardrobe", 1.4, 0.6, 2.0)),
                 (_k("dresser", 1.2, 0.5, 0.9), MIRROR, CHAIR, _k("pillow", 0.6, 0.4, 0.2, "centre"),
                  _k("desk", 1.2, 0.6, 0.75))),
        RoomKind("closet", _label("c,closet"), ("closet",), (2.0, 2.8),
                 (_k("clothes", 1.2, 0.5, 1.5), SHELF),
                 (_k("clothes#hanger#rod", 1.4, 0.1, 0.1, "mounted", 1.7), _k("shoe#shelves", 0.9, 0.35, 1.0))),
        RoomKind("dining", _label("d,dining room"), ("dining room",), (3.8, 5.5),
                 (_k("dining#table", 1.8, 1.0, 0.75, "centre"), _k("dining#chair", 0.5, 0.5, 0.95, "centre")),
                 (_k("chandelier", 0.8, 0.8, 0.6, "ceiling", 2.0), _k("sideboard", 1.6, 0.5, 0.9), PLANT,
                  _k("bowl#of#fruit", 0.3, 0.3, 0.2, "centre", 0.75))),
        RoomKind("entryway", _label("e,entryway/foyer/lobby"), ("entryway", "foyer", "entrance hall"), (3.0, 4.5),
                 (_k("front#door", 1.0, 0.1, 2.1, "mounted", 0.0), _k("coat#rack", 0.5, 0.5, 1.8)),
                 (_k("bench", 1.2, 0.4, 0.45), MIRROR, _k("rug", 1.5, 1.0, 0.02, "centre"), _k("umbrella#stand", 0.3, 0.3, 0.6))),
        RoomKind("family", _label("f,familyroom/family room"), ("family room",), (4.0, 6.0),
                 (_k("sofa", 2.1, 0.9, 0.85), _k("fireplace", 1.5, 0.5, 1.2)),
                 (_k("armchair", 0.9, 0.9, 0.9, "centre"), _k("bookshelf", 1.2, 0.4, 2.0),
                  _k("coffee#table", 1.1, 0.6, 0.45, "centre"), _k("piano", 1.5, 0.6, 1.2))),
        RoomKind("garage", _label("g,garage"), ("garage",), (5.0, 6.0),
                 (_k("car", 1.8, 4.2, 1.5, "centre"), _k("garage#door", 2.6, 0.1, 2.2, "mounted", 0.0)),
                 (_k("workbench", 1.8, 0.7, 0.9), _k("shelves", 1.5, 0.5, 1.9), _k("bicycle", 1.7, 0.5, 1.0))),
        RoomKind("library", _label("i,library"), ("library", "reading room"), (3.8, 5.0),
                 (_k("bookshelf", 1.2, 0.4, 2.0), _k("reading#chair", 0.8, 0.8, 1.0, "centre")),
                 (_k("desk", 1.4, 0.7, 0.75), _k("globe", 0.4, 0.4, 1.0, "centre"), LAMP)),
        RoomKind("laundry", _label("j,laundryroom/mudroom/laundry room"), ("laundry room",), (2.5, 3.5),
                 (_k("washing#machine", 0.6, 0.6, 0.85), _k("dryer", 0.6, 0.6, 0.85)),
                 (_k("laundry#basket", 0.5, 0.4, 0.5), SINK, SHELF, _k("ironing#board", 1.2, 0.3, 0.9))),
        RoomKind("kitchen", _label("k,kitchen"), ("kitchen",), (3.8, 5.5),
                 (_k("stove", 0.75, 0.6, 0.9), _k("fridge", 0.8, 0.7, 1.8), SINK, _k("counter", 2.0, 0.6, 0.9)),
                 (_k("kitchen#island", 1.8, 0.9, 0.9, "centre"), _k("microwave", 0.5, 0.4, 0.3, "mounted", 1.4),
                  _k("kitchen#cabinet", 1.6, 0.35, 0.7, "mounted", 1.5), _k("bar#stool", 0.4, 0.4, 0.75, "centre"))),
        RoomKind("living", _label("l,living room"), ("living room",), (4.5, 6.0),
                 (_k("sofa", 2.2, 0.9, 0.85), _k("tv", 1.3, 0.1, 0.8, "mounted", 0.9),
                  _k("coffee#table", 1.1, 0.6, 0.45, "centre")),
                 (_k("armchair", 0.9, 0.9, 0.9, "centre"), _k("fireplace", 1.5, 0.5, 1.2), PLANT,
                  _k("rug", 2.0, 1.4, 0.02, "centre"), _k("side#table", 0.5, 0.5, 0.55))),
        RoomKind("lounge", _label("n,lounge"), ("lounge", "sitting room"), (3.8, 5.0),
                 (_k("couch", 2.0, 0.9, 0.85), _k("armchair", 0.9, 0.9, 0.9, "centre")),
                 (_k("side#table", 0.5, 0.5, 0.55), LAMP, _k("ottoman", 0.6, 0.6, 0.4, "centre"))),
        RoomKind("office", _label("o,office"), ("office", "study"), (3.2, 4.5),
                 (_k("desk", 1.4, 0.7, 0.75), _k("office#chair", 0.6, 0.6, 1.0, "centre")),
                 (_k("computer", 0.5, 0.2, 0.4, "mounted", 0.75), _k("bookshelf", 1.0, 0.4, 2.0),
                  _k("printer", 0.5, 0.4, 0.3), _k("filing#cabinet", 0.5, 0.6, 1.2))),
        RoomKind("porch", _label("p,porch/terrace/deck/driveway"), ("porch", "patio", "deck"), (4.0, 6.0),
                 (_k("railing", 3.0, 0.1, 1.0, "mounted", 0.0), _k("outdoor#chair", 0.6, 0.6, 0.9, "centre")),
                 (_k("plant#pot", 0.5, 0.5, 0.8), _k("patio#table", 1.0, 1.0, 0.75, "centre"),
                  _k("grill", 0.8, 0.6, 1.1))),
        RoomKind("rec", _label("r,rec/game"), ("game room",), (4.5, 6.0),
                 (_k("pool#table", 2.4, 1.4, 0.8, "centre"), _k("dartboard", 0.5, 0.05, 0.5, "mounted", 1.5)),
                 (_k("arcade#machine", 0.7, 0.8, 1.8), _k("couch", 2.0, 0.9, 0.85), _k("foosball#table", 1.4, 0.8, 0.9, "centre"))),
        RoomKind("stairs", _label("s,stairs"), ("stairs", "staircase"), (3.0, 3.0),
                 (_k("stair#railing", 0.1, 4.0, 1.0, "centre"),),
                 (PICTURE, WINDOW)),
        RoomKind("toilet", _label("t,toilet"), ("toilet", "half bath", "powder room"), (2.0, 2.6),
                 (_k("toilet", 0.5, 0.7, 0.8), SINK),
                 (MIRROR, TOWEL, _k("trash#can", 0.3, 0.3, 0.4))),
        RoomKind("utility", _label("u,utilityroom/toolroom/utility room/tool room"), ("utility room",), (2.5, 3.5),
                 (_k("water#heater", 0.6, 0.6, 1.5), _k("shelves", 1.5, 0.5, 1.9)),
                 (_k("boxes", 0.8, 0.6, 0.6), _k("vacuum#cleaner", 0.4, 0.4, 1.0))),
        RoomKind("tv", _label("v,tv"), ("tv room", "media room"), (3.8, 5.0),
                 (_k("tv", 1.5, 0.1, 0.9, "mounted", 0.9), _k("couch", 2.0, 0.9, 0.85)),
                 (_k("speaker", 0.3, 0.3, 1.0), _k("ottoman", 0.6, 0.6, 0.4, "centre"), _k("beanbag", 0.8, 0.8, 0.6, "centre"))),
        RoomKind("workout", _label("w,workout/gym/exercise"), ("gym", "workout room", "exercise room"), (3.8, 5.0),
                 (_k("treadmill", 0.8, 1.8, 1.4, "centre"), _k("weight#bench", 0.5, 1.3, 0.5, "centre")),
                 (_k("exercise#bike", 0.6, 1.2, 1.2, "centre"), MIRROR, _k("yoga#mat", 0.6, 1.8, 0.02, "centre"))),
        RoomKind("balcony", _label("y,balcony"), ("balcony",), (3.0, 4.5),
                 (_k("railing", 3.0, 0.1, 1.0, "mounted", 0.0),),
                 (_k("plant#pot", 0.5, 0.5, 0.8), CHAIR, _k("small#table", 0.6, 0.6, 0.7, "centre"))),
        RoomKind("spa", _label("S,spa/sauna"), ("sauna", "spa"), (3.0, 4.0),
                 (_k("hot#tub", 2.0, 2.0, 0.9, "centre"), _k("bench", 1.5, 0.5, 0.45)),
                 (TOWEL, _k("shower#wall", 1.2, 0.05, 2.0, "mounted", 0.0))),
        RoomKind("bar", _label("B,bar"), ("bar",), (3.5, 5.0),
                 (_k("bar#counter", 2.5, 0.6, 1.1), _k("bar#stool", 0.4, 0.4, 0.75, "centre")),
                 (_k("wine#rack", 1.0, 0.4, 1.8), _k("bottle", 0.1, 0.1, 0.3, "mounted", 1.1))),
        RoomKind("hallway", _label("h,hallway"), ("hallway", "hall", "corridor"), (0.0, 0.0),
                 (PICTURE,),
                 (PLANT, _k("door", 0.9, 0.05, 2.0, "mounted", 0.0), _k("bench", 1.2, 0.4, 0.45),
                  _k("console#table", 1.2, 0.4, 0.8), _k("rug", 2.0, 0.8, 0.02, "centre"))),
    )
}

# Which rooms each storey draws from: the ground floor has the day rooms (kitchen and living
# room always), upper floors the night rooms (a bedroom and a bathroom always).
GROUND_REQUIRED = ("kitchen", "living")
GROUND_POOL = ("dining", "family", "toilet", "office", "laundry", "garage", "tv", "library",
               "bar", "rec", "utility", "lounge", "dining", "family", "toilet")
UPPER_REQUIRED = ("bedroom", "bathroom")
UPPER_POOL = ("bedroom", "bedroom", "bathroom", "closet", "office", "workout", "lounge", "spa",
              "tv", "library", "closet", "bedroom", "toilet", "rec")
# The room at the far (west) end of a storey: the entryway (with a porch outside) downstairs.
END_ROOMS_UPPER = ("balcony", "bedroom", "lounge", "workout")


def display_name(object_name: str) -> str:
    """How an instruction says an object name ('coffee#table' -> 'coffee table')."""
    return object_name.replace("#", " ")
