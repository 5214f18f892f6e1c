"""What training does to the two encoders, measured the same way for every agent (cold or
warm) so that a warm start's plasticity can be compared with a fresh one's:

- the Frobenius norm of each LSTM tensor of the language encoder (`language.lstm.*`) and of
  the visual encoder (`visual.cells.*`);
- saturation on a fixed batch, greedy and in eval mode (no dropout): the share of LSTM gate
  pre-activations (input, forget, cell and output gates of every layer, direction and step)
  whose magnitude exceeds `GATE_THRESHOLD`, and the share of the cells' tanh outputs
  (tanh(c_t)) whose magnitude exceeds `TANH_THRESHOLD`. A saturated gate passes almost no
  gradient (sigmoid'(3) = 0.045), which is how a large pre-trained LSTM stops learning.

The language LSTM (cuDNN-style `nn.LSTM` over packed sequences) is re-run step by step from
its own weights, each direction over each sentence's own tokens, so its internals can be
read; `language_saturation` checks that the recomputed top layer equals the module's output.
The visual LSTM cells are observed with forward pre-hooks during a greedy rollout.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor, nn

if TYPE_CHECKING:
    from altr.agents.navigator import Navigator

GATE_THRESHOLD = 3.0
TANH_THRESHOLD = 0.95
SHARE_NAMES = ("gates_above_3", "cell_tanh_above_0.95")


def lstm_tensor_norms(model: Navigator) -> dict[str, float]:
    """Frobenius norm of every LSTM tensor of both encoders, by parameter name."""
    out = {f"language.{n}": float(p.detach().norm()) for n, p in model.language.named_parameters() if n.startswith("lstm.")}
    out |= {f"visual.{n}": float(p.detach().norm()) for n, p in model.visual.named_parameters() if n.startswith("cells.")}
    return out


class _Counts:
    """Running counts of saturated gate pre-activations and cell tanh outputs."""

    def __init__(self) -> None:
        self.gates = self.gates_over = self.cells = self.cells_over = 0

    def add(self, gates: Tensor, cell_tanh: Tensor) -> None:
        self.gates += gates.numel()
        self.gates_over += int((gates.abs() > GATE_THRESHOLD).sum())
        self.cells += cell_tanh.numel()
        self.cells_over += int((cell_tanh.abs() > TANH_THRESHOLD).sum())

    def shares(self) -> dict[str, float]:
        return dict(zip(SHARE_NAMES, (self.gates_over / max(self.gates, 1), self.cells_over / max(self.cells, 1)),
                        strict=True))


def _lstm_direction(lstm: nn.LSTM, layer: int, reverse: bool, x: Tensor, lengths: Tensor,
                    counts: _Counts) -> Tensor:
    """One direction of one layer over (B, n, d) inputs, each row over its first lengths[b]
    steps (the backward direction from its own last token); zeros at padding."""
    suffix = f"_l{layer}" + ("_reverse" if reverse else "")
    w_ih, w_hh = getattr(lstm, f"weight_ih{suffix}"), getattr(lstm, f"weight_hh{suffix}")
    bias = getattr(lstm, f"bias_ih{suffix}") + getattr(lstm, f"bias_hh{suffix}")
    batch, n, _ = x.shape
    hidden = lstm.hidden_size
    h = x.new_zeros(batch, hidden)
    c = x.new_zeros(batch, hidden)
    out = x.new_zeros(batch, n, hidden)
    for t in range(n):
        active = lengths > t
        if not bool(active.any()):
            break
        # Row b reads its token lengths[b] - 1 - t going backwards, token t going forwards.
        index = (lengths - 1 - t).clamp(min=0) if reverse else torch.full_like(lengths, t)
        x_t = x[torch.arange(batch), index]
        gates = x_t @ w_ih.T + h @ w_hh.T + bias
        i, f, g, o = gates.chunk(4, dim=1)
        c_new = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
        cell_tanh = torch.tanh(c_new)
        h_new = torch.sigmoid(o) * cell_tanh
        counts.add(gates[active], cell_tanh[active])
        keep = active[:, None]
        h, c = torch.where(keep, h_new, h), torch.where(keep, c_new, c)
        out[active, index[active]] = h_new[active]
    return out


@torch.no_grad()
def language_saturation(model: Navigator, tokens: Tensor, lengths: Tensor) -> dict[str, float]:
    """Saturation shares of the language LSTM on (B, n) tokens, recomputed step by step."""
    encoder = model.language
    lstm = encoder.lstm
    counts = _Counts()
    x = encoder.embedding(tokens)
    for layer in range(lstm.num_layers):
        x = torch.cat([_lstm_direction(lstm, layer, reverse, x, lengths, counts) for reverse in (False, True)], dim=-1)
    states, mask = encoder(tokens, lengths)
    recomputed = torch.tanh(encoder.combine(x)) * mask[..., None]
    if not torch.allclose(recomputed, states, atol=1e-4):  # the recomputation must be the module itself
        raise RuntimeError("language_saturation: the step-by-step LSTM disagrees with the encoder's own output")
    return counts.shares()


@torch.no_grad()
def visual_saturation(model: Navigator, run_rollout) -> dict[str, float]:
    """Saturation shares of the visual LSTM cells while `run_rollout()` decodes."""
    counts = _Counts()

    def observe(cell: nn.LSTMCell, inputs: tuple[Tensor, tuple[Tensor, Tensor]]) -> None:
        x, (h, c) = inputs
        gates = x @ cell.weight_ih.T + h @ cell.weight_hh.T + cell.bias_ih + cell.bias_hh
        i, f, g, _ = gates.chunk(4, dim=1)
        counts.add(gates, torch.tanh(torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)))

    handles = [cell.register_forward_pre_hook(observe) for cell in model.visual.cells]
    try:
        run_rollout()
    finally:
        for handle in handles:
            handle.remove()
    return counts.shares()


def encoder_diagnostics(model: Navigator, agent_data: Any, instructions: Sequence, cfg: Any) -> dict[str, Any]:
    """{"norms": {tensor: norm}, "language": shares, "visual": shares} on `instructions`."""
    from altr.agents.env import Episode
    from altr.agents.rollout import rollout
    from altr.agents.trainer import encode, instruction_texts

    was_training = model.training
    model.eval()
    device = next(model.parameters()).device
    try:
        tokens, lengths = encode(agent_data.vocab, instruction_texts(instructions, cfg), cfg.max_tokens)
        tokens, lengths = tokens.to(device), lengths.to(device)
        language = language_saturation(model, tokens, lengths)
        episodes = [Episode.from_instruction(i) for i in instructions]
        visual = visual_saturation(model, lambda: rollout(model, agent_data.env, episodes, tokens, lengths, "greedy",
                                                          stop_on_revisit=cfg.stop_on_revisit))
    finally:
        model.train(was_training)
    return {"norms": lstm_tensor_norms(model), "language": language, "visual": visual}


def diagnostics_row(diagnostics: dict[str, Any]) -> dict[str, float]:
    """The flat columns a curve row carries: each encoder's saturation shares and total LSTM norm."""
    norms = diagnostics["norms"]
    row = {f"{encoder}/{name}": diagnostics[encoder][name] for encoder in ("language", "visual") for name in SHARE_NAMES}
    for encoder in ("language", "visual"):
        row[f"{encoder}/lstm_norm"] = float(sum(v * v for k, v in norms.items() if k.startswith(encoder)) ** 0.5)
    return row
