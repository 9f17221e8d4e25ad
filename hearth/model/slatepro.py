"""SLaTe-PRO (Patel, Prakash, Chernova, CoRL 2023) as METHOD.md describes it, made small and fast.

Reads top to bottom: config, object encoder, activity encoder/decoder, latent dynamics, graph
decoder (layers.GraphDecoder), the rollout, the losses. One latent per tick t (t = 0 … T-1):
z_t encodes the transition G_{t-1} → G_t (G_{-1} = G_0) and the label activity[t-1], the interval
that has just ended, so at reference r the history z_0 … z_r is exactly what EVALUATION.md allows.

Beyond the paper (each switchable in the config, kept because it won on validation days — see
docs/results/models_validation.md): the decoder is restricted to each object's candidate parents,
reads count priors (lookup tables of where the object is k ticks later given its place and the
time of day, or its place and the last activity) and the time since the object last moved, and
knows which rollout step it decodes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from hearth.model.base import WINDOWS
from hearth.model.features import DayTensors, Vocabulary, time_code
from hearth.model.context import sizes as context_sizes
from hearth.model.layers import Block, ContextHead, GraphDecoder, TimeTokens, causal_mask, info_nce, mlp, soft_adjacency


@dataclass
class SlateProConfig:
    d_latent: int = 32  # latent and transformer width (paper: 16)
    heads: int = 2
    encoder_layers: int = 1
    dynamics_layers: int = 2
    history: int = 24  # latents the dynamics attend to (4 hours; the paper: the whole day so far)
    gnn_hidden: int = 32  # graph decoder width (paper: 8, reference code: 20)
    use_prior: bool = True  # count priors as decoder inputs (beyond the paper)
    use_since_move: bool = True  # ticks since the object last moved (beyond the paper)
    use_context: bool = True  # the day so far (hearth.model.context) through a per-object head (beyond the paper)
    context_hidden: int = 64
    overshoot_steps: int = WINDOWS
    overshoot_decay: float = 0.9  # weight 0.9^k of the k-step terms (PlaNet latent overshooting)
    overshoot_starts: int = 24  # rollout starts sampled per day for the multi-step terms
    recon_ticks: int | None = None  # ticks sampled per day for the graph reconstruction term (None: all)
    temperature: float = 0.1  # contrastive losses
    first_move_weight: float = 1.0  # the decoder's second head: first new parent since the reference
    relocation: str = "first_move"  # relocation inference: "first_move" head, or the paper's "least_stay"
    loss_scales: dict = field(default_factory=lambda: {
        "recon_obj": 1.0, "recon_act": 0.2, "contrast_obj_act": 0.1,
        "pred_obj": 1.0, "pred_act": 0.2, "contrast_pred": 0.1, "overshoot": 1.0,
    })

    def to_dict(self) -> dict:
        return asdict(self)


def _prior_parts(prior: torch.Tensor, S: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(B, M, 4(S+1)) priors [time marg, time first, act marg, act first] -> edge inputs
    (B, M, S, 8) and log-probabilities (B, M, S, kind 2, table 2)."""
    blocks = prior.unflatten(-1, (4, S + 1))  # (B, M, 4, S+1)
    logp, logn = blocks[..., :S], blocks[..., S:]  # (B, M, 4, S), (B, M, 4, 1)
    extra = torch.cat([logp, logn.expand_as(logp)], 2).transpose(2, 3)  # (B, M, S, 8)
    kinds = logp.unflatten(2, (2, 2)).permute(0, 1, 4, 3, 2)  # (B, M, S, kind, table)
    return extra, kinds


def _parent_term(linear: nn.Linear, parents: torch.Tensor) -> torch.Tensor:
    """linear(parent matrix) (B, N, d) from the (B, N, N) matrix or, for a hard graph, the (B, N)
    parent indices (a one-hot row times the weight is exactly that weight's column)."""
    return linear.weight.T[parents] if parents.dtype == torch.long else linear(parents)


class SlatePro(nn.Module):
    def __init__(self, cfg: SlateProConfig, vocab: Vocabulary):
        super().__init__()
        self.cfg, self.vocab = cfg, vocab
        N, A, S, d = vocab.n_nodes, len(vocab.activities), vocab.n_slots, cfg.d_latent
        self.N, self.A, self.S = N, A, S
        self.register_buffer("movable", torch.as_tensor(vocab.movable), persistent=False)
        self.register_buffer("cand", torch.as_tensor(vocab.cand), persistent=False)
        # object encoder f_enc: node identity ⊕ previous and current parent, attention, max-pool
        self.node_id = nn.Embedding(N, d)
        self.prev_parent = nn.Linear(N, d, bias=False)  # applied to the (soft) parent distribution
        self.cur_parent = nn.Linear(N, d, bias=False)
        self.time_tokens = TimeTokens(d)
        self.enc_blocks = nn.ModuleList(Block(d, cfg.heads, cross=True) for _ in range(cfg.encoder_layers))
        self.enc_out = nn.Linear(d, d)
        # activity encoder g_enc (an embedding per label) and decoder g_dec (MLP classifier)
        self.act_emb = nn.Embedding(A, d)
        self.act_dec = mlp(d, 2 * d, A)
        # latent dynamics h: causal transformer, absolute time added like a positional embedding
        self.dyn_time = nn.Linear(14, d)
        self.dyn_blocks = nn.ModuleList(Block(d, cfg.heads) for _ in range(cfg.dynamics_layers))
        self.dyn_head = mlp(d + 14, 2 * d, d)  # also told the clock of the tick it predicts
        # object decoder f_dec: STOT's edge message passing conditioned on the latent
        extra = 1 + (8 if cfg.use_prior else 0) + (1 if cfg.use_since_move else 0)  # ref slot, priors, since
        self.decoder = GraphDecoder(N, d + 14 + WINDOWS, cfg.gnn_hidden, extra, prior_residual=cfg.use_prior,
                                    n_heads=2)  # heads: location at the tick, first move so far
        if cfg.use_context:
            M = len(vocab.movable)
            d_glob, d_obj = context_sizes(M, S, A)
            self.context_head = ContextHead(M, S, d_glob + d + 14 + WINDOWS, d_obj + 4 * (S + 1) + 1, cfg.context_hidden)

    # ---- encoders -------------------------------------------------------------------------------
    def encode_objects(self, adj_prev: torch.Tensor, adj_cur: torch.Tensor, minutes: torch.Tensor) -> torch.Tensor:
        """(B, N, N) parent matrices before/after (or, for hard graphs, (B, N) parent indices: the
        same values, a lookup instead of a product with a one-hot matrix), (B,) minute of day ->
        (B, d) object latent."""
        B = adj_cur.shape[0]
        x = (self.node_id.weight + _parent_term(self.prev_parent, adj_prev)
             + _parent_term(self.cur_parent, adj_cur))  # (B, N, d)
        ctx = self.time_tokens(time_code(minutes))
        for blk in self.enc_blocks:
            x = blk(x, context=ctx)
        z = self.enc_out(x.max(dim=1).values)
        assert z.shape == (B, self.cfg.d_latent)
        return z

    def encode(self, dt: DayTensors, lo: int = 0, hi: int | None = None) -> dict[str, torch.Tensor]:
        """Latents z_t of ticks lo … hi (default all; zero elsewhere): object, activity (where the
        label is known) and fused."""
        T = dt.loc.shape[0]
        hi = T - 1 if hi is None else hi
        adj = dt.loc[max(lo - 1, 0):hi + 1]  # (T', N) parent of every node
        adj_prev = torch.cat([adj[:1], adj[:-1]]) if lo == 0 else adj[:-1]
        adj = adj if lo == 0 else adj[1:]
        inputs = (adj_prev, adj, dt.minutes[lo:hi + 1])
        online = hi == lo and not self.training and not torch.is_grad_enabled()  # one new tick
        z_obj = self._traced("encode_objects", inputs) if online else self.encode_objects(*inputs)
        act = torch.cat([torch.zeros(1, dtype=torch.long), dt.act[:-1]])[lo:hi + 1]  # activity[t-1]
        known = (act != 0).float()[:, None]
        z_act = self.act_emb(act)
        z = (z_obj + known * z_act) / (1 + known)  # fusion: a missing label contributes nothing
        out = {"z": z, "z_obj": z_obj, "z_act": z_act, "known": known[:, 0]}
        if lo > 0 or hi < T - 1:
            out = {k: torch.zeros((T,) + v.shape[1:]).index_copy(0, torch.arange(lo, hi + 1), v) for k, v in out.items()}
        return out

    # ---- latent dynamics ------------------------------------------------------------------------
    def dynamics(self, seq: torch.Tensor, minutes: torch.Tensor, pad: torch.Tensor) -> torch.Tensor:
        """seq (B, L, d) latents at ticks with `minutes` (B, L), `pad` (B, L) True before the day's
        start -> (B, L, d): output p predicts the latent one tick after position p."""
        B, L, _ = seq.shape
        h = seq + self.dyn_time(time_code(minutes))
        mask = causal_mask(L)[None].expand(B, L, L) | pad[:, None, :]
        mask = mask & ~torch.eye(L, dtype=torch.bool)  # a padded position may see itself (no NaN)
        mask = mask.repeat_interleave(self.cfg.heads, 0)
        for blk in self.dyn_blocks:
            h = blk(h, causal_mask=mask)
        return self.dyn_head(torch.cat([h, time_code(minutes + 10)], -1))

    # ---- object decoder -------------------------------------------------------------------------
    def decode(self, state: torch.Tensor, ref_state: torch.Tensor, fixed: torch.Tensor, latent: torch.Tensor,
               minutes: torch.Tensor, step: int, prior: torch.Tensor, since: torch.Tensor,
               context: tuple[torch.Tensor, torch.Tensor] | None = None):
        """Two (B, M, S) logits at the decoded tick (at `minutes`), `step` ticks after the reference:
        every movable object's parent there, and its first new parent since the reference (or the
        reference slot: stays). state (B, M, S) slot distribution one tick earlier (soft in a
        rollout); ref_state (B, M, S) at the reference; prior (B, M, 4(S+1)); since (B, M);
        context: `DayTensors.context_at(reference)` (needed with `use_context`)."""
        steps = torch.full((state.shape[0],), step)
        return self.decode_state(state, fixed, self.decode_inputs(ref_state, latent, minutes, steps, prior, since, context))

    def decode_inputs(self, ref_state, latent, minutes, steps, prior, since, context) -> tuple:
        """What `decode` reads besides the graph state (so a rollout computes it for all its steps
        at once): the condition's projection, the extras and the priors' residual of every real
        edge (`GraphDecoder.per_edge`) and the context head's logits. Per row: `steps` (B,) ticks
        after the reference, the rest as in `decode`."""
        B, M, S = ref_state.shape
        cond = torch.cat([latent, time_code(minutes), F.one_hot(steps - 1, WINDOWS).float()], -1)
        extra, logp = [ref_state[..., None]], None
        if self.cfg.use_prior:
            e, logp = _prior_parts(prior, S)
            extra.append(e)
        if self.cfg.use_since_move:
            extra.append(since[..., None, None].expand(B, M, S, 1))
        head = None
        if self.cfg.use_context:
            glob, per_object = context
            head = self.context_head(torch.cat([glob, cond], -1), torch.cat([per_object, prior, since[..., None]], -1))
        edge_extra, residual = self.decoder.per_edge(self.cand, self.N, torch.cat(extra, -1), logp)
        return self.decoder.project_condition(cond), edge_extra, residual, head

    def decode_state(self, state: torch.Tensor, fixed: torch.Tensor, inputs: tuple):
        """`decode` given its `decode_inputs`."""
        B, M, S = state.shape
        cond_h, edge_extra, residual, head = inputs
        adj = soft_adjacency(fixed, self.movable, self.cand, state)
        logits = self.decoder(adj, state, self.movable, self.cand, None, cond_h=cond_h, per_edge=(edge_extra, residual))
        if head is not None:
            logits = logits + head
        assert logits.shape == (B, 2, M, S)
        return logits[:, 0], logits[:, 1]

    def fixed_adjacency(self, dt: DayTensors) -> torch.Tensor:
        """(N, N) parent rows of the non-movable nodes (they never move), zero rows for movable ones."""
        adj = F.one_hot(dt.loc[0], self.N).float()
        adj[self.movable] = 0.0
        return adj

    # ---- rollout: encode the history, roll the latent forward, decode each step -----------------
    def rollout(self, dt: DayTensors, starts: torch.Tensor, steps: int = WINDOWS, enc: dict | None = None) -> dict:
        """From each start tick r: z_{r+1..r+steps} predicted from the last `history` latents, and the
        decoded graphs (soft, fed back)."""
        enc = self.encode(dt) if enc is None else enc
        z, B, H = enc["z"], len(starts), self.cfg.history
        fixed, prior = self.fixed_adjacency(dt), dt.prior_at(starts)
        # row b: latents z_{r-H+1} … z_r (padding before the day's start), then the predicted ones
        ticks = starts[:, None] + torch.arange(-H + 1, steps + 1)[None]  # (B, H + steps)
        pad = ticks < 0
        seq = z[ticks[:, :H].clamp(0, z.shape[0] - 1)] * (~pad[:, :H])[..., None]  # never the future
        minutes = dt.minutes[0] + 10 * ticks  # the clock runs on past the end of the day
        ref_state = F.one_hot(dt.slot[starts], self.S).float()
        glob, per_object = dt.context_at(starts)
        inputs = (seq[:, :H], minutes, pad, ref_state, fixed, prior, dt.since_move[starts], glob, per_object,
                  dt.minutes[starts])
        if B == 1 and steps == WINDOWS and not self.training and not torch.is_grad_enabled():
            latents, marg, first, act_logits = self._traced("rollout_core", inputs)  # online: one reference
        else:
            latents, marg, first, act_logits = self.rollout_core(*inputs, steps=steps)
        return {"latent": latents, "marg": marg, "first": first, "act_logits": act_logits}
        # (B, W, d), (B, W, M, S) ×2, (B, W, A)

    def rollout_core(self, history, minutes, pad, ref_state, fixed, prior, since, glob, per_object, ref_minutes,
                     steps: int = WINDOWS):
        """The rollout on tensors only (so that it can be traced): latents, location and first-move
        logits, activity logits, each stacked over the steps. The latents never read the decoded
        graphs, so they come first, and what the decoder reads besides the graph (condition, prior
        parts, context head) is computed for all steps in one batch; only the graph decoding runs
        step by step, each step's soft graph fed to the next."""
        stepper = DynamicsStepper(self, history, minutes, pad)
        B, W = since.shape[0], steps
        latents = []
        for k in range(1, steps + 1):
            latents.append(stepper.predicted)  # (B, d): the prediction of z_{r+k}
            if k < steps:
                stepper.append(stepper.predicted)
        z = torch.stack(latents, 1)  # (B, W, d)
        k = torch.arange(1, W + 1)
        inputs = self.decode_inputs(
            ref_state[:, None].expand(-1, W, -1, -1).flatten(0, 1), z.flatten(0, 1),
            (ref_minutes[:, None] + 10 * k).flatten(), k.repeat(B), prior[:, :W].flatten(0, 1),
            since[:, None].expand(-1, W, -1).flatten(0, 1),
            (glob[:, None].expand(-1, W, -1).flatten(0, 1), per_object[:, None].expand(-1, W, -1, -1).flatten(0, 1)))
        inputs = [None if t is None else t.unflatten(0, (B, W)) for t in inputs]
        state, marg, first = ref_state, [], []
        for k in range(steps):
            lg, lf = self.decode_state(state, fixed, [None if t is None else t[:, k] for t in inputs])
            state = lg.softmax(-1)  # the soft graph is fed back
            marg.append(lg), first.append(lf)
        return z, torch.stack(marg, 1), torch.stack(first, 1), self.act_dec(z)

    def _traced(self, method: str, inputs: tuple):
        """`self.<method>(*inputs)` for one tick or one reference, traced once per method (TorchScript:
        ~40 % less per-operation overhead, which is most of an online prediction). The trace shares
        the parameters, so it stays right when they change."""
        traces = self.__dict__.setdefault("_traces", {})  # not registered submodules: no state_dict entries
        trace = traces.get(method)
        if trace is None:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # shape asserts and constants: fixed for one row
                trace = traces[method] = torch.jit.trace(_Method(self, method), inputs, check_trace=False)
            for _ in range(2):  # the executor optimises on its first runs: pay that here, not on a later tick
                trace(*inputs)
        return trace(*inputs)

    @torch.no_grad()
    def predict(self, dt: DayTensors, refs: torch.Tensor, cache: "LatentCache | None" = None) -> dict[str, torch.Tensor]:
        """Probabilities at r+1 … r+W: "marg" and "first" (R, W, M, S), "act" (R, W, A). With a
        `cache`, latents of ticks seen before are not encoded again (online prediction)."""
        lo = max(int(refs.min()) - self.cfg.history + 1, 0)  # only the latents the rollout reads
        hi = int(refs.max())
        enc = cache.encode(self, dt, lo, hi) if cache is not None else self.encode(dt, lo, hi)
        out = self.rollout(dt, refs, enc=enc)
        return {"marg": out["marg"].softmax(-1), "first": out["first"].softmax(-1),
                "act": out["act_logits"].softmax(-1)}

    # ---- losses ---------------------------------------------------------------------------------
    def losses(self, dt: DayTensors, generator: torch.Generator | None = None) -> dict[str, torch.Tensor]:
        cfg, T, S = self.cfg, dt.loc.shape[0], self.S
        enc = self.encode(dt)
        z, z_obj = enc["z"], enc["z_obj"]
        fixed, prior = self.fixed_adjacency(dt), dt.prior
        tgt_act = dt.target_act[:-1]  # label of the interval ending at tick t, t = 1 … T-1
        out = {}
        # reconstruction: decode G_t from G_{t-1} and z_t; labels from the fused, object and label latents
        t = torch.arange(T - 1)  # G_t decoded for t + 1
        if cfg.recon_ticks is not None and cfg.recon_ticks < T - 1:
            t = torch.randperm(T - 1, generator=generator)[:cfg.recon_ticks].sort().values
        state_prev = F.one_hot(dt.slot[t], S).float()
        lg, _ = self.decode(state_prev, state_prev, fixed, z[t + 1], dt.minutes[t + 1], 1, prior[t, 0], dt.since_move[t],
                            dt.context_at(t))
        out["recon_obj"] = F.cross_entropy(lg.reshape(-1, S), dt.slot[t + 1].reshape(-1))
        out["recon_act"] = (F.cross_entropy(self.act_dec(z[1:]), tgt_act)
                            + F.cross_entropy(self.act_dec(z_obj[1:]), tgt_act)
                            + F.cross_entropy(self.act_dec(self.act_emb(tgt_act)), tgt_act)) / 3
        # object–activity contrastive: the object latent of a step near its own label's embedding
        sim = F.normalize(z_obj[1:], dim=-1) @ F.normalize(self.act_emb.weight, dim=-1).T
        out["contrast_obj_act"] = F.cross_entropy(sim / cfg.temperature, tgt_act)
        # prediction (k = 1) and latent overshooting (k = 2 … W) from sampled starts
        n = min(cfg.overshoot_starts, T - 1)
        starts = torch.randperm(T - 1, generator=generator)[:n].sort().values
        ro = self.rollout(dt, starts, cfg.overshoot_steps, enc)
        terms, weights = [], []
        for k in range(1, cfg.overshoot_steps + 1):
            ok = starts + k <= T - 1
            if not ok.any():
                continue
            s = starts[ok]
            obj = (F.cross_entropy(ro["marg"][ok, k - 1].reshape(-1, S), dt.target_marg[s, k - 1].reshape(-1))
                   + cfg.first_move_weight * F.cross_entropy(ro["first"][ok, k - 1].reshape(-1, S),
                                                             dt.target_first[s, k - 1].reshape(-1)))
            act = F.cross_entropy(ro["act_logits"][ok, k - 1], dt.target_act[s + k - 1])
            target = z[s + k] if k == 1 else z[s + k].detach()  # stop-gradient on later targets
            lat = info_nce(ro["latent"][ok, k - 1], target, cfg.temperature)
            if k == 1:
                out["pred_obj"], out["pred_act"], out["contrast_pred"] = obj, act, lat
            else:
                terms.append(obj + cfg.loss_scales["pred_act"] * act + cfg.loss_scales["contrast_pred"] * lat)
                weights.append(cfg.overshoot_decay ** k)
        out["overshoot"] = (sum(w * t for w, t in zip(weights, terms)) / sum(weights) if terms
                            else torch.zeros(()))
        return out

    def total_loss(self, losses: dict[str, torch.Tensor]) -> torch.Tensor:
        return sum(self.cfg.loss_scales[k] * v for k, v in losses.items())


class _Method(nn.Module):
    """One method of a network as a module's forward (what torch.jit.trace takes)."""

    def __init__(self, net: SlatePro, method: str):
        super().__init__()
        self.net, self.method = net, method

    def forward(self, *inputs):
        return getattr(self.net, self.method)(*inputs)


class DynamicsStepper:
    """The causal latent dynamics run incrementally: the history once, then one new position per
    rollout step through every block, attending to cached keys and values — the same outputs as
    `SlatePro.dynamics` (tested) for a fraction of the operations."""

    def __init__(self, net: SlatePro, history: torch.Tensor, minutes: torch.Tensor, pad: torch.Tensor):
        """history (B, H, d) latents; minutes, pad (B, H + steps) for every position to come."""
        self.net, self.open = net, ~pad  # open: positions that may be attended to (the day has begun)
        B, H, d = history.shape
        self.heads = net.cfg.heads
        # the clock of every position, as the dynamics read it and as the head reads it (the tick
        # predicted next), coded once rather than once per step (the projection stays per step: one
        # batch of all of them would round training's gradients otherwise)
        self.time_in, self.time_next = time_code(minutes), time_code(minutes + 10)
        x = history + net.dyn_time(self.time_in[:, :H])
        mask = causal_mask(H)[None].expand(B, H, H) | pad[:, None, :H]
        mask = (mask & ~torch.eye(H, dtype=torch.bool)).repeat_interleave(self.heads, 0)
        self.keys, self.values = [], []  # per block (B, heads, L, d/heads)
        for blk in net.dyn_blocks:
            _, k, v = self._qkv(blk, blk.ln1(x))
            self.keys.append(k), self.values.append(v)
            x = blk(x, causal_mask=mask)
        self.length = H
        self.predicted = self._head(x[:, -1])

    def _qkv(self, blk, h: torch.Tensor):
        """Multi-head query, key, value (B, heads, L, d/heads) of nn.MultiheadAttention's projections."""
        q, k, v = F.linear(h, blk.attn.in_proj_weight, blk.attn.in_proj_bias).chunk(3, -1)
        return tuple(t.unflatten(-1, (self.heads, -1)).transpose(1, 2) for t in (q, k, v))

    def _head(self, h: torch.Tensor) -> torch.Tensor:
        return self.net.dyn_head(torch.cat([h, self.time_next[:, self.length - 1]], -1))

    def append(self, z: torch.Tensor) -> None:
        """Add the latent z (B, d) at the next position; `predicted` becomes the one after it."""
        i = self.length
        x = (z + self.net.dyn_time(self.time_in[:, i]))[:, None]  # (B, 1, d)
        open_ = self.open[:, None, None, :i + 1]  # (B, 1, 1, L): False before the day's start
        for b, blk in enumerate(self.net.dyn_blocks):
            q, k, v = self._qkv(blk, blk.ln1(x))
            self.keys[b] = torch.cat([self.keys[b], k], 2)
            self.values[b] = torch.cat([self.values[b], v], 2)
            att = F.scaled_dot_product_attention(q, self.keys[b], self.values[b], attn_mask=open_)
            x = x + blk.attn.out_proj(att.transpose(1, 2).flatten(2))
            x = x + blk.mlp(blk.ln2(x))
        self.length = i + 1
        self.predicted = self._head(x[:, 0])


class LatentCache:
    """Latents of ticks already encoded. A tick's latent depends only on its two graphs, the label
    before it and its clock, so an online predictor, called once per tick on the day so far,
    encodes one new tick instead of the whole history. Belongs to one set of weights: clear it
    when they change."""

    def __init__(self, size: int = 4096):
        self.size, self.entries = size, {}

    def clear(self) -> None:
        self.entries.clear()

    def encode(self, net: SlatePro, dt: DayTensors, lo: int, hi: int) -> dict[str, torch.Tensor]:
        """{"z": (T, d)} with rows lo … hi filled, as `net.encode(dt, lo, hi)["z"]`."""
        T = dt.loc.shape[0]
        loc, act, minutes = dt.loc.numpy(), dt.act.numpy(), dt.minutes.numpy()
        keys = [(loc[max(t - 1, 0)].tobytes(), loc[t].tobytes(), int(act[t - 1]) if t > 0 else 0, int(minutes[t]))
                for t in range(lo, hi + 1)]
        missing = [t for t, k in zip(range(lo, hi + 1), keys) if k not in self.entries]
        if missing:
            for a, b in _runs(missing):  # contiguous runs, encoded in one batch each
                z = net.encode(dt, a, b)["z"]
                for t in range(a, b + 1):
                    self.entries[keys[t - lo]] = z[t]
            if len(self.entries) > self.size:
                for k in list(self.entries)[: len(self.entries) - self.size]:
                    del self.entries[k]
        z = torch.zeros(T, net.cfg.d_latent)
        z[lo:hi + 1] = torch.stack([self.entries[k] for k in keys])
        return {"z": z}


def _runs(ticks: list[int]) -> list[tuple[int, int]]:
    runs, start = [], ticks[0]
    for a, b in zip(ticks, ticks[1:] + [None]):
        if b != a + 1:
            runs.append((start, a))
            start = b
    return runs
