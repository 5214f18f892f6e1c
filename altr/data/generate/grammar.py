"""Instruction grammar: turns a Route into R2R-style English.

An instruction is a list of segments, one per move plus one for the stop, each realised by
picking among sentence structures, synonyms (phrases.py) and optional clauses (distances,
counts, ordinals, a landmark's neighbour, the colour or material of an object, what kind of
bedroom), then joined into sentences with varied connectives. Rooms and landmarks come in
path order, so word order carries the route (partial reorderings of the path contradict it).
Everything said is true of the path: attributes are the object's or room's own (stored per
instance), counts and ordinals are computed from what the path passes. Three instructions
per path differ in how much detail they give as well as in wording.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from altr.data.generate import phrases as P
from altr.data.generate.catalogue import ROOM_KINDS, display_name
from altr.data.generate.house import House
from altr.data.generate.phrases import pick
from altr.data.generate.route import NOT_LANDMARKS, Landmark, Move, Route, Stop


@dataclass(frozen=True)
class Detail:
    """How much an instruction says: probabilities of keeping a minor move (a turn within a
    room), of naming a move's landmark, a second landmark, the object at a turning point, of
    saying "walk forward" after a turn within a room, of mentioning a straight start, of adding
    the room to a stop at an object, of giving a distance, a count of passed objects, an
    object's neighbour, and of an object's or room's attribute."""

    keep_minor: float
    landmark: float
    second_landmark: float
    anchor: float
    filler: float
    straight: float
    stop_room: float
    distance: float
    count: float
    near: float
    attribute: float


DETAILS = (
    Detail(0.15, 0.28, 0.05, 0.15, 0.12, 0.3, 0.1, 0.1, 0.15, 0.08, 0.7),
    Detail(0.06, 0.16, 0.0, 0.08, 0.08, 0.2, 0.05, 0.06, 0.1, 0.04, 0.55),
    Detail(0.0, 0.06, 0.0, 0.0, 0.05, 0.1, 0.02, 0.03, 0.05, 0.0, 0.4),
)
_PLAIN = DETAILS[1]


def spoken_name(rng: random.Random, name: str) -> str:
    """How an instruction names an object: its REVERIE name in words ('coffee table'), or
    now and then a synonym people use for it ('refrigerator' for 'fridge')."""
    synonyms = P.OBJECT_SYNONYMS.get(name)
    if synonyms and rng.random() < 0.4:
        return rng.choice(synonyms)
    return display_name(name)


def plural(name: str) -> str:
    words = name.split(" ")
    last = words[-1]
    if last.endswith(("s", "x", "ch", "sh")):
        last += "es"
    elif last.endswith("y") and last[-2:-1] not in "aeiou":
        last = last[:-1] + "ies"
    elif last.endswith("f"):
        last = last[:-1] + "ves"
    else:
        last += "s"
    return " ".join(words[:-1] + [last])


def room_word(rng: random.Random, house: House, room: int, detail: Detail = _PLAIN) -> str:
    """'kitchen', 'hallway' / 'corridor' / 'passage', now and then with the room's own
    attribute ('master bedroom')."""
    words = ROOM_KINDS[house.layout.rooms[room].kind].words
    word = words[0] if rng.random() < 0.6 else pick(rng, words)
    attribute = house.room_attributes[room]
    if attribute and rng.random() < detail.attribute * 0.6 and attribute not in word:
        return f"{attribute} {word}"
    return word


def turn_phrase(rng: random.Random, turn: float) -> str | None:
    """None for a straight move; else the turn in words (positive angle = right)."""
    degrees = abs(math.degrees(turn))
    side = "right" if turn > 0 else "left"
    if degrees < 35:
        return None
    if degrees < 60:
        table: tuple[str, ...] = P.SLIGHT
    elif degrees < 125:
        table = P.TURN
    elif degrees < 160:
        table = P.SHARP
    else:
        table = P.AROUND
    return pick(rng, table, 6, 0.6).format(d=side)


def object_words(rng: random.Random, landmark: Landmark, detail: Detail = _PLAIN) -> str:
    """'coffee table', now and then with its own colour / material ('wooden coffee table') or
    its neighbour ('coffee table near the window')."""
    name = spoken_name(rng, landmark.name)
    if landmark.attribute and rng.random() < detail.attribute:
        name = f"{landmark.attribute} {name}"
    if landmark.near and rng.random() < detail.near:
        name += pick(rng, P.NEAR).format(o=display_name(landmark.near))
    return name


def landmark_phrase(rng: random.Random, landmark: Landmark, detail: Detail = _PLAIN) -> str:
    name = object_words(rng, landmark, detail)
    if landmark.side == "ahead":
        return pick(rng, P.TOWARDS, 4, 0.5).format(o=name)
    if 1 <= landmark.ordinal < len(P.ORDINALS) and rng.random() < (0.5 if landmark.ordinal > 1 else 0.1):
        return pick(rng, P.PASS_SIDE).format(o=f"{P.ORDINALS[landmark.ordinal]} {name}", s=landmark.side)
    if rng.random() < 0.35:
        return pick(rng, P.PASS_SIDE).format(o=name, s=landmark.side)
    return pick(rng, P.PASS).format(o=name)


def distance_phrase(rng: random.Random, length: float) -> str:
    """How far a move goes, in words that hold for `length` metres."""
    metres = round(length)
    if metres <= 2:
        return pick(rng, P.FEW)
    if metres > 12:
        return pick(rng, P.FAR)
    if rng.random() < 0.3 and round(length / 0.75) < len(P.NUMBERS):
        return pick(rng, P.STEPS).format(n=P.NUMBERS[round(length / 0.75)])
    return pick(rng, P.DISTANCE).format(n=P.NUMBERS[metres])


def motion_phrase(rng: random.Random, house: House, move: Move, first: bool, detail: Detail = _PLAIN) -> str:
    rooms = house.layout.rooms
    if move.stairs is not None:
        text = pick(rng, P.STAIRS[move.stairs])
        if move.room_to != move.room_from and rooms[move.room_to].kind != "stairs" and rng.random() < 0.5:
            text += " and " + pick(rng, P.ENTER).format(r=room_word(rng, house, move.room_to, detail))
        return text
    if move.room_to != move.room_from:
        to_kind, from_kind = rooms[move.room_to].kind, rooms[move.room_from].kind
        to_word = room_word(rng, house, move.room_to, detail)
        from_word = room_word(rng, house, move.room_from, detail)
        if to_kind == "stairs":
            return pick(rng, P.TO_STAIRS)
        choice = rng.random()
        if to_kind == "hallway" and choice < 0.4:
            return pick(rng, P.EXIT).format(r=from_word) + rng.choice(("", f" into the {to_word}"))
        if first and choice < 0.5 and from_kind != "hallway":
            return pick(rng, P.EXIT).format(r=from_word)
        if choice < 0.1 and from_kind != "hallway":
            return pick(rng, P.EXIT).format(r=from_word) + " and " + pick(rng, P.ENTER).format(r=to_word)
        if choice > 0.95:
            return f"{pick(rng, P.FORWARD)} and {pick(rng, P.ARRIVE).format(r=to_word)}"
        return pick(rng, P.ENTER).format(r=to_word)
    kind = rooms[move.room_from].kind
    if kind == "hallway" and rng.random() < 0.6:
        text = pick(rng, P.ALONG).format(r=room_word(rng, house, move.room_from, detail))
    elif kind != "stairs" and rng.random() < 0.15:
        text = pick(rng, P.CROSS).format(r=room_word(rng, house, move.room_from, detail))
    else:
        text = pick(rng, P.FORWARD, 7, 0.5)
        roll = rng.random()
        if roll < detail.distance:
            return f"{text} {distance_phrase(rng, move.length)}"
        if roll > 0.95:
            return f"{text} {pick(rng, P.ADVERB)}"
    return text


def _where(house: House, k: int) -> str:
    """Where an object stands in its room: 'corner', 'wall' or 'middle'."""
    obj, room = house.objects[k], house.layout.rooms[house.objects[k].room]
    cx, cy = obj.centre[0], obj.centre[1]
    near_x = min(cx - room.x0, room.x1 - cx) - obj.size[0] / 2 < 0.4
    near_y = min(cy - room.y0, room.y1 - cy) - obj.size[1] / 2 < 0.4
    return "corner" if near_x and near_y else "wall" if near_x or near_y else "middle"


def scene_sentence(rng: random.Random, house: House, room: int, detail: Detail) -> str | None:
    """'there is a wooden bench against the wall': an object of `room` and where it is."""
    candidates = [k for k, obj in enumerate(house.objects) if obj.room == room and obj.name not in NOT_LANDMARKS]
    if not candidates:
        return None
    k = rng.choice(candidates)
    obj = house.objects[k]
    name = spoken_name(rng, obj.name)
    if obj.attribute and rng.random() < 0.6:
        name = f"{obj.attribute} {name}"
    article = "an" if name[0] in "aeiou" else "a"
    where = pick(rng, P.WHERE[_where(house, k)])
    return pick(rng, P.SCENE).format(a=article, o=name, w=where)


def _tail(rng: random.Random, move: Move, detail: Detail) -> str:
    """The landmarks of a move (in path order), or a count of what it passes."""
    landmarks = move.landmarks[:1] if move.landmarks and rng.random() < detail.landmark else []
    if landmarks and len(move.landmarks) > 1 and rng.random() < detail.second_landmark:
        landmarks.append(move.landmarks[1])
    if not landmarks:
        if move.passed is not None and rng.random() < detail.count:
            name, n = move.passed
            return " " + pick(rng, P.COUNT).format(n=P.NUMBERS[min(n, 20)], o=plural(display_name(name)))
        return ""
    if landmarks[0].side != "ahead" and rng.random() < 0.08:
        seen = pick(rng, P.SEE).format(o=object_words(rng, landmarks[0], detail), s=landmarks[0].side)
        return ". " + seen
    tail = " " + landmark_phrase(rng, landmarks[0], detail)
    if len(landmarks) > 1:
        tail += " and " + landmark_phrase(rng, landmarks[1], detail)
    if tail.startswith((" passing", " with", " keeping", " leaving", " so that", " going", " walking")):
        tail = "," + tail
    return tail


def move_segment(rng: random.Random, house: House, move: Move, first: bool, detail: Detail) -> str:
    """One move in words: a turn, a motion and maybe a landmark, in one of several orders."""
    turn = turn_phrase(rng, move.turn)
    changes_room = move.room_to != move.room_from or move.stairs is not None
    tail = _tail(rng, move, detail)
    if turn is not None and not changes_room and not tail and not first and rng.random() > detail.filler:
        return turn  # a turn within a room: "turn left" says it all
    motion = motion_phrase(rng, house, move, first, detail)
    if turn is None:
        if first and rng.random() < detail.straight and not changes_room:
            return pick(rng, P.STRAIGHT) + tail
        return motion + tail
    anchor = move.turn_landmark
    structure = rng.random()
    if first:
        start_room = room_word(rng, house, move.room_from, detail)
        if structure < 0.08:
            return f"after you {turn}, {motion}{tail}"
        if structure < 0.12:
            return f"you are in the {start_room}. {turn} and {motion}{tail}"
        if structure < 0.17:
            return f"from the {start_room}, {turn} and {motion}{tail}"
        if structure < 0.2:
            return f"starting in the {start_room}, {turn} and {motion}{tail}"
        if structure < 0.24:
            return f"once you {turn}, {motion}{tail}"
        structure = rng.random()
    if anchor is not None and rng.random() < detail.anchor:
        anchor_name = object_words(rng, anchor, detail)
        if structure < 0.45:
            return f"{turn} at the {anchor_name} and {motion}{tail}"
        if structure < 0.7:
            return f"when you reach the {anchor_name}, {turn} and {motion}{tail}"
        return f"once you get to the {anchor_name}, {turn}, then {motion}{tail}"
    if move.stairs is None and move.room_to != move.room_from and structure < 0.45:
        into = room_word(rng, house, move.room_to, detail)
        if house.layout.rooms[move.room_to].kind == "stairs":
            return f"{turn} {rng.choice(('to', 'towards'))} the stairs{tail}"
        return f"{turn} {rng.choice(('into', 'into', 'into', 'and enter', 'to go into', 'to'))} the {into}{tail}"
    if structure < 0.55:
        return f"{turn} and {motion}{tail}"
    if structure < 0.7:
        return f"{turn}, then {motion}{tail}"
    if structure < 0.8:
        return f"{turn} and {rng.choice(('then', 'immediately', 'now', 'just'))} {motion}{tail}"
    return f"{turn}. {motion}{tail}"


def stop_segment(rng: random.Random, house: House, stop: Stop, detail: Detail) -> str:
    room = room_word(rng, house, stop.room, detail)
    verb = pick(rng, P.STOP_VERB)
    if stop.at_door and rng.random() < 0.5:
        text = pick(rng, P.STOP_DOOR).format(r=room)
    elif stop.landmark is not None and rng.random() < 0.85:
        text = pick(rng, P.STOP_OBJECT, 8, 0.6).format(o=object_words(rng, stop.landmark, detail), v=verb)
        if rng.random() < detail.stop_room:
            where = (" on the {r}", " at the top of the {r}") if house.layout.rooms[stop.room].kind == "stairs" \
                else (" in the {r}", " inside the {r}", " of the {r}")
            text += rng.choice(where).format(r=room)
    elif house.layout.rooms[stop.room].kind == "stairs":
        text = pick(rng, P.STOP_STAIRS)
    else:
        text = pick(rng, P.STOP_ROOM).format(r=room)
    if text.startswith(("stop ", "halt ")) and rng.random() < 0.06:
        text += pick(rng, P.STOP_SUFFIX)
    return text


def segments(rng: random.Random, house: House, route: Route, detail: Detail) -> list[str]:
    """Clauses in path order: one per move, then the stop."""
    out = []
    for k, move in enumerate(route.moves):
        minor = k > 0 and move.room_to == move.room_from and move.stairs is None
        if minor and rng.random() > detail.keep_minor:
            continue
        segment = move_segment(rng, house, move, k == 0, detail)
        kind = house.layout.rooms[move.room_to].kind
        if move.room_to != move.room_from and kind not in ("hallway", "stairs") and rng.random() < detail.count * 0.4:
            scene = scene_sentence(rng, house, move.room_to, detail)
            if scene is not None:
                segment += ". " + scene
        out.append(segment)
    if out and rng.random() < 0.06 and not out[0].startswith(("you ", "from ", "after ", "starting ", "once ")):
        out[0] = pick(rng, P.FIRST) + out[0]
    stop = stop_segment(rng, house, route.stop, detail)
    if len(out) >= 2 and rng.random() < 0.06:
        stop = pick(rng, P.LAST) + stop
    out.append(stop)
    return out


def _capitalise_sentences(text: str) -> str:
    parts = text.split(". ")
    return ". ".join(p[:1].upper() + p[1:] for p in parts)


def assemble(rng: random.Random, clauses: list[str]) -> str:
    """Clauses joined into sentences, R2R-like ('Turn left and ... . Stop at the sink. ')."""
    text = clauses[0]
    for clause in clauses[1:]:
        text += pick(rng, P.JOINERS, 9, 0.75) + clause
    text = _capitalise_sentences(text)
    if rng.random() < 0.12:
        text = text[:1].lower() + text[1:]
    return text + (". " if rng.random() < 0.6 else ".")


def instructions(rng: random.Random, house: House, route: Route, count: int = 3) -> list[str]:
    """`count` instructions for one route, each at a different level of detail."""
    details = list(DETAILS)
    rng.shuffle(details)
    return [assemble(rng, segments(rng, house, route, details[k % len(details)])) for k in range(count)]
