"""How each kind of model is asked: its beliefs at a reference and its beliefs given an answer.

- SLaTe-PRO (METHOD.md): the answer is encoded into the latent space and blended with the predicted
  latent (weight `alpha` = 0.8 on the answer) at the step it concerns, and the rollout continues
  from there: an activity answer through the activity embedding at the step where that activity is
  most likely to start ("none": the last known activity, or idle, at the first step); an object
  answer through the object encoder, as the predicted soft graph with that object moved to its most
  likely destination (yes) or kept in place (no), at the step where it was most likely to move.
- STOT (object questions only, it has no activity input): its state is the graph itself, so the
  object's row of the fed-back soft graph is blended towards the answer at that step.
- Any other predictor (count baselines): object questions only, conditioned on the object itself.
In every case the asked object's own distribution is then conditioned exactly
(`Beliefs.answer_object`): the oracle's answer is a fact about it; and, once `fit_answers` has
counted training days, every other object's move odds are updated by how that answer goes with its
moves there (hearth.queries.likelihood).

The rollouts here re-use the networks' public modules (DynamicsStepper, decode, encoders, step) and mirror
their `rollout` loops, adding the injection; nothing in hearth.model is changed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from hearth.data import Day, Household
from hearth.model.base import WINDOWS, Predictor
from hearth.model.features import DayTensors, encode_day
from hearth.model.layers import soft_adjacency
from hearth.model.slatepro import DynamicsStepper
from hearth.model.training import prior_probabilities

from .beliefs import Beliefs, from_relocations
from .questions import ACTIVITY, HORIZON, OBJECT

ALPHA = 0.8  # METHOD.md: weight of the answer in the blended latent


@dataclass(frozen=True)
class Asked:
    """One hypothetical or real answer to condition on: at reference `ref`, object index `obj`
    (OBJECT) with `moves`, or activity index `activity` (ACTIVITY; -1 for "no new activity")."""

    ref: int
    kind: str
    obj: int = -1
    moves: bool = False
    activity: int = -1


class QueryModel:
    """Object questions, exact conditioning of the asked object only (any Predictor)."""

    kinds: tuple[str, ...] = (OBJECT,)

    def __init__(self, predictor: Predictor):
        self.predictor = predictor
        self.likelihood = None  # AnswerLikelihood: how an answer bears on the other objects

    def fit_answers(self, household: Household, days: list[Day], **options) -> "QueryModel":
        """Count, on training days, how each answer bears on every object (hearth.queries.likelihood;
        `options` go to AnswerLikelihood)."""
        from .likelihood import AnswerLikelihood

        self.likelihood = AnswerLikelihood(household, days, **options)
        return self

    def _with_answer(self, ctx, post: Beliefs, a: Asked, base: Beliefs | None = None) -> Beliefs:
        """The asked object conditioned exactly; the others by the training days' likelihood ratio
        (`base`: the beliefs before the answer, when `post` already holds the model's own conditioning)."""
        if self.likelihood is not None:
            from dataclasses import replace

            from .likelihood import update

            minute = float(ctx["day"].minutes[a.ref])
            p_move = (post if base is None else base).p_move[HORIZON - 1]
            ratio = self.likelihood.ratios(a.kind, a.obj, a.moves, a.activity, minute, p_move)
            post = replace(post, dist=update(post.dist, post.cur, ratio))
        return post.answer_object(a.obj, a.moves) if a.kind == OBJECT else post

    def prepare(self, household: Household, day: Day):
        return {"household": household, "day": day}

    def beliefs(self, ctx, refs: np.ndarray) -> list[Beliefs]:
        h, day = ctx["household"], ctx["day"]
        rel = self.predictor.predict_day(h, day, np.asarray(refs))
        return [from_relocations(rel, i, day.location[int(r), h.movable]) for i, r in enumerate(refs)]

    def conditioned(self, ctx, base: dict[int, Beliefs], asked: list[Asked]) -> list[Beliefs]:
        return [self._with_answer(ctx, base[a.ref], a) for a in asked]


class NeuralQueryModel(QueryModel):
    """SLaTe-PRO and STOT (hearth.model.neural predictors)."""

    def __init__(self, predictor: Predictor, alpha: float = ALPHA, batch: int = 512, alpha_object: float | None = None):
        super().__init__(predictor)
        self.net, self.vocab, self.prior = predictor.net, predictor.vocab, predictor.prior
        self.alpha, self.batch = alpha, batch
        self.alpha_object = alpha if alpha_object is None else alpha_object  # latent weight of object answers
        self.is_slatepro = hasattr(self.net, "act_emb")
        self.kinds = (ACTIVITY, OBJECT) if self.is_slatepro else (OBJECT,)
        self.first_move = getattr(self.net.cfg, "relocation", "least_stay") == "first_move"
        M, K = self.vocab.cand.shape
        self._slot_node = np.concatenate([self.vocab.cand, np.full((M, 1), -1)], 1)  # (M, S)

    def prepare(self, household: Household, day: Day) -> dict:
        self.vocab.check(household)
        dt = encode_day(self.vocab, self.prior, day)
        idle = household.activity_index.get("idle", 0)
        with torch.no_grad():
            enc = self.net.encode(dt) if self.is_slatepro else None
        return {"household": household, "day": day, "dt": dt, "enc": enc, "idle": idle}

    # ---- beliefs from rolled-out probabilities ----
    def _beliefs(self, ctx, refs: np.ndarray, out: dict) -> list[Beliefs]:
        dt, idle = ctx["dt"], ctx["idle"]
        cur = dt.slot[torch.as_tensor(refs)].numpy()  # (B, M)
        marg = out["marg"].double().numpy()  # (B, W, M, S)
        if self.first_move:
            dist = out["first"].double().numpy()
        else:  # the paper's rule: the marginal at the step where staying is least likely (so far)
            stay = np.take_along_axis(marg, cur[:, None, :, None].repeat(WINDOWS, 1), 3)[..., 0]
            step = _running_argmin(stay)  # (B, W, M)
            dist = np.take_along_axis(marg, step[..., None].repeat(marg.shape[-1], -1), 1)
        slot_node = np.broadcast_to(self._slot_node, dist.shape[1:]).copy()
        result = []
        for i, r in enumerate(refs):
            b = Beliefs(int(r), dist[i], cur[i], slot_node)
            if "act" in out:
                last = int(dt.act[int(r) - 1])
                b.next_activity, b.p_new_activity, b.activity_step = _next_activity(out["act"][i].double().numpy(),
                                                                                    last, idle)
            b.marg = marg[i]  # kept for choosing the step an object answer concerns
            result.append(b)
        return result

    def beliefs(self, ctx, refs: np.ndarray) -> list[Beliefs]:
        refs = np.asarray(refs)
        n = len(refs)
        outs = [self._rollout(ctx, refs[i:i + self.batch], None) for i in range(0, n, self.batch)]
        return [b for i, out in zip(range(0, n, self.batch), outs) for b in self._beliefs(ctx, refs[i:i + self.batch], out)]

    def conditioned(self, ctx, base: dict[int, Beliefs], asked: list[Asked]) -> list[Beliefs]:
        result = []
        for i in range(0, len(asked), self.batch):
            chunk = asked[i:i + self.batch]
            refs = np.array([a.ref for a in chunk])
            out = self._rollout(ctx, refs, (chunk, base))
            for a, b in zip(chunk, self._beliefs(ctx, refs, out)):
                result.append(self._with_answer(ctx, b, a, base[a.ref]))
        return result

    # ---- rollouts with an injected answer ----
    @torch.no_grad()
    def _rollout(self, ctx, refs: np.ndarray, inject) -> dict:
        out = (self._rollout_slatepro if self.is_slatepro else self._rollout_stot)(ctx, refs, inject)
        blend = float(getattr(self.predictor, "blend", 0.0) or 0.0)
        if blend > 0:  # the predictor's ensemble with its count priors (hearth.model.training.predict_tensors)
            refs_t = torch.as_tensor(refs, dtype=torch.long)
            key = "first" if self.first_move else "marg"
            out[key] = (1 - blend) * out[key] + blend * prior_probabilities(ctx["dt"], refs_t, 1 if self.first_move else 0)
        return out

    def _object_target(self, a: Asked, b: Beliefs) -> tuple[int, int]:
        """(step 1..HORIZON where object a.obj is most likely to move, slot it is then in if the
        answer holds: its most likely destination for yes, its current slot for no)."""
        m, c = a.obj, int(b.cur[a.obj])
        stay = b.marg[:HORIZON, m, c]
        step = int(np.argmin(stay)) + 1
        if not a.moves:
            return step, c
        away = b.dist[HORIZON - 1, m].copy()
        away[c] = -1.0
        return step, int(np.argmax(away))

    def _rollout_slatepro(self, ctx, refs: np.ndarray, inject) -> dict:
        net, dt, enc = self.net, ctx["dt"], ctx["enc"]
        starts = torch.as_tensor(refs, dtype=torch.long)
        z, B, H, S = enc["z"], len(starts), net.cfg.history, net.S
        fixed, prior = net.fixed_adjacency(dt), dt.prior_at(starts)
        ticks = starts[:, None] + torch.arange(-H + 1, WINDOWS + 1)[None]
        pad = ticks < 0
        history = z[ticks[:, :H].clamp(0, z.shape[0] - 1)] * (~pad[:, :H])[..., None]
        minutes = dt.minutes[0] + 10 * ticks
        stepper = DynamicsStepper(net, history, minutes, pad)
        ref_state = F.one_hot(dt.slot[starts], S).float()
        state, context = ref_state, dt.context_at(starts)
        inj_step, inj_act, inj_obj = torch.zeros(B, dtype=torch.long), None, None
        if inject is not None:
            inj_step, inj_act, inj_obj = self._slatepro_answers(ctx, inject)
        marg, first, act = [], [], []
        for k in range(1, WINDOWS + 1):
            zk = stepper.predicted
            hit = inj_step == k
            if hit.any():
                target = inj_act.clone()
                obj_rows = hit & inj_obj[0]
                if obj_rows.any():  # the object encoder reads the soft graph with the answer in it
                    prev = soft_adjacency(fixed, net.movable, net.cand, state[obj_rows])
                    cur = state[obj_rows].clone()
                    rows = torch.nonzero(obj_rows)[:, 0]
                    cur[torch.arange(len(rows)), inj_obj[1][rows]] = F.one_hot(inj_obj[2][rows], S).float()
                    adj = soft_adjacency(fixed, net.movable, net.cand, cur)
                    target[rows] = net.encode_objects(prev, adj, dt.minutes[starts[rows]] + 10 * k)
                a = torch.where(inj_obj[0], self.alpha_object, self.alpha)[:, None]
                zk = torch.where(hit[:, None], (1 - a) * zk + a * target, zk)
            if k < WINDOWS:
                stepper.append(zk)  # the answered latent is what later steps attend to
            lg, lf = net.decode(state, ref_state, fixed, zk, dt.minutes[starts] + 10 * k, k, prior[:, k - 1],
                                dt.since_move[starts], context)
            state = lg.softmax(-1)
            marg.append(state), first.append(lf.softmax(-1)), act.append(net.act_dec(zk).softmax(-1))
        return {"marg": torch.stack(marg, 1), "first": torch.stack(first, 1), "act": torch.stack(act, 1)}

    def _slatepro_answers(self, ctx, inject):
        """Per row: injection step, the activity-embedding target (rows of activity answers), and for
        object answers (is-object mask, object index, slot it is put in)."""
        asked, base = inject
        B, d = len(asked), self.net.cfg.d_latent
        dt, idle = ctx["dt"], ctx["idle"]
        step = torch.zeros(B, dtype=torch.long)
        label = torch.zeros(B, dtype=torch.long)
        is_obj = torch.zeros(B, dtype=torch.bool)
        obj = torch.zeros(B, dtype=torch.long)
        slot = torch.zeros(B, dtype=torch.long)
        for i, a in enumerate(asked):
            b = base[a.ref]
            if a.kind == ACTIVITY:
                if a.activity >= 0:
                    label[i], step[i] = a.activity, int(b.activity_step[a.activity])
                else:  # no new activity: what was going on goes on
                    last = int(dt.act[a.ref - 1])
                    label[i], step[i] = (last if last != 0 else idle), 1
            else:
                is_obj[i], obj[i] = True, a.obj
                s, sl = self._object_target(a, b)
                step[i], slot[i] = s, sl
        target = self.net.act_emb(label)
        assert target.shape == (B, d)
        return step, target, (is_obj, obj, slot)

    def _rollout_stot(self, ctx, refs: np.ndarray, inject) -> dict:
        net, dt = self.net, ctx["dt"]
        starts = torch.as_tensor(refs, dtype=torch.long)
        fixed, prior = net.fixed_adjacency(dt), dt.prior_at(starts)
        state = F.one_hot(dt.slot[starts], net.S).float()
        B = len(starts)
        rows = {}
        if inject is not None:
            asked, base = inject
            for i, a in enumerate(asked):
                step, slot = self._object_target(a, base[a.ref])
                rows.setdefault(step, []).append((i, a.obj, slot))
        out = []
        for k in range(1, WINDOWS + 1):
            state = net.step(state, fixed, dt.minutes[starts] + 10 * (k - 1), prior[:, k - 1]).softmax(-1)
            for i, m, s in rows.get(k, []):  # the object's row of the fed-back graph towards the answer
                a = self.alpha_object
                state[i, m] = (1 - a) * state[i, m] + a * F.one_hot(torch.tensor(s), net.S).float()
            out.append(state)
        assert len(out) == WINDOWS and out[0].shape[0] == B
        return {"marg": torch.stack(out, 1)}


def _running_argmin(x: np.ndarray) -> np.ndarray:
    """(B, W, M): index of the (earliest) minimum of x[:, :w+1] along axis 1."""
    B, W, M = x.shape
    best = np.zeros((B, W, M), dtype=np.int64)
    cur_i, cur_v = np.zeros((B, M), dtype=np.int64), x[:, 0].copy()
    for w in range(W):
        better = x[:, w] < cur_v
        cur_i, cur_v = np.where(better, w, cur_i), np.where(better, x[:, w], cur_v)
        best[:, w] = cur_i
    return best


def _next_activity(act: np.ndarray, last: int, idle: int) -> tuple[np.ndarray, float, np.ndarray]:
    """act (W, A) p(activity[r+k-1]). Returns the next new activity's distribution (given one comes,
    at the step where a new one is most likely), the probability one comes within the horizon, and
    for each label the step (1..HORIZON) where it is most likely."""
    p = act[:HORIZON].copy()
    p[:, idle] = 0.0
    if last > 0:
        p[:, last] = 0.0
    p[:, 0] = 0.0  # "unknown" is never an answer
    new = p.sum(-1)
    k = int(np.argmax(new))
    q = p[k] / max(p[k].sum(), 1e-12)
    return q, float(np.clip(new[k], 0.0, 1.0)), p.argmax(0) + 1


def query_model(predictor: Predictor, alpha: float = ALPHA, alpha_object: float | None = None) -> QueryModel:
    """The adapter for a fitted predictor."""
    if getattr(predictor, "net", None) is not None and hasattr(predictor, "vocab"):
        return NeuralQueryModel(predictor, alpha, alpha_object=alpha_object)
    return QueryModel(predictor)
