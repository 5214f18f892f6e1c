"""The instruction grammar's word tables: synonyms for motions, turns, stops, prepositions and
connectives, in rough order of how often people use them (`pick` favours early entries, so
the word counts fall off like R2R's instead of being flat).

Placeholders: {d} a side ("left"), {r} a room phrase, {o} an object phrase, {s} a side,
{n} a number word, {v} a stop verb.
"""

from __future__ import annotations

import random


def pick(rng: random.Random, table: tuple[str, ...], common: int = 0, p_common: float = 0.0) -> str:
    """An entry of `table`, early ones more often (P(index < k) = (k / len) ** (2 / 3)); with
    probability `p_common` one of the first `common` entries (the short, everyday ones)."""
    if common and rng.random() < p_common:
        table = table[:common]
    return table[min(int(len(table) * rng.random() ** 1.5), len(table) - 1)]


NUMBERS = ("zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten", "eleven",
           "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen", "eighteen", "nineteen", "twenty")
ORDINALS = ("", "first", "second", "third", "fourth", "fifth")

WALK = ("walk", "go", "head", "continue", "proceed", "move", "keep walking", "make your way", "keep going",
        "carry on", "travel", "step", "advance", "stroll", "keep moving", "wander", "hurry", "press on", "venture")
STRAIGHT = ("go straight", "walk straight", "continue straight", "keep going straight", "head straight",
            "walk straight ahead", "go straight ahead", "proceed straight", "move straight ahead",
            "head straight forward", "walk directly ahead", "go directly forward")
FORWARD = ("walk forward", "go straight ahead", "continue forward", "keep walking", "move forward", "walk ahead",
           "go forward", "proceed forward", "keep going forward", "head forward", "continue ahead",
           "walk on", "carry on forward", "keep moving forward", "step forward", "advance forward",
           "continue walking", "go on ahead", "proceed ahead")
SLIGHT = ("veer {d}", "bear {d}", "turn slightly {d}", "go slightly {d}", "make a slight {d}",
          "turn slightly to the {d}", "bear to the {d}", "veer to your {d}", "curve {d}", "angle {d}",
          "turn a little to the {d}", "go a little {d}", "slightly turn {d}", "drift {d}")
TURN = ("turn {d}", "make a {d}", "take a {d}", "turn to the {d}", "go {d}", "hang a {d}", "turn to your {d}",
        "make a {d} turn", "take a {d} turn", "swing {d}", "hook a {d}", "head {d}", "turn {d} again",
        "pivot {d}", "turn towards your {d}", "rotate to the {d}", "make a quick {d}", "take an immediate {d}",
        "turn to your {d} hand side", "face {d}")
SHARP = ("make a sharp {d}", "turn sharply {d}", "take a hard {d}", "turn hard {d}", "make a hard {d}",
         "turn sharp {d}", "take a sharp {d} turn", "make a very sharp {d}", "swing hard to the {d}",
         "turn almost completely {d}")
AROUND = ("turn around", "turn around", "turn back", "make a u-turn", "turn all the way around",
          "turn around completely", "spin around", "do a u-turn", "turn yourself around", "reverse direction",
          "turn to face the opposite way", "face the other direction", "turn about")
ENTER = ("enter the {r}", "go into the {r}", "walk into the {r}", "head into the {r}", "step into the {r}",
         "go through the doorway into the {r}", "walk through the door into the {r}", "continue into the {r}",
         "go in the {r}", "go to the {r}", "walk to the {r}", "proceed into the {r}", "move into the {r}",
         "make your way into the {r}", "pass through the doorway into the {r}", "cross into the {r}",
         "head to the {r}", "walk over to the {r}", "go inside the {r}", "step inside the {r}",
         "come into the {r}", "travel into the {r}", "wander into the {r}", "duck into the {r}",
         "go through the open door to the {r}", "walk through the archway into the {r}")
EXIT = ("exit the {r}", "leave the {r}", "walk out of the {r}", "go out of the {r}", "step out of the {r}",
        "head out of the {r}", "get out of the {r}", "exit out of the {r}", "move out of the {r}",
        "come out of the {r}", "walk out the door of the {r}", "go out the doorway of the {r}")
ALONG = ("walk down the {r}", "go down the {r}", "walk along the {r}", "continue down the {r}",
         "walk through the {r}", "head down the {r}", "proceed down the {r}", "follow the {r}",
         "go along the {r}", "move down the {r}", "travel down the {r}", "walk the length of the {r}",
         "continue along the {r}", "keep going down the {r}", "make your way down the {r}")
CROSS = ("walk across the {r}", "cross the {r}", "go across the {r}", "walk through the {r}",
         "continue through the {r}", "head across the {r}", "pass through the {r}", "move across the {r}")
TO_STAIRS = ("walk to the stairs", "go to the stairs", "head towards the stairs", "walk over to the staircase",
             "approach the stairs", "make your way to the staircase", "go towards the steps",
             "head for the stairway", "walk up to the bottom of the stairs")
STAIRS = {
    "up": ("go up the stairs", "walk up the stairs", "climb the stairs", "head upstairs", "take the stairs up",
           "walk up the staircase", "go up the steps", "climb up the staircase", "go upstairs",
           "ascend the stairs", "walk up the flight of stairs", "go up one flight of stairs",
           "climb the steps to the top", "take the staircase up", "walk upstairs", "go up to the next floor",
           "go all the way up the stairs", "climb to the top of the stairs"),
    "down": ("go down the stairs", "walk down the stairs", "head downstairs", "take the stairs down",
             "walk down the staircase", "go down the steps", "descend the stairs", "go downstairs",
             "walk downstairs", "go down one flight of stairs", "take the staircase down",
             "walk down the flight of stairs", "head down the steps", "go all the way down the stairs",
             "go down to the lower floor", "walk down to the bottom of the stairs"),
}
PASS_SIDE = ("passing the {o} on your {s}", "with the {o} on your {s}", "keeping the {o} on your {s}",
             "with the {o} to your {s}", "keeping the {o} to your {s}", "so that the {o} is on your {s}",
             "leaving the {o} on your {s}", "past the {o} on your {s}", "going past the {o} on your {s}",
             "walking by the {o} on your {s}")
PASS = ("past the {o}", "by the {o}", "beyond the {o}", "alongside the {o}", "beside the {o}",
        "around the {o}", "next to the {o}", "passing the {o}", "going by the {o}", "along the {o}")
TOWARDS = ("towards the {o}", "to the {o}", "up to the {o}", "toward the {o}", "in the direction of the {o}",
           "until you reach the {o}", "until you get to the {o}", "straight to the {o}", "heading for the {o}",
           "over to the {o}", "approaching the {o}", "until you are in front of the {o}", "to face the {o}")
SEE = ("you will see the {o} on your {s}", "there is the {o} on your {s}", "you will pass the {o} on your {s}",
       "the {o} will be on your {s}", "you should see the {o} to your {s}", "look for the {o} on your {s}",
       "notice the {o} on your {s}")
COUNT = ("past the {n} {o}", "past {n} {o}", "by the {n} {o}", "passing {n} {o}", "beyond the {n} {o}")
ORDINAL = ("at the {n} {o} on your {s}", "when you reach the {n} {o} on your {s}",
           "once you pass the {n} {o} on the {s}", "just after the {n} {o} on your {s}")
NEAR = (" near the {o}", " next to the {o}", " by the {o}", " beside the {o}", " close to the {o}",
        " across from the {o}", " opposite the {o}", " in front of the {o}", " with the {o} beside it")
DISTANCE = ("about {n} meters", "around {n} meters", "roughly {n} meters", "{n} meters", "about {n} metres",
            "approximately {n} meters", "{n} or so meters")
STEPS = ("about {n} steps", "{n} steps", "around {n} steps", "roughly {n} paces", "{n} paces")
FEW = ("a few steps", "a couple of steps", "a short distance", "a little way", "a bit", "a few feet",
       "just a few steps", "a little further")
FAR = ("all the way", "a long way", "a good distance", "to the very end", "quite a way", "the whole way")
STOP_VERB = ("stop", "wait", "stand", "halt", "pause", "come to a stop", "remain", "stay")
STOP_OBJECT = ("{v} next to the {o}", "{v} in front of the {o}", "{v} by the {o}", "{v} near the {o}",
               "stop when you reach the {o}", "{v} beside the {o}", "{v} at the {o}", "stop just past the {o}",
               "stop once you get to the {o}", "stop right in front of the {o}", "{v} directly in front of the {o}",
               "stop just before the {o}", "stop when you are next to the {o}", "{v} close to the {o}",
               "stop as soon as you reach the {o}", "your destination is next to the {o}",
               "you are done when you reach the {o}", "stop with the {o} in front of you",
               "stop facing the {o}", "stop to the side of the {o}", "{v} alongside the {o}",
               "the goal is beside the {o}", "end next to the {o}", "finish by the {o}",
               "stop when the {o} is right in front of you")
STOP_ROOM = ("stop in the {r}", "wait in the {r}", "stop once you are in the {r}", "stop inside the {r}",
             "wait inside the {r}", "stop in the middle of the {r}", "stand in the {r}", "stop in the center of the {r}",
             "stop just inside the {r}", "wait once you enter the {r}", "stop as soon as you enter the {r}",
             "halt in the {r}", "you are done once you are inside the {r}", "stop right inside the {r}",
             "your goal is the {r}", "the {r} is your destination", "stop at the near end of the {r}")
STOP_DOOR = ("stop in the doorway of the {r}", "wait at the entrance to the {r}", "stop in the doorway to the {r}",
             "stop at the door of the {r}", "wait in the doorway of the {r}", "stop at the entrance of the {r}",
             "stand in the doorway to the {r}", "stop at the threshold of the {r}",
             "stop right at the door to the {r}", "wait just outside the {r}")
STOP_STAIRS = ("stop on the stairs", "wait at the stairs", "stop at the top of the stairs", "stop on the landing",
               "wait on the top step", "stop at the top of the staircase", "stand at the top of the stairs",
               "stop at the bottom of the stairs", "wait near the stairs")
STOP_SUFFIX = (" and wait there", " and wait", ". You are done", ". That is your destination", ". Wait there",
               ". You have arrived", " and stay there", ". This is the goal", ". You're done", " and stand still",
               ". That's it", ". That is where you end")
JOINERS = (". ", ". ", ". ", ", then ", " and ", ", ", " then ", ". Then ", " and then ", ". Next, ",
           ". After that, ", ", and then ", ". Now ", ". From there, ", ". Afterwards, ", "; then ",
           ". Once there, ", ", after that ", ". Next ", ". Now, ")
FIRST = ("first, ", "first ", "to start, ", "to begin, ", "from the start, ")
LAST = ("finally, ", "then ", "lastly, ", "and finally ", "at last, ", "now ", "once there, ")
ADVERB = ("slowly", "carefully", "quickly", "straight away", "right away", "immediately", "directly", "briefly",
          "steadily", "gradually", "cautiously", "a little")
# Where a room leads ("... and you will find yourself in the kitchen").
ARRIVE = ("you will find yourself in the {r}", "you should now be in the {r}", "you will end up in the {r}",
          "this will take you into the {r}", "you will come to the {r}", "you will arrive in the {r}",
          "you will be in the {r}", "this leads into the {r}", "you'll reach the {r}", "you will enter the {r}")
# An object of the room entered and where it stands ({w}: "in the corner").
SCENE = ("there is {a} {o} {w}", "you will see {a} {o} {w}", "you'll notice {a} {o} {w}", "the room has {a} {o} {w}",
         "there should be {a} {o} {w}", "you can see {a} {o} {w}", "look for {a} {o} {w}")
WHERE = {
    "corner": ("in the corner", "in one corner", "tucked in the corner", "in a corner of the room"),
    "wall": ("against the wall", "along the wall", "against one wall", "up against the wall", "by the wall",
             "on the wall"),
    "middle": ("in the middle of the room", "in the center of the room", "in the centre", "in the middle",
               "near the center", "standing in the middle"),
}
# Other words for some objects (used now and then instead of the REVERIE name).
OBJECT_SYNONYMS = {
    "fridge": ("refrigerator", "icebox"), "couch": ("sofa", "settee"), "sofa": ("couch", "settee"),
    "tv": ("television", "tv screen", "flat screen"), "rug": ("carpet", "area rug", "mat"),
    "curtain": ("drapes", "curtains", "window curtain"), "sink": ("basin", "washbasin"),
    "bathtub": ("tub", "bath tub", "soaking tub"), "counter": ("countertop", "kitchen counter", "work surface"),
    "nightstand": ("night stand", "bedside table", "night table"), "wardrobe": ("armoire", "clothes cabinet"),
    "bookshelf": ("bookcase", "book shelf", "shelves of books"), "armchair": ("easy chair", "arm chair"),
    "ottoman": ("footrest", "pouf"), "fireplace": ("hearth", "fire place", "mantelpiece"),
    "stove": ("range", "cooktop", "stovetop"), "painting": ("artwork", "art", "canvas"),
    "picture": ("framed picture", "photograph", "print", "wall art"), "plant": ("houseplant", "potted plant"),
    "trash#can": ("garbage can", "bin", "waste bin"), "toilet": ("commode", "toilet bowl"),
    "car": ("vehicle", "automobile"), "bicycle": ("bike", "cycle"), "treadmill": ("running machine",),
    "dresser": ("chest of drawers", "bureau"), "desk": ("writing table", "work desk"),
    "door": ("doorway", "wooden door"), "window": ("windows", "window pane"), "lamp": ("table lamp", "reading lamp"),
    "dining#table": ("table", "dinner table"), "dining#chair": ("chair", "dining room chair"),
    "coffee#table": ("low table", "center table"), "washing#machine": ("washer", "laundry machine"),
    "dryer": ("clothes dryer", "tumble dryer"), "cabinet": ("cupboard", "storage cabinet"),
    "kitchen#cabinet": ("cupboards", "kitchen cupboard"), "stair#railing": ("banister", "railing"),
    "bed": ("double bed", "queen bed"), "mirror": ("looking glass", "wall mirror"),
    "office#chair": ("desk chair", "swivel chair"), "shower#curtain": ("shower drape",),
    "pool#table": ("billiard table", "snooker table"), "bench": ("seat", "bench seat"),
    "front#door": ("main door", "entrance door", "front entrance"), "vase": ("flower vase", "urn"),
    "side#table": ("end table", "small table"), "bar#stool": ("stool", "high stool"),
    "wine#rack": ("wine shelf", "bottle rack"), "hot#tub": ("jacuzzi", "spa tub"), "railing": ("rail", "handrail"),
    "clothes": ("clothing", "hanging clothes", "outfits"), "shelf": ("shelving", "ledge"),
    "shelves": ("shelving unit", "storage shelves"), "towel": ("hand towel", "bath towel"),
    "computer": ("pc", "desktop computer"), "bookcase": ("bookshelf", "shelves"),
    "chandelier": ("hanging light",), "microwave": ("microwave oven",), "sideboard": ("credenza", "buffet"),
    "coat#rack": ("coat stand", "hat stand"), "garage#door": ("roll up door", "overhead door"),
    "kitchen#island": ("island", "center island"), "reading#chair": ("reading armchair",),
    "dartboard": ("dart board", "darts board"), "water#heater": ("boiler", "hot water tank"),
    "weight#bench": ("workout bench", "lifting bench"), "exercise#bike": ("stationary bike", "spin bike"),
    "patio#table": ("outdoor table", "garden table"), "outdoor#chair": ("patio chair", "garden chair", "lawn chair"),
    "grill": ("barbecue", "bbq"), "bar#counter": ("bar top",), "umbrella#stand": ("umbrella holder",),
    "globe": ("world globe",), "printer": ("copy machine",), "filing#cabinet": ("file cabinet",),
    "laundry#basket": ("hamper", "clothes basket"), "ironing#board": ("iron board",),
    "console#table": ("hall table", "narrow table"), "statue": ("figure", "bust"), "column": ("pillar", "post"),
    "speaker": ("loudspeaker", "speaker stand"), "beanbag": ("bean bag", "bean bag chair"),
    "piano": ("upright piano", "keyboard"), "cushion": ("throw pillow",), "wall#sconce": ("sconce",),
}
