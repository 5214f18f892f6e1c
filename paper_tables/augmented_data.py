"""The speaker and augmented-data stages of the reproduction, between pre-training and the
agents: train the speaker (through the run cache), sample and write the augmented set, score
its pairs (CMA model, speaker log-probability), and cut the ranked subsets of Table 2.

Everything is cached beside the speaker run, by what it was computed from:
- the augmented set: <cache>/<speaker key>/augmented_<size>_seed<seed>.json (written
  atomically by `altr.speaker.augment`), or the user's file (`--augmented`);
- scores: <cache>/augmented-scores/<content hash of the set>/cma-<pre-training key>.npy and
  speaker-<speaker key>.npz;
- subsets: <cache>/augmented-subsets/<content hash of the subset>.json, so an agent trained
  on one is keyed by what it holds (the run cache keys files inside it by their relative path).

Sizes per scale (AUGMENT_SIZE): Fried et al. made about 178 k paths; R2R's 61 train houses
hold only 169,366 that qualify once both directions of every train path are excluded, so the
real and paper scales make 160 k (a few minutes on one CPU core). real_quick, the scale of
the 2.5-hour real-data reproduction, makes 40 k: generating and scoring it takes a quarter of
the time, and Table 2's 1,780 / 3,560 pairs are then its top and bottom 4.5% / 8.9%. The
embedded scales make what their smaller train sets need for Table 2's subsets.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from paper_tables.common import TableOptions, atomic_write_text
from paper_tables.run_cache import RunCache, RunRecord, _locked

# altr.pretrain scale -> altr.speaker scale, as agent_runs.AGENT_SCALE maps the agents.
SPEAKER_SCALE = {"smoke": "smoke", "default": "default", "real_quick": "real_quick", "real": "real",
                 "paper": "paper"}
# Paths the augmentation stage samples and the speaker describes, per speaker scale.
AUGMENT_SIZE = {"smoke": 300, "default": 6000, "real_quick": 40_000, "real": 160_000, "paper": 160_000}
AUGMENT_SEED = 0
SCORES_DIR, SUBSETS_DIR = "augmented-scores", "augmented-subsets"


def speaker_scale(options: TableOptions) -> str:
    if options.scale not in SPEAKER_SCALE:
        raise ValueError(f"no speaker scale for pre-training scale {options.scale!r} (known: {sorted(SPEAKER_SCALE)})")
    return SPEAKER_SCALE[options.scale]


def speaker_run(options: TableOptions, cache: RunCache) -> RunRecord:
    """The speaker of the table options' scale, trained on R2R train at `options.seed`."""
    return cache.run(*speaker_request(options))


def speaker_request(options: TableOptions) -> tuple[Any, str]:
    """(config, label) of `speaker_run`, for asking the cache for several runs at once."""
    from altr.speaker.config import SpeakerConfig

    cfg = SpeakerConfig.preset(speaker_scale(options), data_dir=str(options.data_dir),
                               out_dir=str(options.cache_dir / "pending"), seed=options.seed,
                               device=options.device, **options.feature_overrides())
    return cfg, f"speaker/seed{options.seed}"


@dataclass(frozen=True)
class AugmentedSet:
    path: Path
    records: list  # altr.data.records.PathRecord, one instruction each
    digest: str  # content hash, the key of its scores
    speaker: RunRecord  # the speaker that wrote it (or, for a user's file, that scores it)
    generated: bool  # False: the user's file (--augmented)

    def __len__(self) -> int:
        return len(self.records)


def file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with Path(path).open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()[:16]


def augmented_set(options: TableOptions, cache: RunCache) -> AugmentedSet:
    """The augmented pairs of the reproduction: `options.augmented` when given, else
    AUGMENT_SIZE[scale] paths of the train houses written by the speaker (made once)."""
    from altr.data.records import load_split_file
    from altr.speaker.augment import augment

    speaker = speaker_run(options, cache)
    if options.augmented is not None:
        path, generated = Path(options.augmented), False
    else:
        size = AUGMENT_SIZE[speaker_scale(options)]
        path, generated = speaker.run_dir / f"augmented_{size}_seed{AUGMENT_SEED}.json", True
        with _locked(cache.root / f"{speaker.key}.augment.lock"):
            if not path.is_file():
                augment(speaker.run_dir, options.data_dir, path, size, seed=AUGMENT_SEED, device=options.device)
    records = load_split_file(path)
    if not records:
        raise ValueError(f"{path}: the augmented set is empty")
    if any(len(r.instructions) != 1 for r in records):
        # A pair per instruction; fresh path_ids, since the loader refuses repeated ones.
        first = max(r.path_id for r in records) + 1
        pairs = [(r, text) for r in records for text in r.instructions]
        records = [dataclasses.replace(r, path_id=first + i, instructions=[text]) for i, (r, text) in enumerate(pairs)]
    return AugmentedSet(path, records, file_digest(path), speaker, generated)


def _pairs(aug: AugmentedSet) -> list[tuple[str, list[str], str]]:
    return [(r.scan, r.path, r.instructions[0]) for r in aug.records]


def cma_scores(options: TableOptions, cache: RunCache, aug: AugmentedSet, model: RunRecord) -> np.ndarray:
    """The CMA score (`altr.pretrain.score_pairs`, the run's score kind) of every augmented
    pair under the pre-training run `model`."""
    from altr.pretrain import score_pairs

    path = cache.root / SCORES_DIR / aug.digest / f"cma-{model.key}.npy"
    with _locked(path.with_suffix(".lock")):
        if not path.is_file():
            scores = score_pairs(model.checkpoint, options.data_dir, _pairs(aug), device=options.device)
            _save_atomic(path, lambda tmp: np.save(tmp, scores))
    return np.load(path)


def speaker_scores(options: TableOptions, cache: RunCache, aug: AugmentedSet):
    """Teacher-forced log-probability of every augmented instruction under the speaker
    (`altr.speaker.scoring.SpeakerScores`)."""
    from altr.speaker.scoring import SpeakerScores, score_instructions

    path = cache.root / SCORES_DIR / aug.digest / f"speaker-{aug.speaker.key}.npz"
    with _locked(path.with_suffix(".lock")):
        if not path.is_file():
            scores = score_instructions(aug.speaker.run_dir, options.data_dir, aug.records,
                                        [r.instructions[0] for r in aug.records], device=options.device)
            _save_atomic(path, lambda tmp: np.savez(tmp, total=scores.total, per_word=scores.per_word))
    stored = np.load(path)
    return SpeakerScores(stored["total"], stored["per_word"])


def _save_atomic(path: Path, save) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    save(tmp)
    tmp.replace(path)


def ranked_indices(scores: np.ndarray) -> np.ndarray:
    """Indices from the highest score to the lowest; ties keep the file order (stable)."""
    scores = np.asarray(scores, dtype=np.float64)
    if not np.isfinite(scores).all():
        raise ValueError(f"ranking: {int((~np.isfinite(scores)).sum())} scores are not finite")
    return np.argsort(-scores, kind="stable")


def subset_file(cache: RunCache, aug: AugmentedSet, indices: Sequence[int]) -> Path:
    """Write the augmented pairs at `indices` (R2R JSON, in that order) under the cache,
    named by their content; returns the path."""
    items = [_as_item(aug.records[i]) for i in indices]
    text = json.dumps(items)
    path = cache.root / SUBSETS_DIR / f"{hashlib.sha256(text.encode()).hexdigest()[:16]}.json"
    with _locked(path.with_suffix(".lock")):  # --jobs workers write the same subsets at once
        if not path.is_file():
            atomic_write_text(path, text)
    return path


def training_file(cache: RunCache, aug: AugmentedSet) -> Path:
    """The augmented set as an agent's training file: ours as it is (its path names the
    speaker run and size that made it), a user's file as a content-named copy in the cache,
    so that replacing the file at the same path is a new run, not a stale one."""
    return aug.path if aug.generated else subset_file(cache, aug, range(len(aug)))


def _as_item(record) -> dict:
    item = {"distance": record.distance, "scan": record.scan, "path_id": record.path_id, "path": record.path,
            "heading": record.heading, "instructions": list(record.instructions)}
    if record.quality is not None:
        item["quality"] = record.quality
    return item
