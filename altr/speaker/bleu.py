"""Corpus BLEU-4 of generated instructions against every reference instruction of each path
(R2R has 3 per path, a few have 4), computed by `sacrebleu` (pinned in requirements.txt).

Both sides are tokenised by the one R2R tokeniser (`altr.data.tokenize`: lower case, words
and punctuation marks as separate tokens) and joined with spaces, and sacrebleu is told not
to tokenise again (`tokenize="none"`), so the score compares exactly the tokens the speaker
is trained on. A hypothesis is a list of tokens (the speaker's words) or a string. Paths
with fewer references than the most in the corpus are padded with None, which sacrebleu
reads as "no reference" (variable reference counts). The score is 0-100.
"""

from __future__ import annotations

from collections.abc import Sequence

from altr.data.vocab import tokenize


def _text(words: str | Sequence[str]) -> str:
    return " ".join(tokenize(words)) if isinstance(words, str) else " ".join(words)


def corpus_bleu4(hypotheses: Sequence[str | Sequence[str]], references: Sequence[Sequence[str]]) -> float:
    """Corpus BLEU-4 (0-100) of one hypothesis per path against that path's references."""
    import sacrebleu

    if len(hypotheses) != len(references):
        raise ValueError(f"corpus_bleu4: {len(hypotheses)} hypotheses but {len(references)} reference sets")
    if not hypotheses:
        raise ValueError("corpus_bleu4: no hypotheses")
    for i, refs in enumerate(references):
        if not refs:
            raise ValueError(f"corpus_bleu4: path {i} has no reference")
    width = max(len(refs) for refs in references)
    streams: list[list[str | None]] = [
        [_text(refs[j]) if j < len(refs) else None for refs in references] for j in range(width)
    ]
    hyps = [_text(h) for h in hypotheses]
    bleu = sacrebleu.metrics.BLEU(tokenize="none", max_ngram_order=4)
    return float(bleu.corpus_score(hyps, streams).score)  # type: ignore[arg-type]
