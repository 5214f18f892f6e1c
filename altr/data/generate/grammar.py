"""Instruction grammar: turns a Route into R2R-style English.

An instruction is a list of segments, one per move plus one for the stop, each realised by
picking among sentence structures, synonyms and optional clauses, then joined into sentences
with varied connectives. Rooms and landmarks come in path order, so word order carries the
route (partial reorderings of the path contradict it). Three instructions per path differ in
how much detail they give (landmarks, minor turns) as well as in wording.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from altr.data.generate.catalogue import ROOM_KINDS, display_name
from altr.data.generate.house import House
from altr.data.generate.route import Landmark, Move, Route, Stop

STRAIGHT = ("go straight", "walk straight", "continue straight", "keep going straight", "head straight",
            "walk forward", "go forward", "continue forward", "keep walking")
SLIGHT = ("veer {d}", "bear {d}", "turn slightly {d}", "go slightly {d}", "make a slight {d}")
TURN = ("turn {d}", "make a {d}", "take a {d}", "turn to the {d}", "turn {d}", "go {d}", "hang a {d}",
        "turn to your {d}")
SHARP = ("make a sharp {d}", "turn sharply {d}", "take a hard {d}", "turn hard {d}")
AROUND = ("turn around", "turn around", "turn back", "make a u-turn", "turn all the way around")
ENTER = ("enter the {r}", "go into the {r}", "walk into the {r}", "head into the {r}", "step into the {r}",
         "enter the {r}", "go into the {r}", "walk into the {r}", "go through the doorway into the {r}",
         "walk through the door into the {r}", "continue into the {r}", "go in the {r}", "enter the {r}",
         "go to the {r}", "walk to the {r}")
EXIT = ("exit the {r}", "leave the {r}", "walk out of the {r}", "go out of the {r}", "step out of the {r}")
ALONG = ("walk down the {r}", "go down the {r}", "walk along the {r}", "continue down the {r}",
         "walk through the {r}")
STAIRS = {
    "up": ("go up the stairs", "walk up the stairs", "climb the stairs", "head upstairs", "take the stairs up",
           "walk up the staircase", "go up the steps"),
    "down": ("go down the stairs", "walk down the stairs", "head downstairs", "take the stairs down",
             "walk down the staircase", "go down the steps", "descend the stairs"),
}
FORWARD = ("walk forward", "go straight ahead", "continue forward", "keep walking", "move forward",
           "walk ahead", "go forward")
PASS_SIDE = ("passing the {o} on your {s}", "with the {o} on your {s}", "keeping the {o} on your {s}")
PASS = ("past the {o}", "by the {o}", "past the {o}")
TOWARDS = ("towards the {o}", "to the {o}", "up to the {o}", "toward the {o}")
STOP_OBJECT = ("stop next to the {o}", "stop in front of the {o}", "wait by the {o}", "stop near the {o}",
               "stop when you reach the {o}", "stand beside the {o}", "stop at the {o}", "wait next to the {o}",
               "stop just past the {o}", "stop once you get to the {o}", "stop by the {o}", "wait at the {o}",
               "stop at the {o}", "stop beside the {o}", "stop by the {o}")
STOP_ROOM = ("stop in the {r}", "wait in the {r}", "stop once you are in the {r}", "stop inside the {r}",
             "wait inside the {r}", "stop in the middle of the {r}")
STOP_DOOR = ("stop in the doorway of the {r}", "wait at the entrance to the {r}", "stop in the doorway to the {r}",
             "stop at the door of the {r}")
JOINERS = (". ", ". ", ". ", ", then ", " and ", ", ", " then ", ". Then ", " and then ")


@dataclass(frozen=True)
class Detail:
    """How much an instruction says: probabilities of keeping a minor move (a turn within a
    room), of naming a move's landmark, a second
    landmark, the object at a turning point, of saying "walk forward" after a turn within a
    room, of mentioning a straight start, and of adding the room to a stop at an object."""

    keep_minor: float
    landmark: float
    second_landmark: float
    anchor: float
    filler: float
    straight: float
    stop_room: float


DETAILS = (
    Detail(0.4, 0.45, 0.1, 0.25, 0.25, 0.3, 0.2),
    Detail(0.25, 0.3, 0.0, 0.15, 0.15, 0.2, 0.1),
    Detail(0.1, 0.2, 0.0, 0.0, 0.1, 0.1, 0.05),
)


def room_word(rng: random.Random, house: House, room: int) -> str:
    return rng.choice(ROOM_KINDS[house.layout.rooms[room].kind].words)


def turn_phrase(rng: random.Random, turn: float) -> str | None:
    """None for a straight move; else the turn in words (positive angle = right)."""
    degrees = abs(math.degrees(turn))
    side = "right" if turn > 0 else "left"
    if degrees < 35:
        return None
    if degrees < 60:
        table = SLIGHT
    elif degrees < 125:
        table = TURN
    elif degrees < 160:
        table = SHARP
    else:
        table = AROUND
    return rng.choice(table).format(d=side)


def object_words(rng: random.Random, landmark: Landmark) -> str:
    """'coffee table', or now and then with its colour / material ('wooden coffee table')."""
    name = display_name(landmark.name)
    if landmark.attribute and rng.random() < 0.4:
        return f"{landmark.attribute} {name}"
    return name


def landmark_phrase(rng: random.Random, landmark: Landmark) -> str:
    name = object_words(rng, landmark)
    if landmark.side == "ahead":
        return rng.choice(TOWARDS).format(o=name)
    if rng.random() < 0.35:
        return rng.choice(PASS_SIDE).format(o=name, s=landmark.side)
    return rng.choice(PASS).format(o=name)


def motion_phrase(rng: random.Random, house: House, move: Move, first: bool) -> str:
    rooms = house.layout.rooms
    if move.stairs is not None:
        text = rng.choice(STAIRS[move.stairs])
        if move.room_to != move.room_from and rooms[move.room_to].kind != "stairs" and rng.random() < 0.5:
            text += " and " + rng.choice(ENTER).format(r=room_word(rng, house, move.room_to))
        return text
    if move.room_to != move.room_from:
        to_kind, from_kind = rooms[move.room_to].kind, rooms[move.room_from].kind
        to_word, from_word = room_word(rng, house, move.room_to), room_word(rng, house, move.room_from)
        if to_kind == "stairs":
            return rng.choice(("walk to the stairs", "go to the stairs", "head towards the stairs",
                               "walk over to the staircase"))
        choice = rng.random()
        if to_kind == "hallway" and choice < 0.4:
            return rng.choice(EXIT).format(r=from_word) + rng.choice(("", " into the hallway", " into the hall"))
        if first and choice < 0.5 and from_kind != "hallway":
            return rng.choice(EXIT).format(r=from_word)
        if choice < 0.2 and from_kind != "hallway":
            return rng.choice(EXIT).format(r=from_word) + " and " + rng.choice(ENTER).format(r=to_word)
        return rng.choice(ENTER).format(r=to_word)
    if rooms[move.room_from].kind == "hallway" and rng.random() < 0.6:
        return rng.choice(ALONG).format(r=room_word(rng, house, move.room_from))
    return rng.choice(FORWARD)


def move_segment(rng: random.Random, house: House, move: Move, first: bool, detail: Detail) -> str:
    """One move in words: a turn, a motion and maybe a landmark, in one of several orders."""
    turn = turn_phrase(rng, move.turn)
    changes_room = move.room_to != move.room_from or move.stairs is not None
    landmarks = move.landmarks[:1] if move.landmarks and rng.random() < detail.landmark else []
    if landmarks and len(move.landmarks) > 1 and rng.random() < detail.second_landmark:
        landmarks.append(move.landmarks[1])
    tail = ""
    if landmarks:
        tail = " " + landmark_phrase(rng, landmarks[0])
        if len(landmarks) > 1:
            tail += " and " + landmark_phrase(rng, landmarks[1])
        if tail.startswith((" passing", " with", " keeping")):
            tail = "," + tail
    if turn is not None and not changes_room and not landmarks and not first and rng.random() > detail.filler:
        return turn  # a turn within a room: "turn left" says it all
    motion = motion_phrase(rng, house, move, first)
    if turn is None:
        if first and rng.random() < detail.straight and not changes_room:
            return rng.choice(STRAIGHT) + tail
        return motion + tail
    anchor = move.turn_landmark
    structure = rng.random()
    if first:
        start_room = room_word(rng, house, move.room_from)
        if structure < 0.12:
            return f"after you {turn}, {motion}{tail}"
        if structure < 0.2:
            return f"you are in the {start_room}. {turn} and {motion}{tail}"
        if structure < 0.28:
            return f"from the {start_room}, {turn} and {motion}{tail}"
        structure = rng.random()
    if anchor is not None and rng.random() < detail.anchor:
        anchor_name = object_words(rng, anchor)
        if structure < 0.6:
            return f"{turn} at the {anchor_name} and {motion}{tail}"
        return f"when you reach the {anchor_name}, {turn} and {motion}{tail}"
    if move.stairs is None and move.room_to != move.room_from and structure < 0.35:
        into = room_word(rng, house, move.room_to)
        if house.layout.rooms[move.room_to].kind == "stairs":
            return f"{turn} to the stairs{tail}"
        return f"{turn} into the {into}{tail}"
    if structure < 0.6:
        return f"{turn} and {motion}{tail}"
    if structure < 0.8:
        return f"{turn}, then {motion}{tail}"
    return f"{turn}. {motion}{tail}"


def stop_segment(rng: random.Random, house: House, stop: Stop, detail: Detail) -> str:
    room = room_word(rng, house, stop.room)
    if stop.at_door and rng.random() < 0.5:
        return rng.choice(STOP_DOOR).format(r=room)
    if stop.landmark is not None and rng.random() < 0.85:
        text = rng.choice(STOP_OBJECT).format(o=object_words(rng, stop.landmark))
        if rng.random() < detail.stop_room:
            where = (" on the {r}", " at the top of the {r}") if house.layout.rooms[stop.room].kind == "stairs" \
                else (" in the {r}", " inside the {r}")
            text += rng.choice(where).format(r=room)
        return text
    if house.layout.rooms[stop.room].kind == "stairs":
        return rng.choice(("stop on the stairs", "wait at the stairs", "stop at the top of the stairs"))
    return rng.choice(STOP_ROOM).format(r=room)


def segments(rng: random.Random, house: House, route: Route, detail: Detail) -> list[str]:
    """Clauses in path order: one per move, then the stop."""
    out = []
    for k, move in enumerate(route.moves):
        minor = k > 0 and move.room_to == move.room_from and move.stairs is None
        if minor and rng.random() > detail.keep_minor:
            continue
        out.append(move_segment(rng, house, move, k == 0, detail))
    out.append(stop_segment(rng, house, route.stop, detail))
    return out


def _capitalise_sentences(text: str) -> str:
    parts = text.split(". ")
    return ". ".join(p[:1].upper() + p[1:] for p in parts)


def assemble(rng: random.Random, clauses: list[str]) -> str:
    """Clauses joined into sentences, R2R-like ('Turn left and ... . Stop at the sink. ')."""
    text = clauses[0]
    for clause in clauses[1:]:
        text += rng.choice(JOINERS) + clause
    text = _capitalise_sentences(text)
    if rng.random() < 0.12:
        text = text[:1].lower() + text[1:]
    return text + (". " if rng.random() < 0.6 else ".")


def instructions(rng: random.Random, house: House, route: Route, count: int = 3) -> list[str]:
    """`count` instructions for one route, each at a different level of detail."""
    details = list(DETAILS)
    rng.shuffle(details)
    return [assemble(rng, segments(rng, house, route, details[k % len(details)])) for k in range(count)]
