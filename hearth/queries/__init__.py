"""Interactive queries: the one question worth asking at a reference, and the prediction given its answer.

    policy = QueryPolicy(query_model(predictor), household, QueryConfig(threshold=0.5))
    ctx = policy.model.prepare(household, day)
    beliefs = policy.model.beliefs(ctx, refs)
    candidates = policy.value(ctx, beliefs)        # per reference, each valued by expected information gain
    best = policy.best(candidates[i])               # ask best.question if its gain >= threshold

See METHOD.md "Interactive queries"; hearth.eval.queries scores it offline with the oracle.
"""

from .beliefs import Beliefs, to_relocations
from .gain import entropy, expected_gain
from .models import ALPHA, Asked, NeuralQueryModel, QueryModel, query_model
from .oracle import oracle_answer
from .policy import Asker, Candidate, QueryConfig, QueryPolicy
from .questions import ACTIVITY, NO_NEW_ACTIVITY, OBJECT, Question, activity_text, object_text

__all__ = ["ACTIVITY", "ALPHA", "Asked", "Asker", "Beliefs", "Candidate", "NO_NEW_ACTIVITY", "NeuralQueryModel",
           "OBJECT", "Question", "QueryConfig", "QueryModel", "QueryPolicy", "activity_text", "entropy",
           "expected_gain", "object_text", "oracle_answer", "query_model", "to_relocations"]
