"""The R2R baseline tokenizer and vocabulary rule (REFERENCE.md), so that the generator
writes `train_vocab.txt` exactly as R2R's build_vocab would. A local copy: this package must
import without the rest of altr.data (altr.data.vocab holds the user-facing tokenizer)."""

from __future__ import annotations

import re
import string
from collections import Counter
from collections.abc import Iterable

SPECIALS = ("<PAD>", "<UNK>", "<EOS>")
MIN_COUNT = 5
_SPLIT = re.compile(r"(\W+)")


def tokenize(sentence: str) -> list[str]:
    """R2R `Tokenizer.split_sentence`: split on (\\W+), lower-case, drop blank pieces, break
    punctuation runs into single characters (except runs of full stops)."""
    tokens: list[str] = []
    for piece in _SPLIT.split(sentence.strip()):
        word = piece.strip().lower()
        if not word:
            continue
        if all(c in string.punctuation for c in word) and not all(c == "." for c in word):
            tokens.extend(word)
        else:
            tokens.append(word)
    return tokens


def build_vocab(sentences: Iterable[str], min_count: int = MIN_COUNT) -> list[str]:
    """Specials first, then words with count >= min_count, most frequent first (ties in
    order of first appearance, which is deterministic)."""
    counts = Counter(token for sentence in sentences for token in tokenize(sentence))
    return list(SPECIALS) + [word for word, n in counts.most_common() if n >= min_count]
