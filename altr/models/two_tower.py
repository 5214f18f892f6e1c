"""The two-tower model trained on the auxiliary tasks (Sec. 4): a language encoder, a visual
encoder, the cross-modal alignment head (CMA, Eqs. 7-9) and the next-visual-scene head (NVS,
Eqs. 10-11).

Choices (documented because the paper leaves them open):
- CMA: H^X (size out_dim) and H^V (size hidden) differ in size, so both are projected by a
  linear layer to the `cross_dim`-unit cross-modal space (the paper's 128-unit cross-modal
  layer) before A = P_x(H^X) P_v(H^V)^T. The pair logit is scale * score + bias with a learned
  scale (init 1) and bias (init 0); the loss is binary cross entropy of that logit.
  Option `cosine` (off in the paper preset, on in the small presets): the two projections are
  L2-normalised and A is multiplied by a learned temperature (init `temperature`), so A's
  entries start in a useful range instead of near zero; Eqs. 8-9 are unchanged.
- NVS: for the positive path of an instruction, h_t^V predicts the latent of step t + k
  (k in `nvs_ks`, paper 1 and 2) through a separate bilinear form v^T W_k h_t^V. The latent
  v_{t+k} is the attention-pooled view vector of Eq. 6 (size D + 4), taken from each path's own
  visual-encoder pass. The candidate set F of a query (path b, step t, offset k) is the
  positive's v_{t+k} plus, for every mined negative path of the same instruction that has a
  step t + k, that negative's v_{t+k}; a negative whose viewpoint at t + k is the positive's
  viewpoint (partial reorderings keep some nodes in place) is left out, since it is the
  same scene and not a negative. Only positive paths are queries.
- NVS-derived alignment score (used when CMA is not trained, e.g. the "NVS only" row of
  Table 3): the mean over a path's valid (t, k) of the bilinear logit v_{t+k}^T W_k h_t^V,
  i.e. how predictable the path's own future is from its past. It ignores the instruction
  (NVS, as written in Eqs. 10-11, never sees it), so it rates path coherence, not alignment.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor, nn

from altr.models.alignment import alignment_matrix, cma_score
from altr.models.init import init_module, preserve_global_rng
from altr.models.language import LanguageEncoder, LanguageEncoderConfig
from altr.models.visual import VisualEncoder, VisualEncoderConfig

NVS_TARGETS = ("learned", "state")


@dataclass(frozen=True)
class TwoTowerConfig:
    language: LanguageEncoderConfig
    visual: VisualEncoderConfig
    cross_dim: int = 128
    nvs_ks: tuple[int, ...] = field(default=(1, 2))
    cosine: bool = False  # A from L2-normalised projections times a learned temperature
    temperature: float = 5.0  # initial temperature when cosine
    nvs_target: str = "learned"  # "learned": context-free pooling; "state": the encoder's own pooling

    def __post_init__(self) -> None:
        if self.nvs_target not in NVS_TARGETS:
            raise ValueError(f"nvs_target must be one of {NVS_TARGETS}, got {self.nvs_target!r}")

    def to_dict(self) -> dict:
        return {
            "language": self.language.to_dict(),
            "visual": self.visual.to_dict(),
            "cross_dim": self.cross_dim,
            "nvs_ks": list(self.nvs_ks),
            "cosine": self.cosine,
            "temperature": self.temperature,
            "nvs_target": self.nvs_target,
        }

    @classmethod
    def from_dict(cls, d: dict) -> TwoTowerConfig:
        return cls(
            language=LanguageEncoderConfig(**d["language"]),
            visual=VisualEncoderConfig(**d["visual"]),
            cross_dim=int(d["cross_dim"]),
            nvs_ks=tuple(int(k) for k in d["nvs_ks"]),
            cosine=bool(d.get("cosine", False)),
            temperature=float(d.get("temperature", 5.0)),
            nvs_target=str(d.get("nvs_target", "state")),  # checkpoints older than the option
        )


@dataclass
class NvsLogits:
    """Flattened InfoNCE problem: rows = (instruction, step, k) queries, column 0 positive."""

    logits: Tensor  # (R, C)
    candidate_mask: Tensor  # (R, C) bool
    row_mask: Tensor  # (R,) bool


class TwoTowerModel(nn.Module):
    def __init__(
        self,
        cfg: TwoTowerConfig,
        orientations: np.ndarray,
        *,
        generator: torch.Generator,
        word_vectors: np.ndarray | None = None,
    ):
        super().__init__()
        if any(k < 1 for k in cfg.nvs_ks):
            raise ValueError(f"nvs_ks must be positive step offsets, got {cfg.nvs_ks}")
        self.cfg = cfg
        self.language = LanguageEncoder(cfg.language, generator=generator, word_vectors=word_vectors)
        self.visual = VisualEncoder(cfg.visual, orientations, generator=generator)
        with preserve_global_rng():
            self.text_proj = nn.Linear(cfg.language.out_dim, cfg.cross_dim)
            self.visual_proj = nn.Linear(cfg.visual.hidden, cfg.cross_dim)
        init_module(self.text_proj, generator)
        init_module(self.visual_proj, generator)
        self.score_scale = nn.Parameter(torch.ones(()))
        self.score_bias = nn.Parameter(torch.zeros(()))
        self.log_temperature = nn.Parameter(torch.tensor(float(np.log(cfg.temperature))), requires_grad=cfg.cosine)
        if cfg.nvs_target == "learned":  # only then: DDP rejects parameters that get no gradient
            with preserve_global_rng():
                self.nvs_target_score = nn.Linear(cfg.visual.view_dim, 1)
            init_module(self.nvs_target_score, generator)
        w = torch.empty(len(cfg.nvs_ks), cfg.visual.view_dim, cfg.visual.hidden)
        bound = 1.0 / np.sqrt(cfg.visual.hidden)
        nn.init.uniform_(w, -bound, bound, generator=generator)
        self.nvs_w = nn.Parameter(w)

    # -- CMA ---------------------------------------------------------------------------
    def alignment(self, text: Tensor, token_mask: Tensor, visual: Tensor, pair_instr: Tensor) -> Tensor:
        """A (P, n, L) of every pair: text states (B, n, out_dim) of the instructions and
        visual states (P, L, hidden) of the paths; pair_instr (P,) maps pair -> instruction."""
        x, v = self.text_proj(text)[pair_instr], self.visual_proj(visual)
        if self.cfg.cosine:
            x, v = nn.functional.normalize(x, dim=-1), nn.functional.normalize(v, dim=-1)
            return self.log_temperature.exp() * alignment_matrix(x, v)
        return alignment_matrix(x, v)

    def cma_logits(self, A: Tensor, token_mask: Tensor, step_mask: Tensor, pair_instr: Tensor) -> Tensor:
        return self.score_scale * cma_score(A, token_mask[pair_instr], step_mask) + self.score_bias

    # -- NVS ---------------------------------------------------------------------------
    def nvs_targets(self, views: Tensor, encoder_pooled: Tensor) -> Tensor:
        """The latents v_s (P, L, D + 4) NVS predicts, from prepared views (P, L, 36, D + 4):
        "learned" pools each panorama with weights that depend on its views only; "state"
        returns the encoder's own pooling `encoder_pooled` (query = the path's state)."""
        if self.cfg.nvs_target == "state":
            return encoder_pooled
        weights = torch.softmax(self.nvs_target_score(views).squeeze(-1), dim=-1)
        return torch.einsum("plv,plvd->pld", weights, views)

    def nvs_logits(self, visual: Tensor, latents: Tensor, step_mask: Tensor, candidates: Tensor, same_view: Tensor) -> NvsLogits:
        """visual (P, L, hidden) and latents (P, L, D + 4) of every path in the batch;
        candidates (B, C) pair indices per instruction (column 0 its positive, -1 = none);
        same_view (B, C, L) bool, candidate's viewpoint at step s equals the positive's."""
        length = visual.shape[1]
        exists = candidates >= 0
        if not bool(exists[:, 0].all()):
            raise ValueError("nvs_logits: every instruction needs its positive in column 0")
        safe = candidates.clamp(min=0)
        pos = safe[:, 0]
        logits, cmasks, rmasks = [], [], []
        for i, k in enumerate(self.cfg.nvs_ks):
            if k >= length:
                continue
            query = visual[pos, : length - k]  # (B, T, H)
            targets = latents[safe][:, :, k:]  # (B, C, T, Dv)
            logit = torch.einsum("bctd,de,bte->btc", targets, self.nvs_w[i], query)
            cmask = exists[:, None, :] & step_mask[safe][:, :, k:].transpose(1, 2)
            not_same = ~same_view[:, :, k:].transpose(1, 2)
            not_same[:, :, 0] = True
            logits.append(logit.reshape(-1, logit.shape[-1]))
            cmasks.append((cmask & not_same).reshape(-1, logit.shape[-1]))
            rmasks.append(step_mask[pos, k:].reshape(-1))
        if not logits:
            raise ValueError(f"nvs_logits: paths of {length} steps are too short for k in {self.cfg.nvs_ks}")
        return NvsLogits(torch.cat(logits), torch.cat(cmasks), torch.cat(rmasks))

    def nvs_path_scores(self, visual: Tensor, latents: Tensor, step_mask: Tensor) -> Tensor:
        """The NVS-derived score of each path (P,): mean over valid (t, k) of v_{t+k}^T W_k h_t."""
        length = visual.shape[1]
        total = torch.zeros(visual.shape[0], device=visual.device)
        count = torch.zeros(visual.shape[0], device=visual.device)
        for i, k in enumerate(self.cfg.nvs_ks):
            if k >= length:
                continue
            logit = torch.einsum("ptd,de,pte->pt", latents[:, k:], self.nvs_w[i], visual[:, : length - k])
            valid = step_mask[:, k:].to(logit.dtype)
            total = total + (logit * valid).sum(1)
            count = count + valid.sum(1)
        if bool((count == 0).any()):
            raise ValueError("nvs_path_scores: a path is too short to predict any future step")
        return total / count

    # -- both tasks in one call (what DistributedDataParallel wraps) ---------------------
    def forward(
        self,
        tokens: Tensor,
        lengths: Tensor,
        features: Tensor,
        step_mask: Tensor,
        pair_instr: Tensor,
        candidates: Tensor,
        same_view: Tensor,
        orientations: Tensor | None = None,
        moves: Tensor | None = None,
        *,
        cma: bool = True,
        nvs: bool = True,
    ) -> dict[str, Tensor]:
        """Run the towers once and the requested heads. The language tower runs only when
        CMA is asked for (NVS never reads the instruction). `orientations` (P, L, 36, 4) and
        `moves` (P, L, move_dim) are the per-step inputs of the view convention (see
        altr.models.visual). Returns a dict with "cma_logits" (P,) and "alignment" (P, n, L)
        for CMA, and "nvs_logits", "nvs_candidate_mask", "nvs_row_mask" for NVS;
        "nvs_path_scores" (P,) whenever NVS is asked for."""
        views = self.visual.views(features, orientations)
        visual, pooled, _ = self.visual.encode_views(views, step_mask, moves)
        latents = self.nvs_targets(views, pooled) if nvs else pooled
        out: dict[str, Tensor] = {}
        if cma:
            text, token_mask = self.language(tokens, lengths)
            A = self.alignment(text, token_mask, visual, pair_instr)
            out["alignment"] = A
            out["cma_logits"] = self.cma_logits(A, token_mask, step_mask, pair_instr)
        if nvs:
            logits = self.nvs_logits(visual, latents, step_mask, candidates, same_view)
            out["nvs_logits"] = logits.logits
            out["nvs_candidate_mask"] = logits.candidate_mask
            out["nvs_row_mask"] = logits.row_mask
            out["nvs_path_scores"] = self.nvs_path_scores(visual, latents, step_mask)
        return out
