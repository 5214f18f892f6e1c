"""Tokeniser and vocabulary with the semantics of the R2R baseline
(Matterport3DSimulator `tasks/R2R/utils.py`), so that rebuilding `R2R/train_vocab.txt` from the
train split gives exactly its token set (991 tokens).

Differences from the baseline, on purpose: `encode` does not reverse the sentence or pad (that
is the model's business), and a sentence longer than `max_len` keeps its first `max_len - 1`
tokens and still ends with <EOS> (the baseline cut the <EOS> off).
"""

from __future__ import annotations

import re
import string
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

PAD, UNK, EOS = "<PAD>", "<UNK>", "<EOS>"
SPECIALS = (PAD, UNK, EOS)
_SPLIT = re.compile(r"(\W+)")
_PUNCTUATION = frozenset(string.punctuation)


def tokenize(text: str) -> list[str]:
    """Split on `(\\W+)`, lower-case, drop empty pieces; a run of punctuation becomes single
    characters, except a run of full stops ('..'), which the baseline keeps whole."""
    tokens: list[str] = []
    for piece in _SPLIT.split(text.strip()):
        word = piece.strip().lower()
        if not word:
            continue
        if all(c in _PUNCTUATION for c in word) and not all(c == "." for c in word):
            tokens.extend(word)
        else:
            tokens.append(word)
    return tokens


class Vocab:
    """Token list with <PAD>=0, <UNK>=1, <EOS>=2 first; every out-of-vocabulary token maps to
    <UNK>."""

    pad_id = 0
    unk_id = 1
    eos_id = 2

    def __init__(self, tokens: Iterable[str]):
        self.tokens: list[str] = list(tokens)
        if tuple(self.tokens[:3]) != SPECIALS:
            raise ValueError(
                f"a vocabulary must start with {', '.join(SPECIALS)}; got {self.tokens[:3]}"
            )
        self.index: dict[str, int] = {}
        for i, token in enumerate(self.tokens):
            if not token or token != token.strip():
                raise ValueError(
                    f"vocabulary entry {i} is empty or has surrounding whitespace: {token!r}"
                )
            if token in self.index:
                raise ValueError(
                    f"vocabulary token {token!r} appears twice (entries {self.index[token]} and {i})"
                )
            self.index[token] = i

    def __len__(self) -> int:
        return len(self.tokens)

    def __contains__(self, token: object) -> bool:
        return token in self.index

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Vocab) and self.tokens == other.tokens

    def __repr__(self) -> str:
        return f"Vocab({len(self)} tokens)"

    def id(self, token: str) -> int:
        return self.index.get(token, self.unk_id)

    def encode(self, text: str, max_len: int = 80) -> list[int]:
        """Token ids of `text` followed by <EOS>; at most `max_len` ids in all."""
        if max_len < 1:
            raise ValueError(f"max_len must be at least 1 (room for <EOS>), got {max_len}")
        ids = [self.id(token) for token in tokenize(text)[: max_len - 1]]
        ids.append(self.eos_id)
        return ids

    def decode(self, ids: Iterable[int]) -> list[str]:
        """Tokens of `ids`, stopping at <EOS> and skipping <PAD>."""
        out = []
        for i in ids:
            if i == self.eos_id:
                break
            if i != self.pad_id:
                out.append(self.tokens[i])
        return out

    @classmethod
    def build(cls, texts: Iterable[str], min_count: int = 5) -> Vocab:
        """Baseline `build_vocab`: specials, then words seen at least `min_count` times, most
        frequent first (ties in first-seen order)."""
        counts: Counter[str] = Counter()
        for text in texts:
            counts.update(tokenize(text))
        words = [w for w, n in counts.most_common() if n >= min_count and w not in SPECIALS]
        return cls([*SPECIALS, *words])

    @classmethod
    def load(cls, path: Path) -> Vocab:
        """One token per line (the format of R2R/train_vocab.txt)."""
        path = Path(path)
        try:
            lines = path.read_text(encoding="utf-8").splitlines()
        except FileNotFoundError:
            raise FileNotFoundError(f"{path}: vocabulary file not found") from None
        try:
            return cls(lines)
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None

    def save(self, path: Path) -> None:
        Path(path).write_text("".join(t + "\n" for t in self.tokens), encoding="utf-8")
