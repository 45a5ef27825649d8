"""The claims file: one record per claim of the paper, its verdict and its numbers.

The sections' checks (:class:`~ffct.report.context.Claim`) are grouped by claim id
(one quoted sentence each, :data:`ffct.report.quotes.CLAIMS`): a claim checked once as
a whole is one record, a claim checked in parts is one record of rule ``parts`` whose
``parts`` are the checks. :func:`write_claims` writes them as ``claims.json`` beside
``report.md``; :func:`claims` reads them back (or builds them from a
:class:`~ffct.report.generate.ReportResult`), and the summary table is rendered from
that file (:func:`ffct.report.summary.claims_table`).

A record holds everything its verdict follows from (docs/reproduction.md: the
fields, and each rule's formula), so that code written independently of ffct can
re-apply the rule to it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ffct.errors import AnalysisError
from ffct.report.context import Claim
from ffct.report.quotes import CLAIMS, PaperClaim, paper_claim
from ffct.report.verdicts import Verdict, combine

__all__ = ["FILENAME", "SCHEMA", "ClaimRecord", "claims", "group", "read_claims",
           "verdict_fields", "write_claims"]

#: The claims file's name, in the report's folder.
FILENAME = "claims.json"
#: The claims file's format (its ``schema`` field).
SCHEMA = "ffct-claims/1"


@dataclass(frozen=True)
class ClaimRecord:
    """A claim of the paper and its one verdict, from one check or from its parts.

    Attributes:
        paper_claim: The claim (id, quote, title, the paper's section, origin).
        verdict: Its verdict: the check's own, or (rule ``parts``) its parts'.
        checks: The checks behind it, in the order they were made.
    """

    paper_claim: PaperClaim
    verdict: Verdict
    checks: tuple[Claim, ...]

    @property
    def id(self) -> str:
        """The claim's id."""
        return self.paper_claim.id

    @property
    def claim(self) -> str:
        """The claim in a few words."""
        return self.paper_claim.title

    @property
    def in_parts(self) -> bool:
        """Whether the claim was checked in named parts."""
        return self.checks[0].part is not None

    def to_json(self) -> dict[str, Any]:
        """The record of ``claims.json`` (see docs/reproduction.md for its fields)."""
        c = self.paper_claim
        head: dict[str, Any] = {
            "id": c.id, "claim": c.title, "paper_quote": c.quote,
            "paper_section": c.paper_section, "origin": c.origin,
            "section": self.checks[0].section,
        }
        if not self.in_parts:
            check = self.checks[0]
            return {**head, "paper_text": check.paper, "ours_text": check.ours,
                    **verdict_fields(self.verdict)}
        fields = verdict_fields(self.verdict)
        fields["parts"] = [{"name": k.part, "section": k.section, "paper_text": k.paper,
                            "ours_text": k.ours, **verdict_fields(k.verdict)}
                           for k in self.checks]
        return {**head, "paper_text": None, "ours_text": None, **fields}


def _number(x: Any) -> Any:
    """A JSON number (NaN and infinities as null) or a list of them."""
    if x is None:
        return None
    if isinstance(x, tuple | list):
        return [_number(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def verdict_fields(v: Verdict) -> dict[str, Any]:
    """A verdict's numbers and words as JSON fields (recursively for its parts)."""
    out: dict[str, Any] = {
        "rule": v.rule, "paper_value": _number(v.paper_value), "ours": _number(v.ours),
        "tolerance": _number(v.tolerance), "units": v.units, "verdict": v.word,
        "why": v.reason,
    }
    if v.x is not None:
        out["x"] = _number(v.x)
    if v.reference is not None:
        out["reference"] = _number(v.reference)
    if v.n is not None:
        out.update(n=v.n, successes=v.successes, estimate=_number(v.estimate),
                   ci95=_number(v.ci95))
    if v.parts and v.rule == "parts":
        out["parts"] = [{"name": name, **verdict_fields(p)} for name, p in v.parts]
    return out


def group(checks: Sequence[Claim]) -> tuple[ClaimRecord, ...]:
    """The checks grouped into one record per claim, in the paper's order.

    Raises:
        AnalysisError: A claim checked both as a whole and in parts, or twice.
    """
    by_id: dict[str, list[Claim]] = {}
    for c in checks:
        by_id.setdefault(c.id, []).append(c)
    out = []
    for claim_id in [k for k in CLAIMS if k in by_id] + [k for k in by_id if k not in CLAIMS]:
        found = by_id[claim_id]
        pc = paper_claim(claim_id)
        parts = [c.part for c in found]
        if None in parts:
            if len(found) > 1:
                raise AnalysisError(f"claim {claim_id!r} is checked {len(found)} times, once "
                                    "as a whole: give each check a part name")
            out.append(ClaimRecord(pc, found[0].verdict, (found[0],)))
            continue
        if len(set(parts)) != len(parts):
            twice = sorted({p for p in parts if parts.count(p) > 1})  # type: ignore[type-var]
            raise AnalysisError(f"claim {claim_id!r}: parts {twice} are checked twice")
        verdict = combine({c.part: c.verdict for c in found})  # type: ignore[misc]
        out.append(ClaimRecord(pc, verdict, tuple(found)))
    return tuple(out)


def write_claims(path: str | Path, records: Sequence[ClaimRecord], *,
                 mode: str = "default", seed: int = 0) -> Path:
    """Write ``claims.json``: the records and what produced them.

    Args:
        path: The file (``claims.json`` in the report folder).
        records: From :func:`group`.
        mode: ``fast``, ``default`` or ``full`` (the report's mode).
        seed: The report's seed.
    """
    from ffct import __version__
    from ffct.report.verdicts import RULES

    doc = {"schema": SCHEMA, "ffct": __version__, "mode": mode, "seed": int(seed),
           "paper": "Experiments with Model-Simplified Computed-Torque Manipulator "
                    "Controllers for Free-Flying Robots",
           "rules": dict(RULES), "claims": [r.to_json() for r in records]}
    p = Path(path)
    p.write_text(json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n",
                 encoding="utf-8")
    return p


def read_claims(path: str | Path) -> dict[str, Any]:
    """The whole claims document (``schema``, ``mode``, ``seed``, ``rules``, ``claims``).

    Args:
        path: ``claims.json`` or the report folder holding it.

    Raises:
        AnalysisError: No claims file there, or not one of this format.
    """
    p = Path(path)
    if p.is_dir():
        p = p / FILENAME
    if not p.is_file():
        raise AnalysisError(f"no claims file at {p}; 'ffct reproduce --out DIR' writes "
                            f"DIR/{FILENAME}")
    doc = json.loads(p.read_text(encoding="utf-8"))
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA:
        raise AnalysisError(f"{p} is not a claims file of format {SCHEMA!r}")
    return doc


def claims(source: object) -> list[dict[str, Any]]:
    """The claim records: those of ``claims.json``, one per claim of the paper.

    Args:
        source: A report folder or its ``claims.json`` (read back), or a
            :class:`~ffct.report.generate.ReportResult` (its records, exactly as written
            to the file).

    Raises:
        AnalysisError: ``source`` is neither, or the file is missing.
    """
    recs = getattr(source, "claims", None)
    if recs is not None and all(isinstance(r, ClaimRecord) for r in recs):
        return json.loads(json.dumps([r.to_json() for r in recs], allow_nan=False))
    if isinstance(source, str | Path):
        return list(read_claims(source)["claims"])
    raise AnalysisError(f"claims: expected a report folder, a claims.json path or a "
                        f"ReportResult, got {type(source).__name__}")
