"""Building blocks shared by STOT and SLaTe-PRO: MLPs, attention blocks, the graph decoder.

Shapes: B batch (ticks × rollouts), N nodes, M movable objects, S candidate slots per object
(K candidate parents + "elsewhere"), h hidden width.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.GELU(), nn.Linear(d_hidden, d_out))


class Block(nn.Module):
    """Pre-norm transformer block: self-attention (optionally causal), optional cross-attention, MLP."""

    def __init__(self, d: int, heads: int, cross: bool = False):
        super().__init__()
        self.ln1, self.attn = nn.LayerNorm(d), nn.MultiheadAttention(d, heads, batch_first=True)
        self.cross = nn.MultiheadAttention(d, heads, batch_first=True) if cross else None
        self.ln_c = nn.LayerNorm(d) if cross else None
        self.ln2, self.mlp = nn.LayerNorm(d), mlp(d, 2 * d, d)

    def forward(self, x: torch.Tensor, context: torch.Tensor | None = None,
                causal_mask: torch.Tensor | None = None) -> torch.Tensor:
        h = self.ln1(x)
        x = x + self.attn(h, h, h, attn_mask=causal_mask, need_weights=False)[0]
        if self.cross is not None:
            x = x + self.cross(self.ln_c(x), context, context, need_weights=False)[0]
        return x + self.mlp(self.ln2(x))


def causal_mask(L: int) -> torch.Tensor:
    """(L, L) bool, True where attention is forbidden (the future)."""
    return torch.triu(torch.ones(L, L, dtype=torch.bool), diagonal=1)


class TimeTokens(nn.Module):
    """The 14-value time code as 7 context tokens (one per period) for cross-attention."""

    def __init__(self, d: int, periods: int = 7):
        super().__init__()
        self.proj = nn.Linear(2, d)
        self.period = nn.Parameter(torch.randn(periods, d) / math.sqrt(d))

    def forward(self, code: torch.Tensor) -> torch.Tensor:  # (B, 14) -> (B, 7, d)
        P = code.shape[-1] // 2
        pairs = torch.stack([code[..., :P], code[..., P:]], dim=-1)  # (B, 7, 2)
        return self.proj(pairs) + self.period


def soft_adjacency(fixed: torch.Tensor, movable: torch.Tensor, cand: torch.Tensor,
                   state: torch.Tensor) -> torch.Tensor:
    """(B, N, N) parent matrix: fixed rows copied, movable rows spread over candidate parents.

    fixed (N, N) one-hot rows of the non-movable nodes (zero rows for movable ones);
    state (B, M, S) distribution over slots; cand (M, S-1) node index or -1. The "elsewhere" slot
    has no node and adds no edge.
    """
    B, M, S = state.shape
    N = fixed.shape[0]
    rows = torch.zeros(B, M, N + 1, dtype=state.dtype)
    idx = torch.where(cand < 0, N, cand).expand(B, M, S - 1)  # padded slots go to a spill column
    rows = rows.scatter_add(2, idx, state[..., : S - 1])[..., :N]
    return fixed.expand(B, N, N).index_copy(1, movable, rows)


class GraphDecoder(nn.Module):
    """STOT-style decoder: p(parent of each movable object at the next tick | graph, condition).

    For each candidate edge (m, slot) a pair embedding from both endpoints' identities and
    the edge's current weight; one round of message passing over the (soft) graph gives every node
    the embeddings of its parent and its children, so each endpoint's incoming and outgoing edges
    reach the pair; an importance net gates each candidate edge and a scoring net rates it; masked
    softmax over each object's slots. Optional extra per-edge inputs (count priors, time since the
    object last moved) and a learned residual on the priors' log-probabilities.
    """

    def __init__(self, n_nodes: int, d_cond: int, hidden: int, d_edge_extra: int = 0,
                 prior_residual: bool = False, n_heads: int = 1):
        super().__init__()
        h = hidden
        self.node = nn.Embedding(n_nodes + 1, h)  # last row: "elsewhere"
        self.node_ctx = nn.Linear(3 * h, h)  # [self, parent, children] -> context
        # pair MLP on [ctx(m), ctx(c), edge weight, extras, condition], its first layer split by part
        # so that per-node and per-batch parts are projected once, not once per edge
        self.pair_src, self.pair_dst = nn.Linear(h, h), nn.Linear(h, h, bias=False)
        self.pair_edge = nn.Linear(1 + d_edge_extra, h, bias=False)
        self.pair_cond = nn.Linear(d_cond, h, bias=False)
        self.pair_out = nn.Linear(h, h)
        # edge update on [pair, msg(m), msg(c)], split the same way
        self.upd_edge, self.upd_src, self.upd_dst = nn.Linear(h, h), nn.Linear(h, h, bias=False), nn.Linear(h, h, bias=False)
        self.upd_out = nn.Linear(h, h)
        self.importance = mlp(h, h, 1)
        self.score = mlp(h, h, n_heads)  # one scoring net output per head (e.g. marginal, first move)
        self.n_heads = n_heads
        self.prior_gain = nn.Parameter(torch.ones(n_heads, 2)) if prior_residual else None

    def project_condition(self, cond: torch.Tensor) -> torch.Tensor:
        """(..., C) condition -> (..., h): its part of the pair MLP's first layer."""
        return self.pair_cond(cond)

    def per_edge(self, cand: torch.Tensor, N: int, edge_extra: torch.Tensor | None,
                 prior_logp: torch.Tensor | None) -> tuple[torch.Tensor | None, torch.Tensor | None]:
        """What `forward` reads per real edge besides the graph: edge_extra (B,M,S,X) -> (B,E,X) and
        prior_logp (B,M,S,H,P) -> the priors' residual (B,E,H); a rollout works it out for all its
        steps at once."""
        keep = self._edges(cand, N)[0]
        extra = None if edge_extra is None else edge_extra.flatten(1, 2).index_select(1, keep)
        prior = None
        if self.prior_gain is not None and prior_logp is not None:
            prior = (prior_logp.flatten(1, 2).index_select(1, keep) * self.prior_gain).sum(-1)
        return extra, prior

    def forward(self, adj: torch.Tensor, state: torch.Tensor, movable: torch.Tensor, cand: torch.Tensor,
                cond: torch.Tensor | None, edge_extra: torch.Tensor | None = None,
                prior_logp: torch.Tensor | None = None, cond_h: torch.Tensor | None = None,
                per_edge: tuple | None = None) -> torch.Tensor:
        """adj (B,N,N), state (B,M,S), cond (B,C) (or already projected: cond_h (B,h)), edge_extra
        (B,M,S,X), prior_logp (B,M,S,H,P) (P priors' log-probabilities per head), or the two as
        `per_edge` gives them -> logits (B,H,M,S), H heads."""
        B, N, _ = adj.shape
        M, S = state.shape[1:]
        H = self.n_heads
        x = self.node.weight[:N]  # (N, h)
        parent = adj @ x  # (B, N, h): embedding of each node's parent
        children = adj.transpose(1, 2) @ x  # (B, N, h): sum over each node's children
        ctx = self.node_ctx(torch.cat([x.expand(B, N, -1), parent, children], -1))  # (B, N, h)
        ctx = torch.cat([ctx, self.node.weight[N:].expand(B, 1, -1)], 1)  # (B, N+1, h)
        # only the real candidate edges (E of the M*S slots; padding is ~40 %): the padded slots'
        # logits are -1e9 either way, so computing them only cost time
        keep, obj, node = self._edges(cand, N)
        extra, prior = self.per_edge(cand, N, edge_extra, prior_logp) if per_edge is None else per_edge
        edge = state.flatten(1).index_select(1, keep)[..., None]  # (B, E, 1)
        edge = edge if extra is None else torch.cat([edge, extra], -1)
        src_ctx = ctx.index_select(1, movable)  # (B, M, h)
        src, dst = self.pair_src(src_ctx).index_select(1, obj), self.pair_dst(ctx).index_select(1, node)  # (B, E, h)
        cnd = (self.pair_cond(cond) if cond_h is None else cond_h)[:, None]
        e = self.pair_out(F.gelu(src + dst + self.pair_edge(edge) + cnd))  # (B, E, h)
        # message passing: each endpoint's incident edges, through the node contexts
        msg = self.upd_src(src_ctx).index_select(1, obj) + self.upd_dst(ctx).index_select(1, node)
        e = e + self.upd_out(F.gelu(self.upd_edge(e) + msg))
        logits = torch.sigmoid(self.importance(e)) * self.score(e)  # (B, E, H)
        if prior is not None:
            logits = logits + prior
        full = logits.new_full((B, M * S, H), -1e9).index_copy(1, keep, logits)
        return full.unflatten(1, (M, S)).permute(0, 3, 1, 2)

    def _edges(self, cand: torch.Tensor, N: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The E real slots of the (M, S) table ("elsewhere" always; a candidate where it is not
        padding): their flat index in M*S, their object and the node context row of their parent
        ("elsewhere": row N). Worked out once per candidate table rather than on every call."""
        cached = self.__dict__.get("_edges_of")  # (the candidate tensor, N, tables); not module state
        if cached is None or cached[0] is not cand or cached[1] != N:
            M = cand.shape[0]
            node = torch.cat([cand, torch.full((M, 1), N, dtype=torch.long)], 1).reshape(-1)  # (M*S,)
            keep = torch.nonzero(node >= 0)[:, 0]
            obj = torch.arange(M).repeat_interleave(cand.shape[1] + 1)[keep]
            cached = self.__dict__["_edges_of"] = (cand, N, (keep, obj, node[keep]))
        return cached[2]


class ContextHead(nn.Module):
    """Logits over each movable object's slots from the day so far (hearth.model.context), the
    latent of the decoded tick and the count priors: an MLP per object, added to the graph
    decoder's logits. Reading the latent keeps it answerable to what is injected there (queries)."""

    def __init__(self, n_movable: int, n_slots: int, d_global: int, d_object: int, hidden: int, n_heads: int = 2):
        super().__init__()
        self.n_heads, self.S = n_heads, n_slots
        self.glob = nn.Sequential(nn.Linear(d_global, hidden), nn.GELU())
        self.object = nn.Embedding(n_movable, 16)
        self.out = nn.Sequential(nn.Linear(hidden + d_object + 16, hidden), nn.GELU(),
                                 nn.Linear(hidden, hidden), nn.GELU(), nn.Linear(hidden, n_heads * n_slots))

    def forward(self, glob: torch.Tensor, per_object: torch.Tensor) -> torch.Tensor:
        """glob (B, G), per_object (B, M, P) -> (B, H, M, S)."""
        B, M, _ = per_object.shape
        g = self.glob(glob)[:, None].expand(B, M, -1)
        x = torch.cat([g, per_object, self.object.weight[None].expand(B, M, -1)], -1)
        return self.out(x).unflatten(-1, (self.n_heads, self.S)).transpose(1, 2)


def info_nce(a: torch.Tensor, b: torch.Tensor, temperature: float = 0.1) -> torch.Tensor:
    """Contrastive loss pulling a[i] to b[i] and away from b[j], j != i (cosine similarity)."""
    a, b = F.normalize(a, dim=-1), F.normalize(b, dim=-1)
    logits = a @ b.T / temperature
    return F.cross_entropy(logits, torch.arange(len(a)))
