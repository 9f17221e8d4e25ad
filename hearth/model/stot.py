"""STOT (Spatio-Temporal Object Tracking, CoRL 2022): the published one-step baseline.

p(G_{t+1} | G_t, τ(t)) by the graph decoder of layers.GraphDecoder conditioned on the time code
only: no activity labels, no history. Trained on one-step transitions; multi-step prediction feeds
the predicted soft graph back in with the future clock. Faithful by default (no count priors); the
config can switch the priors on to measure what they are worth without the latent model.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from hearth.model.base import WINDOWS
from hearth.model.features import DayTensors, Vocabulary, time_code
from hearth.model.layers import GraphDecoder, soft_adjacency
from hearth.model.slatepro import _prior_parts


@dataclass
class StotConfig:
    gnn_hidden: int = 20  # as in STOT's reference code
    use_prior: bool = False
    relocation: str = "least_stay"  # the paper's inference (STOT has no first-move head)
    loss_scales: dict = field(default_factory=lambda: {"pred_obj": 1.0})

    def to_dict(self) -> dict:
        return asdict(self)


class Stot(nn.Module):
    def __init__(self, cfg: StotConfig, vocab: Vocabulary):
        super().__init__()
        self.cfg, self.vocab = cfg, vocab
        self.N, self.S = vocab.n_nodes, vocab.n_slots
        self.register_buffer("movable", torch.as_tensor(vocab.movable), persistent=False)
        self.register_buffer("cand", torch.as_tensor(vocab.cand), persistent=False)
        self.decoder = GraphDecoder(self.N, 14, cfg.gnn_hidden, 8 if cfg.use_prior else 0,
                                    prior_residual=cfg.use_prior)

    def step(self, state: torch.Tensor, fixed: torch.Tensor, minutes: torch.Tensor,
             prior: torch.Tensor | None) -> torch.Tensor:
        """state (B, M, S) at ticks with `minutes` (B,) -> logits (B, M, S) one tick later."""
        adj = soft_adjacency(fixed, self.movable, self.cand, state)
        extra = logp = None
        if self.cfg.use_prior:
            extra, logp = _prior_parts(prior, self.S)
            logp = logp[..., :1, :]  # the location priors only (one head)
        return self.decoder(adj, state, self.movable, self.cand, time_code(minutes), extra, logp)[:, 0]

    def fixed_adjacency(self, dt: DayTensors) -> torch.Tensor:
        adj = F.one_hot(dt.loc[0], self.N).float()
        adj[self.movable] = 0.0
        return adj

    def rollout(self, dt: DayTensors, starts: torch.Tensor, steps: int = WINDOWS) -> torch.Tensor:
        """(B, W, M, S) logits at r+1 … r+W, feeding the soft graph back with the future clock."""
        fixed, prior = self.fixed_adjacency(dt), dt.prior_at(starts)
        state = F.one_hot(dt.slot[starts], self.S).float()
        out = []
        for k in range(1, steps + 1):
            lg = self.step(state, fixed, dt.minutes[starts] + 10 * (k - 1), prior[:, k - 1])
            state = lg.softmax(-1)
            out.append(lg)
        return torch.stack(out, 1)

    @torch.no_grad()
    def predict(self, dt: DayTensors, refs: torch.Tensor, cache=None) -> dict[str, torch.Tensor]:
        """{"marg": (R, W, M, S) location probabilities at r+1 … r+W} (`cache`: unused, STOT keeps no latents)."""
        return {"marg": self.rollout(dt, refs).softmax(-1)}

    def losses(self, dt: DayTensors, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        state = F.one_hot(dt.slot[:-1], self.S).float()
        lg = self.step(state, self.fixed_adjacency(dt), dt.minutes[:-1], dt.prior[:-1, 0])
        return {"pred_obj": F.cross_entropy(lg.reshape(-1, self.S), dt.slot[1:].reshape(-1))}

    def total_loss(self, losses: dict[str, torch.Tensor]) -> torch.Tensor:
        return sum(self.cfg.loss_scales[k] * v for k, v in losses.items())
