"""The embedded world's content: object visibility against geometry, instruction statistics
and grounding, the vocabulary rule, the augmented set's graded quality, and whether houses are
big enough for the paper's negative mining."""

from __future__ import annotations

import json
import math
from collections import Counter, deque
from pathlib import Path

import numpy as np
import pytest

import altr_core
from altr.data.generate import build_houses, generate_world, get_size
from altr.data.generate.catalogue import ROOM_KINDS, display_name
from altr.data.vocab import Vocab, tokenize


@pytest.fixture(scope="module")
def world_dir(tmp_path_factory) -> Path:
    return generate_world(tmp_path_factory.mktemp("gen") / "world", size="smoke", seed=0)


@pytest.fixture(scope="module")
def houses():
    return {h.scan: h for h in build_houses(get_size("smoke"), 0).houses}


@pytest.fixture(scope="module")
def world(world_dir):
    return altr_core.load_world(world_dir / "connectivity")


def _load(root: Path, name: str) -> list[dict]:
    return json.loads((root / "R2R" / f"R2R_{name}.json").read_text())


def _round_away(x: float) -> int:
    """Rust's f64::round: halves away from zero (Python's round sends halves to even)."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def _view_index(dx: float, dy: float, dz: float) -> int:
    return _view_index_from_angles(math.atan2(dx, dy), math.atan2(dz, math.hypot(dx, dy)))


def _view_index_from_angles(heading: float, elevation: float) -> int:
    """REFERENCE.md's view rule as the Rust core computes it (heading in [0, 2 pi), halves
    rounded away from zero), written out again independently of the generator."""
    if heading < 0:
        heading += 2 * math.pi
    if heading >= 2 * math.pi:
        heading -= 2 * math.pi
    level = min(2, max(0, _round_away(elevation / (math.pi / 6)) + 1))
    return 12 * level + _round_away(heading / (math.pi / 6)) % 12


def _bins(rel: np.ndarray) -> set[int]:
    return {_view_index(dx, dy, dz) for dx, dy, dz in rel}


def _core_direction(tmp_path: Path, offset: tuple[float, float, float]):
    """The core's Navigable from a viewpoint to a neighbour at `offset` (a two-viewpoint scan)."""
    records = []
    for i, pos in enumerate(((0.0, 0.0, 0.0), offset)):
        records.append({"image_id": f"v{i}", "pose": [1, 0, 0, pos[0], 0, 1, 0, pos[1], 0, 0, 1, pos[2], 0, 0, 0, 1],
                        "included": True, "visible": [True, True], "unobstructed": [i == 1, i == 0],
                        "height": 1.5})
    (tmp_path / "s_connectivity.json").write_text(json.dumps(records))
    (tmp_path / "scans.txt").write_text("s\n")
    (nav,) = altr_core.load_world(tmp_path).navigable("s", "v0")
    return nav


def _on_half(tmp_path: Path, offset: list[float], axis: int, which: str):
    """Nudge offset[axis] by single ulps until the core's heading or elevation (`which`) is
    exactly on a half bin (k + 0.5 of 30 degrees); the core's Navigable there."""
    base = offset[axis]
    for k in range(200):
        step = (k + 1) // 2 * (1 if k % 2 else -1)
        value = base
        for _ in range(abs(step)):
            value = math.nextafter(value, math.copysign(math.inf, step))
        offset[axis] = value
        nav = _core_direction(tmp_path, tuple(offset))
        ratio = getattr(nav, which) / (math.pi / 6)
        if ratio == math.floor(ratio) + 0.5:
            return nav
    raise AssertionError(f"no exact half bin near {offset}")


def test_view_bins_round_halves_away_from_zero_like_the_core(tmp_path):
    """At exact 15 degree boundaries the generator's binning rule gives the Rust core's
    view_index (round half away from zero), not numpy's round half to even."""
    from altr.data.generate.objects import round_half_away, view_index_of

    assert round_half_away(np.array([0.5, 1.5, 2.5, -0.5, -1.5, 0.49, -0.51])).tolist() == [
        1, 2, 3, -1, -2, 0, -1]
    bin_ = math.pi / 6
    cases = []
    for k in (0, 2, 11):  # headings of 15, 75 and 345 degrees
        h = (k + 0.5) * bin_
        cases.append(_on_half(tmp_path, [2 * math.sin(h), 2 * math.cos(h), 0.0], 0, "heading"))
    for k in (0, -1):  # elevations of +15 and -15 degrees
        e = (k + 0.5) * bin_
        cases.append(_on_half(tmp_path, [0.0, 2 * math.cos(e), 2 * math.sin(e)], 2, "elevation"))
    for nav in cases:
        ours = int(view_index_of(np.array(nav.heading), np.array(nav.elevation)))
        assert ours == nav.view_index == _view_index_from_angles(nav.heading, nav.elevation)
    # Half to even would give 12 (not 13) at 15 degrees, 14 (not 15) at 75 degrees and 12
    # (not 0) at -15 degrees elevation.
    assert [nav.view_index for nav in cases] == [13, 15, 12, 24, 0]


def _dense_box(obj, per_axis: int = 9) -> np.ndarray:
    steps = np.linspace(-0.5, 0.5, per_axis)
    grid = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.asarray(obj.centre) + grid * np.asarray(obj.size)


def test_object_visibility_is_consistent_with_geometry(world_dir, houses):
    checked = 0
    for house in houses.values():
        by_id = {o.object_id: o for o in house.objects}
        for vp in house.viewpoints:
            path = world_dir / "REVERIE" / "BBox" / f"{house.scan}_{vp.image_id}.json"
            if not vp.included:
                assert not path.exists()
                continue
            listed = json.loads(path.read_text())[vp.image_id]
            camera = np.array(vp.position)
            for object_id, entry in listed.items():
                obj = by_id[object_id]
                assert entry["name"] == obj.name
                assert np.linalg.norm(np.asarray(obj.centre) - camera) <= 3.0
                assert obj.room in vp.sees
                views = entry["visible_pos"]
                assert views == sorted(set(views)) and all(0 <= v < 36 for v in views)
                assert len(entry["bbox2d"]) == len(views)
                # Every listed view's bin contains the direction of some point of the box.
                assert set(views) <= _bins(_dense_box(obj) - camera), (house.scan, object_id)
                centre_bin = next(iter(_bins((np.asarray(obj.centre) - camera)[None])))
                for view, (x, y, w, h) in zip(views, entry["bbox2d"], strict=True):
                    assert 0 <= x and 0 <= y and w >= 1 and h >= 1 and x + w <= 640 and y + h <= 480
                    if view == centre_bin:
                        # The centre projects inside its own bin's view, so its box is there.
                        assert w * h > 0
                checked += 1
            # Completeness: every object within 3 m in a room this viewpoint sees is listed
            # (unless none of it projects into any of its bins' views).
            near = [o for o in house.objects if o.room in vp.sees
                    and np.linalg.norm(np.asarray(o.centre) - camera) <= 3.0]
            missing = [o for o in near if o.object_id not in listed]
            assert len(missing) <= max(1, len(near) // 4)
    assert checked > 1000


def test_bbox_size_shrinks_with_distance():
    from altr.data.generate.objects import SceneObject, object_views

    vase = SceneObject("1", "vase", 0, (0.0, 0.0, 1.5), (0.3, 0.3, 0.4))
    area = {}
    for distance in (1.2, 2.5):
        views = object_views(np.array([0.0, -distance, 1.5]), vase)
        assert list(views) == [12]  # straight ahead at the horizon: view 12 only
        x, y, w, h = views[12]
        assert abs(x + w / 2 - 320) <= 1 and abs(y + h / 2 - 240) <= 1
        area[distance] = w * h
    assert area[1.2] > 3 * area[2.5]


def test_instruction_statistics_are_r2r_like(world_dir):
    records = _load(world_dir, "train")
    texts = [t for r in records for t in r["instructions"]]
    lengths = [len(tokenize(t)) for t in texts]
    assert 24 <= np.mean(lengths) <= 32  # R2R train: 29.4
    assert min(lengths) >= 5
    assert len(set(texts)) / len(texts) > 0.97
    assert all(len(set(r["instructions"])) == 3 for r in records)
    # Paraphrase variety: many different openings and stop phrasings.
    openings = Counter(" ".join(tokenize(t)[:2]) for t in texts)
    assert len(openings) > 25 and openings.most_common(1)[0][1] / len(texts) < 0.2
    # A wide vocabulary (R2R rule, count >= 5) even from 450 instructions (the default world:
    # 600-1100, R2R train: 991).
    vocab = (world_dir / "R2R" / "train_vocab.txt").read_text().split()
    assert 230 <= len(vocab) <= 600


def test_instructions_name_what_lies_along_the_path(world_dir, houses):
    """Instructions mention rooms or objects of the intermediate viewpoints, so partially
    reordered paths are not trivially told apart from the right one (nor trivially alike)."""
    grounded = 0
    records = _load(world_dir, "train")
    for record in records:
        house = houses[record["scan"]]
        index = house.index()
        words = set()
        for vp_name in record["path"][1:-1]:
            i = index[vp_name]
            words.update(ROOM_KINDS[house.room_kind(i)].words)
            words.update(display_name(house.objects[k].name) for k in house.seen[i])
        text = " ".join(record["instructions"]).lower()
        grounded += any(w in text for w in words)
    assert grounded / len(records) > 0.9


def test_turn_words_follow_the_start_heading(world_dir, houses):
    """An instruction that opens with 'turn around' starts with the first step behind the
    agent (more than 125 degrees from the record's heading)."""
    checked = 0
    for record in _load(world_dir, "train"):
        house = houses[record["scan"]]
        index = house.index()
        a, b = (np.array(house.viewpoints[index[v]].position) for v in record["path"][:2])
        first = math.atan2(b[0] - a[0], b[1] - a[1])
        turn = abs((first - record["heading"] + math.pi) % (2 * math.pi) - math.pi)
        for text in record["instructions"]:
            if text.lower().startswith("turn around"):
                assert turn > math.radians(125)
                checked += 1
            if text.lower().startswith(("go straight", "walk straight", "head straight")):
                assert turn < math.radians(35)
    assert checked > 0


def test_vocab_files_follow_the_r2r_rule(world_dir):
    train = [t for r in _load(world_dir, "train") for t in r["instructions"]]
    lines = (world_dir / "R2R" / "train_vocab.txt").read_text().split("\n")
    assert lines[-1] == "" and lines[:3] == ["<PAD>", "<UNK>", "<EOS>"]
    counts = Counter(tok for t in train for tok in tokenize(t))
    assert set(lines[3:-1]) == {w for w, n in counts.items() if n >= 5}
    assert lines[:-1] == Vocab.build(train).tokens
    assert tokenize("Walk... to the bed!? Then stop.") == [
        "walk", "...", "to", "the", "bed", "!", "?", "then", "stop", "."]
    glove = np.load(world_dir / "glove" / "train_glove.npy", allow_pickle=False)
    glove_vocab = (world_dir / "glove" / "train_vocab.txt").read_text().split()
    assert glove.shape == (len(glove_vocab), 300) and glove.dtype == np.float32
    assert set(glove_vocab) == set(lines[:-1])


def test_vocab_rule_rebuilds_the_real_r2r_vocabulary(real_data_dir):
    train = json.loads((real_data_dir / "R2R" / "R2R_train.json").read_text())
    rebuilt = Vocab.build(t for r in train for t in r["instructions"]).tokens
    real = (real_data_dir / "R2R" / "train_vocab.txt").read_text().split("\n")[:-1]
    assert len(rebuilt) == len(real) == 991 and set(rebuilt) == set(real)


def test_augmented_set_has_graded_known_quality(world_dir):
    aug = _load(world_dir, "aug")
    qualities = np.array([r["quality"] for r in aug])
    assert ((0 <= qualities) & (qualities <= 1)).all()
    assert qualities.std() > 0.2 and len(set(qualities.tolist())) >= 5
    kinds = Counter(r["corruption"].split(":")[0] for r in aug)
    assert set(kinds) <= {"none", "substitute", "shuffle", "wrong_stop", "other_path"}
    assert all(kinds[k] > 0 for k in ("none", "substitute", "shuffle", "other_path"))
    for r in aug:
        assert len(r["instructions"]) == 1
        kind = r["corruption"].split(":")[0]
        if kind == "none":
            assert r["quality"] == 1.0
        elif kind == "other_path":
            assert r["quality"] == 0.0
        else:
            assert 0 < r["quality"] < 1
    train_texts = {t for r in _load(world_dir, "train") for t in r["instructions"]}
    assert not train_texts & {r["instructions"][0] for r in aug}


def _hops(neighbours: list[set[int]], start: int) -> dict[int, int]:
    seen = {start: 0}
    queue = deque([start])
    while queue:
        u = queue.popleft()
        for v in neighbours[u]:
            if v not in seen:
                seen[v] = seen[u] + 1
                queue.append(v)
    return seen


def test_houses_leave_room_for_random_walk_negatives(world_dir, world, houses):
    """The paper's RW negatives: a walk as long as the path that starts at its start (or ends
    at its goal) and ends (starts) >= 5 m from every path viewpoint. Check one exists."""
    feasible = 0
    records = _load(world_dir, "train")
    for record in records:
        scan = record["scan"]
        names = world.viewpoints(scan)
        index = {v: i for i, v in enumerate(names)}
        dist = world.distances(scan)
        house = houses[scan]
        own = house.index()
        neighbours = [{index[house.viewpoints[j].image_id] for j in nb} for nb in house.neighbours()]
        neighbours = [neighbours[own[v]] for v in names]
        path = [index[v] for v in record["path"]]
        far = np.min(dist[path], axis=0) >= 5.0
        edges = len(path) - 1
        ok = False
        for end in (path[0], path[-1]):
            reach = _hops(neighbours, end)
            if any(far[v] and h <= edges for v, h in reach.items()):
                ok = True
        feasible += ok
    assert feasible / len(records) > 0.95


def test_mined_negatives_are_complete_for_most_train_paths(world_dir, world):
    records = _load(world_dir, "train")
    positives = [(r["scan"], r["path"]) for r in records]
    mined = altr_core.mine_negatives(world, positives, ps=4, rw=3, pr=3, min_distance=5.0, seed=0)
    per_path = Counter((i, kind) for i, kind, _ in mined)
    complete = sum(per_path[(i, "ps")] == 4 and per_path[(i, "rw")] == 3 and per_path[(i, "pr")] == 3
                   for i in range(len(records)))
    assert complete / len(records) > 0.9
    for i, kind, path in mined:
        scan, positive = positives[i]
        assert path != positive
        if kind in ("ps", "rw"):
            assert world.is_walk(scan, path)
        if kind == "rw":
            index = {v: k for k, v in enumerate(world.viewpoints(scan))}
            dist = world.distances(scan)
            pos = [index[v] for v in positive]
            assert path[0] == positive[0] or path[-1] == positive[-1]
            free_end = path[-1] if path[0] == positive[0] else path[0]
            assert dist[index[free_end], pos].min() >= 5.0
