"""The JSON-ready report of a certification (shared by certify, verify --certify and bench)."""

from __future__ import annotations

from typing import Any

from ..io import finite_or_none
from ._results import CertifyResult


def certify_document(result: CertifyResult) -> dict[str, Any]:
    """Plain JSON data: verdict, bounds, budget used, the worst box and what limits it, and
    the bounds on each hard constraint's margin over the whole box."""
    names = result.names
    lim = result.limiting
    counterexample = result.counterexample
    return {
        "verdict": result.verdict,
        "lower": finite_or_none(result.lower),
        "upper": finite_or_none(result.upper),
        "gap": finite_or_none(result.gap),
        "boxes": result.boxes,
        "seconds": result.seconds,
        "stop": result.stop,
        "method": result.method,
        "worst_box": {
            n: [float(lo), float(hi)]
            for n, lo, hi in zip(names, result.worst_lo, result.worst_hi)
        },
        "upper_chi": {n: float(v) for n, v in zip(names, result.upper_chi)},
        "counterexample": None if counterexample is None else {
            n: float(v) for n, v in zip(names, counterexample)
        },
        "limiting": {
            "formula": lim.formula,
            "predicate": lim.predicate or None,
            "time": lim.time,
            "step": lim.step,
            "side": lim.side,
        },
        "formulas_lower": {k: finite_or_none(v) for k, v in lim.formulas.items()},
        "spec_verdict": result.spec_verdict or result.verdict,
        "constraints": {
            c.name: {
                "verdict": c.verdict,
                "lower": finite_or_none(c.lower),
                "upper": finite_or_none(c.upper),
                "upper_chi": {n: float(v) for n, v in zip(names, c.upper_chi)},
                "boxes": c.boxes,
                "seconds": c.seconds,
                "stop": c.stop,
            }
            for c in result.constraints
        },
    }
