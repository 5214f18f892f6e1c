"""The speaker of Fried et al. (2018), "Speaker-Follower Models for Vision-and-Language
Navigation": it reads a path (the views of each viewpoint relative to the arrival heading and
the move taken there, the package's view convention) and writes an instruction. Its parts:
the configuration and presets (`config`), the encoder-decoder (`model`), greedy and beam-search
decoding (`decode`), training on the shared runtime (`trainer`), corpus BLEU-4 through
sacrebleu (`bleu`) beside a copy-the-nearest-train-instruction baseline (`baseline`), and data
augmentation in the R2R format (`augment`).

    python -m altr.speaker train --scale S --data-dir D --out RUN
    python -m altr.speaker evaluate RUN --split val_seen|val_unseen --data-dir D [--beam K]
    python -m altr.speaker augment --data-dir D --run RUN --out FILE --size N [--seed S] [--beam K]
"""

from altr.speaker.config import PRESETS, SpeakerConfig
from altr.speaker.decode import Decoded, beam_search, greedy_decode
from altr.speaker.model import Encoded, Speaker, SpeakerModelConfig

__all__ = ["PRESETS", "Decoded", "Encoded", "Speaker", "SpeakerConfig", "SpeakerModelConfig", "beam_search",
           "greedy_decode"]
