"""The augmented-data stage and Table 2's pure parts: subset sizes, ranking, subset files,
the speaker's teacher-forced scores, and a user's own augmented file."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from altr.speaker.config import SpeakerConfig
from altr.training.runs import run_identity
from paper_tables import augmented_data
from paper_tables.common import TableOptions
from paper_tables.run_cache import RunCache
from paper_tables.table2_ranked_augmentation import subset_sizes


def test_subset_sizes_are_the_papers_pair_counts_scaled_by_the_train_set():
    assert subset_sizes(14_039, 60_000) == {1: 1780, 2: 3560}
    assert subset_sizes(14_039 // 2, 60_000) == {1: 890, 2: 1780}
    with pytest.raises(ValueError, match="needs 3560 pairs for top and for bottom, but the augmented set has 7000"):
        subset_sizes(14_039, 7000)


def test_ranking_is_stable_on_ties_and_refuses_nan():
    assert augmented_data.ranked_indices(np.array([1.0, 3.0, 3.0, 2.0])).tolist() == [1, 2, 3, 0]
    with pytest.raises(ValueError, match="1 scores are not finite"):
        augmented_data.ranked_indices(np.array([1.0, np.nan]))


class ShrunkSpeaker(RunCache):
    def run(self, cfg, label):
        if isinstance(cfg, SpeakerConfig):
            cfg = dataclasses.replace(cfg, steps=40, log_every=10, checkpoint_every=40, val_max_paths=4,
                                      progress=False)
        return super().run(cfg, label)


@pytest.fixture(scope="module")
def smoke_speaker(smoke_data_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("augmented")
    options = TableOptions(data_dir=smoke_data_dir, out=root, cache_dir=root / "runs", scale="smoke", device="cpu")
    cache = ShrunkSpeaker(options.cache_dir)
    return options, cache, augmented_data.speaker_run(options, cache)


def test_speaker_scores_of_its_own_greedy_output_equal_the_decoders_log_prob(smoke_speaker, smoke_data_dir):
    from altr.data import DataDir
    from altr.speaker.inference import generate, load_speaker, open_inputs
    from altr.speaker.scoring import score_instructions

    _, _, speaker = smoke_speaker
    data = DataDir(smoke_data_dir)
    records = data.split("val_seen")[:12]
    model, cfg, vocab = load_speaker(speaker.run_dir)
    generated = generate(model, open_inputs(data, cfg, vocab, {r.scan for r in records}), records, max_len=40)
    ended = [i for i, g in enumerate(generated) if g.ended]
    assert ended, "some greedy instructions end with <EOS> within 40 tokens"
    scores = score_instructions(speaker.run_dir, data, [records[i] for i in ended], [generated[i].text for i in ended])
    expected = np.array([generated[i].log_prob for i in ended])
    np.testing.assert_allclose(scores.total, expected, rtol=1e-5, atol=1e-4)
    words = np.array([len(generated[i].words) + 1 for i in ended])  # the words and <EOS>
    np.testing.assert_allclose(scores.per_word, scores.total / words, rtol=1e-6)


def test_augmented_set_is_made_once_and_subset_files_are_named_by_content(smoke_speaker):
    options, cache, speaker = smoke_speaker
    aug = augmented_data.augmented_set(options, cache)
    assert aug.generated and aug.path.parent == speaker.run_dir
    assert len(aug) == augmented_data.AUGMENT_SIZE["smoke"]
    stamp = aug.path.stat().st_mtime_ns
    assert augmented_data.augmented_set(options, cache).path.stat().st_mtime_ns == stamp, "reused, not rewritten"
    a = augmented_data.subset_file(cache, aug, [3, 1, 2])
    assert augmented_data.subset_file(cache, aug, [3, 1, 2]) == a
    assert augmented_data.subset_file(cache, aug, [1, 2]) != a
    items = json.loads(a.read_text())
    assert [i["path_id"] for i in items] == [aug.records[k].path_id for k in (3, 1, 2)]


def test_a_users_augmented_file_is_used_instead_and_split_into_one_pair_per_instruction(smoke_speaker, tmp_path):
    options, cache, _ = smoke_speaker
    mine = tmp_path / "fried_style.json"
    mine.write_text(json.dumps([
        {"distance": 7.0, "scan": r.scan, "path_id": r.path_id, "path": r.path, "heading": r.heading,
         "instructions": list(r.instructions)} for r in augmented_data.augmented_set(options, cache).records[:3]
        for _ in [0]] + [{"distance": 7.0, "scan": "x", "path_id": 10**6, "path": ["a", "b"], "heading": 0.0,
                          "instructions": ["one", "two"]}]))
    aug = augmented_data.augmented_set(dataclasses.replace(options, augmented=mine), cache)
    assert not aug.generated and aug.path == mine
    assert len(aug) == 5 and [r.instructions for r in aug.records[3:]] == [["one"], ["two"]]
    assert len({r.path_id for r in aug.records}) == 5


def test_a_subset_file_in_the_cache_keys_agents_by_its_relative_path(tmp_path):
    from altr.agents.config import AgentConfig

    def cfg(root):
        return AgentConfig.preset("smoke", data_dir="d", out_dir="o",
                                  train_data=(str(root / augmented_data.SUBSETS_DIR / "abc.json"),))

    a, b = tmp_path / "a", tmp_path / "b"
    assert run_identity(cfg(a), a) == run_identity(cfg(b), b)
    assert run_identity(cfg(a), b) != run_identity(cfg(b), b)
