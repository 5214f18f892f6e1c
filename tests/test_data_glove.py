"""Word vectors: rows mapped by token (npy + vocab pair), GloVe text, counted random fill."""

from __future__ import annotations

import numpy as np
import pytest

from altr.data import DataDir, Vocab
from altr.data.glove import load_word_vectors


def test_npy_rows_are_mapped_by_token_not_position(real_data_dir):
    dd = DataDir(real_data_dir)
    vocab = dd.vocab()
    vectors, missing = dd.word_vectors(
        vocab, dim=300, path=real_data_dir / "glove" / "train_glove.npy"
    )
    assert vectors.shape == (991, 300) and vectors.dtype == np.float32
    assert missing == 0
    glove_tokens = (real_data_dir / "glove" / "train_vocab.txt").read_text().splitlines()
    matrix = np.load(real_data_dir / "glove" / "train_glove.npy")
    moved = [t for i, t in enumerate(vocab.tokens) if glove_tokens[i] != t]
    assert moved, "the two vocab files are expected to differ in row order"
    np.testing.assert_array_equal(vectors[vocab.pad_id], np.zeros(300, np.float32))
    for token in [*moved[:20], "left", "stairs", "<UNK>", "<EOS>"]:
        np.testing.assert_array_equal(
            vectors[vocab.index[token]], matrix[glove_tokens.index(token)]
        )


def test_default_source_picks_best_covering_pair(real_data_dir):
    dd = DataDir(real_data_dir)
    trainval = Vocab.load(real_data_dir / "R2R" / "trainval_vocab.txt")
    vectors, missing = dd.word_vectors(trainval)
    assert vectors.shape == (1082, 300) and missing == 0


def test_glove_text_format_round_trip_and_missing_count(tmp_path):
    vocab = Vocab(["<PAD>", "<UNK>", "<EOS>", "left", "right", "stairs"])
    rng = np.random.default_rng(1)
    rows = {
        "left": rng.normal(size=4),
        "stairs": rng.normal(size=4),
        "unrelated": rng.normal(size=4),
    }
    path = tmp_path / "glove.tiny.4d.txt"
    path.write_text("".join(f"{w} {' '.join(f'{x:.6f}' for x in v)}\n" for w, v in rows.items()))
    vectors, missing = load_word_vectors(path, vocab, dim=4, seed=3)
    assert missing == 1  # "right"; the specials are not words and not counted
    np.testing.assert_array_equal(vectors[vocab.pad_id], np.zeros(4, np.float32))
    assert np.abs(vectors[[vocab.unk_id, vocab.eos_id]]).min() > 0  # seeded random rows
    np.testing.assert_allclose(vectors[vocab.index["left"]], rows["left"], atol=1e-6)
    np.testing.assert_allclose(vectors[vocab.index["stairs"]], rows["stairs"], atol=1e-6)
    again, _ = load_word_vectors(path, vocab, dim=4, seed=3)
    np.testing.assert_array_equal(vectors, again)  # seeded fill
    other, _ = load_word_vectors(path, vocab, dim=4, seed=4)
    assert not np.array_equal(vectors[vocab.index["right"]], other[vocab.index["right"]])


def test_glove_text_wrong_dimension_names_line(tmp_path):
    path = tmp_path / "glove.bad.txt"
    path.write_text("left 0.1 0.2 0.3 0.4\nright 0.1 0.2\n")
    with pytest.raises(ValueError, match=r"glove\.bad\.txt: line 2 has 2 values, expected 4"):
        load_word_vectors(path, Vocab(["<PAD>", "<UNK>", "<EOS>", "right"]), dim=4)
    path.write_text("left 0.1 nan 0.3 0.4\n")
    with pytest.raises(ValueError, match="line 1 .* not finite"):
        load_word_vectors(path, Vocab(["<PAD>", "<UNK>", "<EOS>", "left"]), dim=4)


def test_npy_dimension_and_pair_errors(real_data_dir, tmp_path):
    vocab = DataDir(real_data_dir).vocab()
    with pytest.raises(ValueError, match="dimension 300, expected 50"):
        load_word_vectors(real_data_dir / "glove" / "train_glove.npy", vocab, dim=50)
    np.save(tmp_path / "x_glove.npy", np.zeros((3, 300), np.float32))
    with pytest.raises(FileNotFoundError, match="x_vocab.txt"):
        load_word_vectors(tmp_path / "x_glove.npy", vocab)
    (tmp_path / "x_vocab.txt").write_text("a\nb\n")
    with pytest.raises(ValueError, match=r"shape \(3, 300\) does not match 2 tokens"):
        load_word_vectors(tmp_path / "x_glove.npy", vocab)


def _write_glove(path, rows):
    path.write_text("".join(f"{w} {' '.join(f'{x:.6f}' for x in v)}\n" for w, v in rows))


def test_glove_text_read_with_too_small_dim_names_line(tmp_path):
    # 4 values read as dim 2 would glue two numbers onto every word and match nothing
    path = tmp_path / "glove.tiny.4d.txt"
    _write_glove(path, [("left", [0.1, 0.2, 0.3, 0.4]), ("right", [0.5, 0.6, 0.7, 0.8])])
    vocab = Vocab(["<PAD>", "<UNK>", "<EOS>", "left", "right"])
    with pytest.raises(ValueError, match=r"glove\.tiny\.4d\.txt: line 1 has 4 values, expected 2"):
        load_word_vectors(path, vocab, dim=2)


def test_glove_text_first_line_non_numeric_is_an_error_even_outside_vocab(tmp_path):
    path = tmp_path / "glove.header.txt"
    path.write_text("unrelated 0.1 zero 0.3 0.4\nleft 0.1 0.2 0.3 0.4\n")
    with pytest.raises(ValueError, match=r"glove\.header\.txt: line 1 \('unrelated'\) has a non-numeric"):
        load_word_vectors(path, Vocab(["<PAD>", "<UNK>", "<EOS>", "left"]), dim=4)


def test_glove_text_without_any_vocabulary_word_is_an_error(tmp_path):
    path = tmp_path / "glove.other.txt"
    _write_glove(path, [("unrelated", [0.1, 0.2, 0.3, 0.4]), ("<UNK>", [1.0, 1.0, 1.0, 1.0])])
    with pytest.raises(ValueError, match=r"glove\.other\.txt: holds none of the 2 vocabulary words"):
        load_word_vectors(path, Vocab(["<PAD>", "<UNK>", "<EOS>", "left", "right"]), dim=4)


def test_glove_text_not_utf8_names_line(tmp_path):
    path = tmp_path / "glove.latin1.txt"
    path.write_bytes(b"left 0.1 0.2 0.3 0.4\ncaf\xe9 0.1 0.2 0.3 0.4\n")
    with pytest.raises(ValueError, match=r"glove\.latin1\.txt: line 2 is not UTF-8 text"):
        load_word_vectors(path, Vocab(["<PAD>", "<UNK>", "<EOS>", "left"]), dim=4)
