"""Tokeniser and vocabulary: the R2R baseline semantics (rebuild of train_vocab.txt)."""

from __future__ import annotations

import pytest

from altr.data import DataDir, Vocab, tokenize


def test_tokenize_baseline_rules():
    assert tokenize("Walk down the stairs, then turn LEFT.") == [
        "walk",
        "down",
        "the",
        "stairs",
        ",",
        "then",
        "turn",
        "left",
        ".",
    ]
    assert tokenize("go to the bedroom's door!?") == [
        "go",
        "to",
        "the",
        "bedroom",
        "'",
        "s",
        "door",
        "!",
        "?",
    ]
    assert tokenize("stop here..  ") == ["stop", "here", ".."]  # runs of full stops stay whole
    assert tokenize("   ") == []


def test_rebuilt_vocab_equals_train_vocab_file_as_a_set(real_data_dir):
    dd = DataDir(real_data_dir)
    rebuilt = Vocab.build((text for r in dd.split("train") for text in r.instructions), min_count=5)
    from_file = Vocab.load(real_data_dir / "R2R" / "train_vocab.txt")
    assert len(rebuilt) == len(from_file) == 991
    assert set(rebuilt.tokens) == set(from_file.tokens)
    assert rebuilt.tokens[:3] == ["<PAD>", "<UNK>", "<EOS>"]


def test_trainval_rebuild_has_1082_tokens(real_data_dir):
    dd = DataDir(real_data_dir)  # the baseline's "trainval" is train + val_seen + val_unseen
    texts = [
        t for s in ("train", "val_seen", "val_unseen") for r in dd.split(s) for t in r.instructions
    ]
    rebuilt = Vocab.build(texts)
    assert set(rebuilt.tokens) == set(
        Vocab.load(real_data_dir / "R2R" / "trainval_vocab.txt").tokens
    )
    assert len(rebuilt) == 1082


def test_min_count_keeps_words_seen_five_times():
    texts = ["apple " * 5, "pear " * 4]
    vocab = Vocab.build(texts, min_count=5)
    assert "apple" in vocab and "pear" not in vocab


def test_encode_maps_oov_to_unk_and_ends_with_eos(real_data_dir):
    vocab = DataDir(real_data_dir).vocab()
    ids = vocab.encode("Walk past the zzyzx couch.")
    assert ids[-1] == vocab.eos_id == 2
    assert ids[3] == vocab.unk_id == 1
    assert vocab.decode(ids) == ["walk", "past", "the", "<UNK>", "couch", "."]
    assert vocab.pad_id == 0 and vocab.tokens[0] == "<PAD>"


def test_encode_truncates_but_keeps_eos():
    vocab = Vocab(["<PAD>", "<UNK>", "<EOS>", "a"])
    ids = vocab.encode("a " * 100, max_len=80)
    assert len(ids) == 80 and ids[-1] == vocab.eos_id and ids[:-1] == [3] * 79


def test_bad_vocab_file_names_file(tmp_path):
    path = tmp_path / "v.txt"
    path.write_text("<PAD>\n<UNK>\n<EOS>\nleft\nleft\n")
    with pytest.raises(ValueError, match=r"v\.txt: vocabulary token 'left' appears twice"):
        Vocab.load(path)
    path.write_text("the\n<PAD>\n<UNK>\n<EOS>\n")
    with pytest.raises(ValueError, match="must start with"):
        Vocab.load(path)
    with pytest.raises(FileNotFoundError, match="nope.txt"):
        Vocab.load(tmp_path / "nope.txt")


def test_vocab_rebuilt_when_file_absent(real_data_dir, tmp_path):
    root = tmp_path / "data"
    (root / "R2R").mkdir(parents=True)
    (root / "R2R" / "R2R_train.json").symlink_to(real_data_dir / "R2R" / "R2R_train.json")
    assert set(DataDir(root).vocab().tokens) == set(DataDir(real_data_dir).vocab().tokens)
