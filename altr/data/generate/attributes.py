"""Colours, materials, sizes and styles of objects and rooms, drawn once per instance.

An object's or room's attribute is stored with it (SceneObject.attribute, House.room_attributes),
so every instruction that mentions the same sofa calls it "the grey leather sofa" or plainly
"the sofa", never "the red sofa". The pools depend on what the thing is, so a plant is
"potted" and a fridge "stainless steel", not the other way round. REVERIE object names stay
plain ("sofa", "bath#cabinet"), as in the real files.
"""

from __future__ import annotations

import random

COLOURS = ("white", "black", "brown", "grey", "gray", "blue", "red", "green", "yellow", "beige", "cream", "orange",
           "pink", "purple", "tan", "dark", "light", "navy", "maroon", "golden", "ivory", "teal", "turquoise",
           "olive", "burgundy", "charcoal", "peach", "lavender", "bronze", "copper", "pale", "bright", "off white",
           "dark brown", "light blue", "dark green", "multicolored")
SIZES = ("large", "small", "big", "tall", "short", "long", "little", "huge", "low", "wide", "tiny", "giant",
         "massive", "miniature", "narrow", "thin", "thick", "oversized", "medium sized")
SHAPES = ("round", "square", "rectangular", "oval")
STYLES = ("old", "modern", "antique", "vintage", "ornate", "simple", "fancy", "colorful", "decorative", "classic",
          "contemporary", "traditional", "elegant", "plain", "sleek", "rustic", "retro", "industrial", "painted",
          "carved", "polished", "shiny", "worn")
HARD = ("wooden", "wood", "metal", "glass", "marble", "oak", "stone", "brass", "plastic", "granite", "iron",
        "ceramic", "porcelain", "bamboo", "concrete", "cast iron", "mirrored", "frosted glass", "pine", "walnut",
        "cherry wood", "mahogany", "tiled", "chrome")
SOFT = ("leather", "fabric", "velvet", "striped", "patterned", "floral", "plaid", "wicker", "cushioned",
        "upholstered", "suede", "linen", "wool", "cotton", "silk", "rattan", "comfy", "plush", "fluffy", "checkered")
APPLIANCE = ("stainless steel", "silver", "white", "black", "steel", "chrome", "new", "grey", "old", "modern",
             "compact", "flat screen", "digital", "electric")
ART = ("framed", "abstract", "colorful", "large", "small", "black and white", "square", "oval", "landscape",
       "portrait", "oil", "canvas", "gilded", "modern", "family", "floral", "round", "rectangular", "vintage")
GREEN = ("potted", "tall", "green", "leafy", "small", "large", "hanging", "fake", "flowering", "bushy", "tropical",
         "artificial", "little")

_SOFT_WORDS = ("sofa", "couch", "armchair", "chair", "ottoman", "beanbag", "bed", "pillow", "rug", "curtain", "cushion",
               "blanket", "towel", "recliner", "loveseat", "runner", "mat", "tablecloth", "footstool", "hamper",
               "sectional", "chaise", "hammock", "robe", "doormat", "seats", "coats")
_APPLIANCE_WORDS = ("stove", "fridge", "microwave", "dishwasher", "oven", "washing", "dryer", "heater", "tv",
                    "toaster", "kettle", "freezer", "hood", "maker", "computer", "monitor", "printer", "furnace",
                    "treadmill", "machine", "bike", "speaker", "projector", "cooler", "jukebox", "mower", "laptop",
                    "keyboard", "copier", "shredder", "blender", "mixer", "subwoofer", "elliptical",
                    "generator", "typewriter")
_ART_WORDS = ("picture", "painting", "photo", "mirror", "decoration", "clock", "statue", "whiteboard", "board",
              "poster", "sculpture", "map", "calendar", "sign")
_GREEN_WORDS = ("plant", "flower")
_HARD_WORDS = ("table", "desk", "cabinet", "shelf", "shelves", "dresser", "bench", "nightstand", "wardrobe",
               "bookshelf", "sideboard", "counter", "stool", "door", "doorway", "console", "drawers", "island",
               "vanity", "rack", "stand", "buffet", "column", "railing", "fence", "ladder", "sink", "bathtub",
               "locker", "crib", "archway", "workbench", "bin", "can", "basket", "fireplace", "chest", "lamp",
               "bookcase", "hutch", "pantry", "mantel", "headboard", "planter", "bucket", "safe", "tank", "box",
               "vase", "bowl", "pot", "globe", "swing", "grill", "piano", "car", "bicycle", "toolbox", "window")

# Room-instance attributes: some per room type, the rest for any room.
ROOM_ANY = ("small", "large", "big", "bright", "carpeted", "spacious", "open", "tiled", "empty", "narrow", "cozy",
            "sunny", "dark", "little", "huge", "wide", "quiet", "white", "wooden floored", "cluttered", "tidy")
ROOM_SPECIFIC = {
    "bedroom": ("master", "guest", "spare", "kids", "main", "second"),
    "bathroom": ("master", "guest", "main", "tiled", "white"),
    "hallway": ("long", "narrow", "short", "wide", "main", "upstairs"),
    "kitchen": ("modern", "main", "white", "open"),
    "living": ("main", "formal", "sunken"),
    "porch": ("front", "back", "covered", "wooden", "outdoor"),
    "balcony": ("outdoor", "covered", "small"),
    "office": ("home", "small", "quiet"),
    "stairs": ("wooden", "carpeted", "spiral", "main", "narrow"),
    "dining": ("formal", "main"),
    "entryway": ("main", "front", "grand"),
}


def _pool(name: str) -> tuple[str, ...]:
    words = name.split("#")
    for group_words, pool in ((_GREEN_WORDS, GREEN), (_ART_WORDS, ART), (_APPLIANCE_WORDS, APPLIANCE),
                              (_SOFT_WORDS, SOFT + COLOURS), (_HARD_WORDS, HARD + COLOURS + STYLES + SHAPES)):
        if any(w in group_words for w in words):
            return pool
    return COLOURS + STYLES


def object_attribute(rng: random.Random, name: str) -> str:
    """'' (a quarter of objects) or one or two words for this instance ('large wooden')."""
    roll = rng.random()
    if roll < 0.25:
        return ""
    word = rng.choice(_pool(name))
    if roll > 0.8:
        size = rng.choice(SIZES)
        if size != word and size not in word:
            return f"{size} {word}"
    return word


def room_attributes(rng: random.Random, kinds: list[str]) -> list[str]:
    """One attribute (or '') per room, for rooms of the given kinds, in order."""
    out = []
    for kind in kinds:
        if rng.random() < 0.45:
            out.append("")
            continue
        specific = ROOM_SPECIFIC.get(kind, ())
        pool = specific if specific and rng.random() < 0.6 else ROOM_ANY
        out.append(rng.choice(pool))
    return out
