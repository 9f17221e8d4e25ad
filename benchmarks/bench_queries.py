"""Time choosing a question per prediction, on one core (torch with one thread), as the predictor
service does at every tick: encode the partial day, the model's beliefs at the reference, every
candidate rolled out under each answer and valued, the best taken. Prints wall and CPU time (the
CPU time is what a busy shared box does not inflate), split into the prediction and the choice.

    .venv/bin/python benchmarks/bench_queries.py --checkpoint runs/queries/ckpt/slatepro_A.pt
    .venv/bin/python benchmarks/bench_queries.py --model stot          # a one-epoch network if no checkpoint
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):  # one core: no BLAS worker threads
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from hearth.data import load_days, load_household  # noqa: E402
from hearth.model import build  # noqa: E402
from hearth.model.neural import load_predictor  # noqa: E402
from hearth.queries import QueryConfig, QueryPolicy, query_model  # noqa: E402


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--checkpoint", help="a slatepro/stot checkpoint (default: train a one-epoch network)")
    ap.add_argument("--model", default="slatepro", choices=["slatepro", "stot"])
    ap.add_argument("--data", default="/work/shared/homer_plus/householdA")
    ap.add_argument("--day", default="060")
    ap.add_argument("--refs", type=int, default=40, help="references timed (spread over the day)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    h = load_household(args.data)
    if args.checkpoint:
        predictor = load_predictor(args.checkpoint)
    else:
        days = load_days(args.data, h, names=["000", "001", "002"])
        predictor = build(args.model, train_config={"epochs": 1, "threads": 1})
        predictor.fit(h, days[:2], days[2:])
    day = load_days(args.data, h, names=[args.day])[0]
    qm = query_model(predictor).fit_answers(h, load_days(args.data, h, names=[f"{i:03d}" for i in range(54)]))
    policy = QueryPolicy(qm, h, QueryConfig())
    refs = np.linspace(1, day.n_ticks - 7, args.refs).astype(int)
    rows = []
    for r in refs:
        ctx, w0, c0 = _timed(lambda: policy.model.prepare(h, day))
        base, w1, c1 = _timed(lambda: policy.model.beliefs(ctx, np.array([r])))
        cands, w2, c2 = _timed(lambda: policy.value(ctx, base)[0])
        n_answers = sum(len(c.answers) for c in cands)
        rows.append((w0 + w1, c0 + c1, w2, c2, len(cands), n_answers))
    a = np.array(rows)
    load1 = os.getloadavg()[0]
    print(f"{predictor.name} on household {h.name}, day {args.day}, {len(refs)} references, torch threads 1, "
          f"load average {load1:.1f} on {os.cpu_count()} cores")
    print(f"candidates per reference: mean {a[:, 4].mean():.1f} (answers rolled out: mean {a[:, 5].mean():.1f}, "
          f"max {a[:, 5].max():.0f})")
    for name, wi, ci in (("prediction (encode + beliefs)", 0, 1), ("choosing (value every candidate)", 2, 3)):
        print(f"{name:34s} wall median {1e3 * np.median(a[:, wi]):6.1f} ms  p95 {1e3 * np.percentile(a[:, wi], 95):6.1f} ms"
              f" | CPU median {1e3 * np.median(a[:, ci]):6.1f} ms  p95 {1e3 * np.percentile(a[:, ci], 95):6.1f} ms")


if __name__ == "__main__":
    main()
