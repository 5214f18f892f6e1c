"""What the embedded houses are made of: room types (with the real Matterport3D region labels),
the words instructions use for them, and the objects each room type holds.

The 31 region labels are the generic category list of Matterport3D's `region_label.txt`,
kept in the same order so that generated `house_panos_gt.json` indices mean the same thing
as the real ones. Object names use the REVERIE convention of joining words with '#'.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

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
CURTAIN = _k("curtain", 1.4, 0.1, 2.0, "mounted", 0.2)
RUG = _k("rug", 2.0, 1.4, 0.02, "centre")
TV = _k("tv", 1.3, 0.1, 0.8, "mounted", 0.9)
BOOKSHELF = _k("bookshelf", 1.2, 0.4, 2.0)
ARMCHAIR = _k("armchair", 0.9, 0.9, 0.9, "centre")
COUCH = _k("couch", 2.0, 0.9, 0.85)
OTTOMAN = _k("ottoman", 0.6, 0.6, 0.4, "centre")
SIDE_TABLE = _k("side#table", 0.5, 0.5, 0.55)
COFFEE_TABLE = _k("coffee#table", 1.1, 0.6, 0.45, "centre")
FIREPLACE = _k("fireplace", 1.5, 0.5, 1.2)
BENCH = _k("bench", 1.2, 0.4, 0.45)
TRASH_CAN = _k("trash#can", 0.3, 0.3, 0.4)
STOOL = _k("stool", 0.4, 0.4, 0.6, "centre")
TABLE = _k("table", 1.0, 0.8, 0.75, "centre")
CEILING_FAN = _k("ceiling#fan", 1.2, 1.2, 0.3, "ceiling", 2.3)
STATUE = _k("statue", 0.5, 0.5, 1.4)
CLOSET_DOOR = _k("closet#door", 0.9, 0.05, 2.0, "mounted", 0.0)
SHOWER = _k("shower", 0.9, 0.9, 2.0)
TOWEL_BAR = _k("towel#bar", 0.6, 0.05, 0.1, "mounted", 1.0)
SOAP = _k("soap#dispenser", 0.1, 0.1, 0.2, "mounted", 1.0)
FLOOR_LAMP = _k("floor#lamp", 0.4, 0.4, 1.7)

GENERIC_OBJECTS: tuple[ObjectKind, ...] = (
    PICTURE,
    WINDOW,
    LIGHT,
    PLANT,
    _k("vase", 0.3, 0.3, 0.5),
    _k("painting", 1.0, 0.05, 0.8, "mounted", 1.2),
    _k("cabinet", 1.0, 0.5, 1.0),
    _k("light#switch", 0.1, 0.05, 0.15, "mounted", 1.1),
    CURTAIN,
    _k("decoration", 0.4, 0.3, 0.4, "mounted", 1.2),
    _k("clock", 0.4, 0.05, 0.4, "mounted", 1.8),
    _k("radiator", 1.0, 0.15, 0.6, "mounted", 0.15),
    _k("column", 0.4, 0.4, 2.6, "centre"),
    _k("vent", 0.4, 0.05, 0.2, "mounted", 2.2),
    _k("photo", 0.3, 0.05, 0.25, "mounted", 1.4),
    _k("basket", 0.4, 0.4, 0.4),
    _k("fire#extinguisher", 0.2, 0.2, 0.5, "mounted", 0.5),
    _k("sculpture", 0.5, 0.5, 1.0),
    _k("wall#sconce", 0.2, 0.15, 0.3, "mounted", 1.8),
    _k("poster", 0.6, 0.02, 0.9, "mounted", 1.2),
)

ROOM_KINDS: dict[str, RoomKind] = {
    room.key: room
    for room in (
        RoomKind("bathroom", _label("a,bathroom"), ("bathroom", "bath", "washroom", "bath room"), (2.8, 4.0),
                 (_k("toilet", 0.5, 0.7, 0.8), _k("bathtub", 1.7, 0.8, 0.6), SINK, MIRROR),
                 (TOWEL, _k("bath#cabinet", 0.8, 0.4, 0.8), _k("shower#curtain", 1.2, 0.05, 1.8, "mounted", 0.3),
                  _k("toilet#paper", 0.15, 0.15, 0.15, "mounted", 0.7), TOWEL_BAR, SHOWER,
                  _k("shower#door", 0.9, 0.05, 2.0, "mounted", 0.0), _k("vanity", 1.4, 0.55, 0.85), SOAP,
                  TRASH_CAN, _k("scale", 0.3, 0.3, 0.05), _k("bath#mat", 0.8, 0.5, 0.02, "centre"))),
        RoomKind("bedroom", _label("b,bedroom"), ("bedroom", "bed room", "guest room", "sleeping area"), (3.6, 5.5),
                 (_k("bed", 1.6, 2.0, 0.6), _k("nightstand", 0.5, 0.45, 0.6), LAMP, _k("wardrobe", 1.4, 0.6, 2.0)),
                 (_k("dresser", 1.2, 0.5, 0.9), MIRROR, CHAIR, _k("pillow", 0.6, 0.4, 0.2, "centre"),
                  _k("desk", 1.2, 0.6, 0.75), _k("chest#of#drawers", 1.0, 0.5, 1.1), RUG, CLOSET_DOOR, TV,
                  ARMCHAIR, CEILING_FAN, _k("blanket", 1.0, 0.6, 0.1, "centre"), _k("crib", 1.2, 0.7, 1.0))),
        RoomKind("closet", _label("c,closet"), ("closet", "walk in closet", "dressing room", "storage closet"),
                 (2.0, 2.8),
                 (_k("clothes", 1.2, 0.5, 1.5), SHELF),
                 (_k("clothes#hanger#rod", 1.4, 0.1, 0.1, "mounted", 1.7), _k("shoe#shelves", 0.9, 0.35, 1.0),
                  _k("shoes", 0.6, 0.3, 0.15), _k("drawers", 0.8, 0.5, 0.9), _k("suitcase", 0.5, 0.3, 0.7),
                  _k("laundry#hamper", 0.5, 0.4, 0.6))),
        RoomKind("dining", _label("d,dining room"), ("dining room", "dining area", "eating area"), (3.8, 5.5),
                 (_k("dining#table", 1.8, 1.0, 0.75, "centre"), _k("dining#chair", 0.5, 0.5, 0.95, "centre")),
                 (_k("chandelier", 0.8, 0.8, 0.6, "ceiling", 2.0), _k("sideboard", 1.6, 0.5, 0.9), PLANT,
                  _k("bowl#of#fruit", 0.3, 0.3, 0.2, "centre", 0.75), _k("china#cabinet", 1.2, 0.45, 1.9),
                  _k("candle", 0.1, 0.1, 0.3, "centre", 0.75), CURTAIN, _k("buffet", 1.6, 0.5, 0.9),
                  _k("tablecloth", 1.9, 1.1, 0.02, "centre", 0.75))),
        RoomKind("entryway", _label("e,entryway/foyer/lobby"),
                 ("entryway", "foyer", "entrance hall", "entrance", "lobby", "front hall"), (3.0, 4.5),
                 (_k("front#door", 1.0, 0.1, 2.1, "mounted", 0.0), _k("coat#rack", 0.5, 0.5, 1.8)),
                 (BENCH, MIRROR, _k("rug", 1.5, 1.0, 0.02, "centre"), _k("umbrella#stand", 0.3, 0.3, 0.6),
                  _k("shoe#rack", 0.8, 0.3, 0.5), _k("console#table", 1.2, 0.4, 0.8), CLOSET_DOOR,
                  _k("grandfather#clock", 0.5, 0.4, 2.0), STATUE)),
        RoomKind("family", _label("f,familyroom/family room"), ("family room", "den", "family area"), (4.0, 6.0),
                 (_k("sofa", 2.1, 0.9, 0.85), FIREPLACE),
                 (ARMCHAIR, BOOKSHELF, COFFEE_TABLE, _k("piano", 1.5, 0.6, 1.2), TV, RUG, OTTOMAN,
                  _k("cushion", 0.4, 0.4, 0.4, "centre"), FLOOR_LAMP, _k("end#table", 0.5, 0.5, 0.55),
                  _k("guitar", 0.4, 0.3, 1.0), _k("recliner", 0.9, 1.0, 1.0, "centre"))),
        RoomKind("garage", _label("g,garage"), ("garage", "car garage", "parking garage"), (5.0, 6.0),
                 (_k("car", 1.8, 4.2, 1.5, "centre"), _k("garage#door", 2.6, 0.1, 2.2, "mounted", 0.0)),
                 (_k("workbench", 1.8, 0.7, 0.9), _k("shelves", 1.5, 0.5, 1.9), _k("bicycle", 1.7, 0.5, 1.0),
                  _k("toolbox", 0.6, 0.3, 0.4), _k("ladder", 0.5, 0.1, 2.0), _k("freezer", 0.8, 0.7, 0.9),
                  _k("trash#bin", 0.6, 0.6, 1.0), _k("lawn#mower", 0.6, 1.2, 1.0))),
        RoomKind("library", _label("i,library"), ("library", "reading room", "book room"), (3.8, 5.0),
                 (BOOKSHELF, _k("reading#chair", 0.8, 0.8, 1.0, "centre")),
                 (_k("desk", 1.4, 0.7, 0.75), _k("globe", 0.4, 0.4, 1.0, "centre"), LAMP,
                  _k("books", 0.5, 0.3, 0.3, "centre", 0.7), RUG, ARMCHAIR, _k("table#lamp", 0.3, 0.3, 0.5, "centre",
                  0.75), _k("ladder", 0.5, 0.1, 2.0), STATUE, _k("writing#desk", 1.2, 0.6, 0.8))),
        RoomKind("laundry", _label("j,laundryroom/mudroom/laundry room"),
                 ("laundry room", "laundry", "mud room", "mudroom"), (2.5, 3.5),
                 (_k("washing#machine", 0.6, 0.6, 0.85), _k("dryer", 0.6, 0.6, 0.85)),
                 (_k("laundry#basket", 0.5, 0.4, 0.5), SINK, SHELF, _k("ironing#board", 1.2, 0.3, 0.9),
                  _k("clothes#rack", 0.8, 0.5, 1.5), _k("detergent", 0.3, 0.2, 0.3, "mounted", 1.0),
                  _k("utility#sink", 0.6, 0.5, 0.9))),
        RoomKind("kitchen", _label("k,kitchen"), ("kitchen", "kitchen area", "cooking area"), (3.8, 5.5),
                 (_k("stove", 0.75, 0.6, 0.9), _k("fridge", 0.8, 0.7, 1.8), SINK, _k("counter", 2.0, 0.6, 0.9)),
                 (_k("kitchen#island", 1.8, 0.9, 0.9, "centre"), _k("microwave", 0.5, 0.4, 0.3, "mounted", 1.4),
                  _k("kitchen#cabinet", 1.6, 0.35, 0.7, "mounted", 1.5), _k("bar#stool", 0.4, 0.4, 0.75, "centre"),
                  _k("toaster", 0.3, 0.2, 0.2, "mounted", 0.9), _k("kettle", 0.2, 0.2, 0.25, "mounted", 0.9),
                  _k("dishwasher", 0.6, 0.6, 0.85), _k("oven", 0.7, 0.6, 0.9), _k("stove#hood", 0.8, 0.5, 0.4,
                  "mounted", 1.6), _k("kitchen#table", 1.2, 0.8, 0.75, "centre"), TRASH_CAN,
                  _k("coffee#maker", 0.3, 0.3, 0.35, "mounted", 0.9), _k("fruit#bowl", 0.3, 0.3, 0.15, "mounted", 0.9))),
        RoomKind("living", _label("l,living room"), ("living room", "living area", "front room", "main room"),
                 (4.5, 6.0),
                 (_k("sofa", 2.2, 0.9, 0.85), TV, COFFEE_TABLE),
                 (ARMCHAIR, FIREPLACE, PLANT, RUG, SIDE_TABLE, CURTAIN, BOOKSHELF, FLOOR_LAMP,
                  _k("piano", 1.5, 0.6, 1.2), _k("tv#stand", 1.4, 0.45, 0.5), CEILING_FAN, STATUE,
                  _k("loveseat", 1.5, 0.9, 0.85), _k("sofa#chair", 0.9, 0.9, 0.9, "centre"))),
        RoomKind("lounge", _label("n,lounge"), ("lounge", "sitting room", "lounge area", "sitting area"), (3.8, 5.0),
                 (COUCH, ARMCHAIR),
                 (SIDE_TABLE, LAMP, OTTOMAN, BOOKSHELF, RUG, COFFEE_TABLE, FIREPLACE, CURTAIN,
                  _k("footstool", 0.5, 0.4, 0.4, "centre"), _k("rocking#chair", 0.7, 0.9, 1.0, "centre"))),
        RoomKind("office", _label("o,office"), ("office", "study", "home office", "work room"), (3.2, 4.5),
                 (_k("desk", 1.4, 0.7, 0.75), _k("office#chair", 0.6, 0.6, 1.0, "centre")),
                 (_k("computer", 0.5, 0.2, 0.4, "mounted", 0.75), BOOKSHELF, _k("printer", 0.5, 0.4, 0.3),
                  _k("filing#cabinet", 0.5, 0.6, 1.2), _k("monitor", 0.6, 0.2, 0.4, "mounted", 0.75),
                  _k("whiteboard", 1.5, 0.05, 1.0, "mounted", 1.0), _k("bulletin#board", 0.9, 0.05, 0.6, "mounted", 1.3),
                  _k("desk#lamp", 0.2, 0.2, 0.4, "mounted", 0.75), _k("telephone", 0.2, 0.2, 0.1, "mounted", 0.75),
                  COUCH, _k("swivel#chair", 0.6, 0.6, 1.0, "centre"))),
        RoomKind("porch", _label("p,porch/terrace/deck/driveway"), ("porch", "patio", "deck", "terrace", "veranda"),
                 (4.0, 6.0),
                 (_k("railing", 3.0, 0.1, 1.0, "mounted", 0.0), _k("outdoor#chair", 0.6, 0.6, 0.9, "centre")),
                 (_k("plant#pot", 0.5, 0.5, 0.8), _k("patio#table", 1.0, 1.0, 0.75, "centre"),
                  _k("grill", 0.8, 0.6, 1.1), _k("porch#swing", 1.4, 0.6, 1.0), _k("umbrella", 2.0, 2.0, 2.3, "centre"),
                  BENCH, _k("fence", 3.0, 0.1, 1.2, "mounted", 0.0), _k("lounge#chair", 0.7, 1.8, 0.5, "centre"))),
        RoomKind("rec", _label("r,rec/game"), ("game room", "games room", "recreation room", "rec room"), (4.5, 6.0),
                 (_k("pool#table", 2.4, 1.4, 0.8, "centre"), _k("dartboard", 0.5, 0.05, 0.5, "mounted", 1.5)),
                 (_k("arcade#machine", 0.7, 0.8, 1.8), COUCH, _k("foosball#table", 1.4, 0.8, 0.9, "centre"),
                  _k("ping#pong#table", 2.7, 1.5, 0.76, "centre"), TV, STOOL, _k("jukebox", 0.8, 0.6, 1.5),
                  _k("card#table", 0.9, 0.9, 0.75, "centre"))),
        RoomKind("stairs", _label("s,stairs"), ("stairs", "staircase", "stairway", "stairwell"), (3.0, 3.0),
                 (_k("stair#railing", 0.1, 4.0, 1.0, "centre"),),
                 (PICTURE, WINDOW, PLANT, _k("painting", 1.0, 0.05, 0.8, "mounted", 1.2))),
        RoomKind("toilet", _label("t,toilet"), ("toilet", "half bath", "powder room", "restroom"), (2.0, 2.6),
                 (_k("toilet", 0.5, 0.7, 0.8), SINK),
                 (MIRROR, TOWEL, TRASH_CAN, SOAP, TOWEL_BAR, _k("toilet#brush", 0.15, 0.15, 0.4))),
        RoomKind("utility", _label("u,utilityroom/toolroom/utility room/tool room"),
                 ("utility room", "storage room", "tool room"), (2.5, 3.5),
                 (_k("water#heater", 0.6, 0.6, 1.5), _k("shelves", 1.5, 0.5, 1.9)),
                 (_k("boxes", 0.8, 0.6, 0.6), _k("vacuum#cleaner", 0.4, 0.4, 1.0), _k("furnace", 0.8, 0.8, 1.6),
                  _k("ladder", 0.5, 0.1, 2.0), _k("freezer", 0.8, 0.7, 0.9), _k("mop", 0.3, 0.3, 1.3),
                  _k("water#pump", 0.5, 0.5, 0.6))),
        RoomKind("tv", _label("v,tv"), ("tv room", "media room", "television room", "theater room"), (3.8, 5.0),
                 (_k("tv", 1.5, 0.1, 0.9, "mounted", 0.9), COUCH),
                 (_k("speaker", 0.3, 0.3, 1.0), OTTOMAN, _k("beanbag", 0.8, 0.8, 0.6, "centre"),
                  _k("media#console", 1.6, 0.45, 0.55), _k("recliner", 0.9, 1.0, 1.0, "centre"),
                  _k("projector", 0.4, 0.3, 0.2, "ceiling", 2.4), COFFEE_TABLE, RUG)),
        RoomKind("workout", _label("w,workout/gym/exercise"),
                 ("gym", "workout room", "exercise room", "fitness room", "home gym"), (3.8, 5.0),
                 (_k("treadmill", 0.8, 1.8, 1.4, "centre"), _k("weight#bench", 0.5, 1.3, 0.5, "centre")),
                 (_k("exercise#bike", 0.6, 1.2, 1.2, "centre"), MIRROR, _k("yoga#mat", 0.6, 1.8, 0.02, "centre"),
                  _k("weight#machine", 1.2, 1.5, 2.0, "centre"), _k("dumbbells", 0.8, 0.4, 0.8),
                  _k("rowing#machine", 0.6, 2.2, 0.6, "centre"), _k("punching#bag", 0.4, 0.4, 1.2, "ceiling", 0.8),
                  _k("water#cooler", 0.35, 0.35, 1.1))),
        RoomKind("balcony", _label("y,balcony"), ("balcony", "balcony area", "outdoor balcony"), (3.0, 4.5),
                 (_k("railing", 3.0, 0.1, 1.0, "mounted", 0.0),),
                 (_k("plant#pot", 0.5, 0.5, 0.8), CHAIR, _k("table", 0.6, 0.6, 0.7, "centre"),
                  _k("lounge#chair", 0.7, 1.8, 0.5, "centre"), BENCH, _k("flower#pot", 0.3, 0.3, 0.4))),
        RoomKind("spa", _label("S,spa/sauna"), ("sauna", "spa", "spa room", "steam room"), (3.0, 4.0),
                 (_k("hot#tub", 2.0, 2.0, 0.9, "centre"), _k("bench", 1.5, 0.5, 0.45)),
                 (TOWEL, _k("shower#wall", 1.2, 0.05, 2.0, "mounted", 0.0), _k("massage#bed", 0.8, 2.0, 0.7, "centre"),
                  _k("locker", 0.5, 0.5, 1.8), SHOWER)),
        RoomKind("bar", _label("B,bar"), ("bar", "bar area", "wet bar"), (3.5, 5.0),
                 (_k("bar#counter", 2.5, 0.6, 1.1), _k("bar#stool", 0.4, 0.4, 0.75, "centre")),
                 (_k("wine#rack", 1.0, 0.4, 1.8), _k("bottle", 0.1, 0.1, 0.3, "mounted", 1.1), SINK, TV,
                  _k("mini#fridge", 0.5, 0.5, 0.85), _k("glass#shelf", 1.0, 0.3, 0.05, "mounted", 1.4))),
        RoomKind("hallway", _label("h,hallway"), ("hallway", "hall", "corridor", "passage", "passageway"), (0.0, 0.0),
                 (PICTURE,),
                 (PLANT, _k("door", 0.9, 0.05, 2.0, "mounted", 0.0), BENCH,
                  _k("console#table", 1.2, 0.4, 0.8), _k("rug", 2.0, 0.8, 0.02, "centre"), CLOSET_DOOR,
                  _k("runner", 2.5, 0.7, 0.02, "centre"), STATUE, _k("doorway", 0.9, 0.05, 2.1, "mounted", 0.0),
                  _k("archway", 1.2, 0.1, 2.3, "mounted", 0.0))),
    )
}

# More of what each room type may hold (sampled with `optional`).
_EXTRA_OPTIONAL: dict[str, tuple[ObjectKind, ...]] = {
    "bathroom": (_k("medicine#cabinet", 0.6, 0.15, 0.7, "mounted", 1.2), _k("hamper", 0.5, 0.4, 0.6),
                 _k("bidet", 0.4, 0.6, 0.4), _k("jacuzzi", 1.8, 1.5, 0.7), _k("towel#rack", 0.6, 0.3, 1.0)),
    "bedroom": (_k("headboard", 1.6, 0.1, 1.2, "mounted", 0.0), _k("bedside#table", 0.5, 0.45, 0.6),
                _k("vanity#table", 1.0, 0.5, 0.75), _k("bunk#bed", 1.0, 2.0, 1.7), _k("bookcase", 0.9, 0.35, 1.8),
                _k("jewelry#box", 0.3, 0.2, 0.2, "mounted", 0.9), _k("dollhouse", 0.8, 0.4, 0.9),
                _k("toy#chest", 0.9, 0.5, 0.5)),
    "closet": (_k("coats", 1.0, 0.5, 1.2, "mounted", 0.5), _k("hat#rack", 0.5, 0.5, 1.7),
               _k("storage#bin", 0.6, 0.4, 0.4), _k("ironing#board", 1.2, 0.3, 0.9)),
    "dining": (_k("high#chair", 0.5, 0.5, 1.0, "centre"), _k("serving#cart", 0.8, 0.5, 0.8),
               _k("hutch", 1.3, 0.5, 2.0), _k("fruit#basket", 0.35, 0.35, 0.2, "centre", 0.75),
               _k("candelabra", 0.4, 0.4, 0.5, "centre", 0.75)),
    "entryway": (_k("doormat", 0.8, 0.5, 0.02, "centre"), _k("key#hook", 0.4, 0.05, 0.2, "mounted", 1.4),
                 _k("side#door", 0.9, 0.05, 2.0, "mounted", 0.0), _k("chest", 1.0, 0.5, 0.6)),
    "family": (_k("fish#tank", 1.2, 0.4, 0.6, "mounted", 0.7), _k("toy#box", 0.8, 0.5, 0.5),
               _k("easel", 0.6, 0.5, 1.6), _k("sculpture", 0.5, 0.5, 1.0), _k("sectional", 2.8, 1.0, 0.85)),
    "garage": (_k("tool#rack", 1.5, 0.2, 1.2, "mounted", 0.6), _k("tire", 0.6, 0.6, 0.6),
               _k("motorcycle", 0.8, 2.0, 1.1, "centre"), _k("garbage#can", 0.6, 0.6, 1.0),
               _k("kayak", 0.6, 3.0, 0.4, "mounted", 1.0), _k("generator", 0.8, 0.6, 0.6),
               _k("paint#cans", 0.6, 0.3, 0.3)),
    "library": (_k("map", 1.0, 0.02, 0.7, "mounted", 1.3), _k("telescope", 0.5, 0.5, 1.4, "centre"),
                _k("magazine#rack", 0.5, 0.3, 0.6), _k("typewriter", 0.5, 0.4, 0.2, "mounted", 0.75),
                _k("fireplace", 1.5, 0.5, 1.2), _k("chaise", 1.6, 0.7, 0.8, "centre")),
    "laundry": (_k("drying#rack", 0.8, 0.5, 1.2, "centre"), _k("iron", 0.3, 0.15, 0.15, "mounted", 0.9),
                _k("hamper", 0.5, 0.4, 0.6), _k("broom", 0.3, 0.1, 1.3)),
    "kitchen": (_k("blender", 0.2, 0.2, 0.4, "mounted", 0.9), _k("spice#rack", 0.5, 0.1, 0.5, "mounted", 1.3),
                _k("knife#block", 0.2, 0.2, 0.3, "mounted", 0.9), _k("pantry", 0.9, 0.6, 2.0),
                _k("wine#fridge", 0.6, 0.6, 0.85), _k("breakfast#bar", 1.8, 0.6, 1.05),
                _k("cutting#board", 0.4, 0.3, 0.05, "mounted", 0.9), _k("mixer", 0.3, 0.3, 0.4, "mounted", 0.9)),
    "living": (_k("bookcase", 0.9, 0.35, 1.8), _k("mantel", 1.6, 0.3, 0.2, "mounted", 1.3),
               _k("grand#piano", 1.5, 1.9, 1.0, "centre"), _k("aquarium", 1.2, 0.4, 0.6, "mounted", 0.7),
               _k("chaise", 1.6, 0.7, 0.8, "centre"), _k("sculpture", 0.5, 0.5, 1.0),
               _k("candelabra", 0.4, 0.4, 0.5, "mounted", 1.3)),
    "lounge": (_k("bar#cart", 0.8, 0.45, 0.85), _k("chess#table", 0.7, 0.7, 0.75, "centre"),
               _k("record#player", 0.5, 0.4, 0.8), _k("loveseat", 1.5, 0.9, 0.85), _k("chaise", 1.6, 0.7, 0.8, "centre")),
    "office": (_k("laptop", 0.35, 0.25, 0.03, "mounted", 0.75), _k("keyboard", 0.45, 0.15, 0.03, "mounted", 0.75),
               _k("shredder", 0.4, 0.3, 0.6), _k("calendar", 0.4, 0.02, 0.5, "mounted", 1.4),
               _k("safe", 0.5, 0.5, 0.6), _k("copier", 0.6, 0.6, 1.1), _k("cork#board", 0.9, 0.03, 0.6, "mounted", 1.3)),
    "porch": (_k("hammock", 0.8, 2.5, 0.8, "centre"), _k("rocking#chair", 0.7, 0.9, 1.0, "centre"),
              _k("planter", 0.8, 0.4, 0.5), _k("fire#pit", 1.0, 1.0, 0.4, "centre"),
              _k("wind#chime", 0.2, 0.2, 0.6, "ceiling", 1.8), _k("mailbox", 0.3, 0.3, 1.2),
              _k("bird#feeder", 0.3, 0.3, 0.4, "ceiling", 1.8), _k("wheelbarrow", 0.7, 1.4, 0.7)),
    "rec": (_k("air#hockey#table", 2.1, 1.1, 0.8, "centre"), _k("poker#table", 1.5, 1.0, 0.75, "centre"),
            _k("pinball#machine", 0.7, 1.3, 1.9), _k("karaoke#machine", 0.5, 0.5, 1.2), _k("cue#rack", 0.6, 0.1, 1.2,
            "mounted", 0.4), _k("board#games", 0.6, 0.3, 0.5)),
    "stairs": (_k("banister", 0.1, 3.0, 1.0, "mounted", 0.0), _k("handrail", 0.1, 3.0, 0.1, "mounted", 0.9)),
    "toilet": (_k("plunger", 0.15, 0.15, 0.5), _k("hand#towel", 0.3, 0.05, 0.5, "mounted", 0.9),
               _k("wastebasket", 0.3, 0.3, 0.35), _k("toilet#seat", 0.4, 0.5, 0.1)),
    "utility": (_k("fuse#box", 0.4, 0.15, 0.6, "mounted", 1.3), _k("tool#chest", 0.7, 0.5, 1.0),
                _k("bucket", 0.3, 0.3, 0.35), _k("broom", 0.3, 0.1, 1.3), _k("pipes", 2.0, 0.1, 0.1, "mounted", 2.2),
                _k("paint#cans", 0.6, 0.3, 0.3)),
    "tv": (_k("game#console", 0.4, 0.3, 0.1, "mounted", 0.5), _k("subwoofer", 0.4, 0.4, 0.5),
           _k("movie#poster", 0.7, 0.02, 1.0, "mounted", 1.1), _k("theater#seats", 2.5, 0.9, 1.0, "centre"),
           _k("popcorn#machine", 0.5, 0.5, 1.4)),
    "workout": (_k("elliptical", 0.7, 1.8, 1.6, "centre"), _k("kettlebell", 0.25, 0.25, 0.3),
                _k("barbell", 1.8, 0.3, 0.3), _k("squat#rack", 1.2, 1.2, 2.2, "centre"),
                _k("exercise#ball", 0.65, 0.65, 0.65, "centre"), _k("stationary#bike", 0.6, 1.2, 1.2, "centre")),
    "balcony": (_k("planter", 0.8, 0.4, 0.5), _k("hammock", 0.8, 2.5, 0.8, "centre"),
                _k("deck#chair", 0.6, 1.2, 0.8, "centre"), _k("telescope", 0.5, 0.5, 1.4, "centre")),
    "spa": (_k("steam#shower", 1.0, 1.0, 2.2), _k("massage#table", 0.8, 2.0, 0.75, "centre"),
            _k("towel#rack", 0.6, 0.3, 1.0), _k("bucket", 0.3, 0.3, 0.35), _k("robe", 0.5, 0.1, 1.2, "mounted", 0.5)),
    "bar": (_k("beer#tap", 0.4, 0.2, 0.5, "mounted", 1.1), _k("cocktail#table", 0.7, 0.7, 1.05, "centre"),
            _k("bar#cart", 0.8, 0.45, 0.85), _k("liquor#cabinet", 1.0, 0.45, 1.6), _k("ice#machine", 0.6, 0.6, 0.9),
            _k("neon#sign", 0.8, 0.05, 0.5, "mounted", 1.6)),
    "hallway": (_k("coat#hook", 0.5, 0.1, 0.3, "mounted", 1.6), _k("umbrella#stand", 0.3, 0.3, 0.6),
                _k("side#table", 0.5, 0.5, 0.7), _k("mirror", 0.7, 0.05, 1.0, "mounted", 1.0),
                _k("bookcase", 0.9, 0.35, 1.8), _k("chest", 1.0, 0.5, 0.6), _k("shoe#rack", 0.8, 0.3, 0.5)),
}
ROOM_KINDS = {key: replace(room, optional=room.optional + _EXTRA_OPTIONAL.get(key, ()))
              for key, room in ROOM_KINDS.items()}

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
