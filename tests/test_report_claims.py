"""claims.json: every record re-checked from its own numbers, by code independent of ffct's.

The re-checker below implements the formulas of docs/reproduction.md ("The claims file,
and how to cite a claim") with the standard library only: it imports nothing from
``ffct.report.verdicts``, so a verdict the report states but its numbers do not give,
or a record that lacks the numbers to decide it, fails here.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import statistics
from pathlib import Path

import pytest

from ffct import report
from ffct.errors import AnalysisError
from ffct.report.context import ReportContext

ROOT = Path(__file__).resolve().parent.parent
PAPER = Path(os.environ.get("FFCT_PAPER", "/work/shared/paper/000_d183cc185c73f62f.txt"))
WORDS = ("holds", "holds in part", "differs")
SCORE = {"holds": 1.0, "holds in part": 0.5, "differs": 0.0}
ENTRYWISE = ("values", "count", "bound", "range", "less", "above", "order", "about", "alike")
# each rule and the fields of a record it needs, beyond the common ones
NEEDS = {"range": ("x",), "limit": ("x",), "decrease": ("x",), "zero": ("reference",),
         "samples": ("n", "successes", "estimate", "ci95"), "parts": ("parts",)}
COMMON = ("rule", "paper_value", "ours", "tolerance", "units", "verdict", "why")
TOP = ("id", "claim", "paper_quote", "paper_section", "origin", "section", "paper_text",
       "ours_text")


# --- the independent re-checker ---------------------------------------------------------

def _flat(x):
    """A record's number or flat list as a list (null: a missing number)."""
    if isinstance(x, list):
        assert all(v is None or isinstance(v, int | float) for v in x), x
        return x
    assert x is None or isinstance(x, int | float), x
    return [x]


def _entry_passes(rule, o, p, t):
    if o is None or t is None:
        return False
    if rule in ("values", "count"):
        return p is not None and abs(o - p) <= t
    if rule in ("bound", "range"):
        return o <= t
    if rule in ("less", "alike"):
        return o < t
    if rule == "above":
        return o > t
    if rule == "order":
        return o >= t
    if rule == "about":
        return p is not None and p / t <= o <= p * t
    raise AssertionError(rule)


def _spread(values, n):
    return values if len(values) == n else values * n if len(values) == 1 else None


def _wilson(k, n):
    z = statistics.NormalDist().inv_cdf(0.975)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def _slope(x, y):
    lx, ly = [math.log10(v) for v in x], [math.log10(v) for v in y]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return (sum((a - mx) * (b - my) for a, b in zip(lx, ly, strict=True))
            / sum((a - mx) ** 2 for a in lx))


def recheck(rec) -> str:
    """The verdict a record's numbers give, by the documented formula of its rule."""
    rule = rec["rule"]
    for field in (*COMMON, *NEEDS.get(rule, ())):
        assert field in rec, (rec.get("id", rec.get("name")), field)
    if rule == "parts":
        words = [recheck(p) for p in rec["parts"]]
        assert rec["ours"] == [SCORE[w] for w in words], "ours: the parts' scores"
        return ("holds" if all(w == "holds" for w in words) else
                "differs" if all(w == "differs" for w in words) else "holds in part")
    ours = _flat(rec["ours"])
    if rule in ENTRYWISE:
        n = len(ours)
        tol = _spread(_flat(rec["tolerance"]), n)
        paper = _spread(_flat(rec["paper_value"]), n) if rule in (
            "values", "count", "about") else [None] * n
        assert tol is not None and paper is not None, "one tolerance, or one per entry"
        if rule == "range":
            low, high = rec["paper_value"]
            assert len(rec["x"]) == n and all(low * (1 - 1e-9) <= x <= high * (1 + 1e-9)
                                              for x in rec["x"]), "x inside the claimed range"
        ok = [_entry_passes(rule, o, p, t) for o, p, t in zip(ours, paper, tol, strict=True)]
        return "holds" if all(ok) else "differs" if not any(ok) else "holds in part"
    if rule == "zero":
        (a,), ref = ours, rec["reference"]
        hold, part = rec["tolerance"]
        assert hold == max(1e-8 * ref, 1e-12) and part == 0.1 * ref, "limits from reference"
        return "holds" if abs(a) <= hold else "holds in part" if abs(a) <= part else "differs"
    if rule == "samples":
        (est,), n, k = ours, rec["n"], rec["successes"]
        assert isinstance(n, int) and isinstance(k, int) and 0 <= k <= n and n > 0
        assert est == rec["estimate"] == k / n
        assert rec["ci95"] == pytest.approx(_wilson(k, n), abs=1e-12)
        hold, differ = rec["tolerance"]
        return "holds" if est >= hold else "differs" if est <= differ else "holds in part"
    if rule == "limit":
        x = rec["x"]
        assert len(x) == len(ours) >= 2 and all(b > a for a, b in zip(x, x[1:], strict=False))
        y = [max(abs(v), 1e-12 * abs(ours[0])) for v in ours]
        falling = all(b <= a for a, b in zip(y, y[1:], strict=False)) and y[-1] < y[0]
        s = _slope(x, y)
        return ("holds" if falling and s <= rec["tolerance"] else
                "holds in part" if falling else "differs")
    if rule == "decrease":
        assert len(rec["x"]) == len(ours) >= 2
        scale = max(abs(v) for v in ours)
        return "holds" if ours[-1] < ours[0] - rec["tolerance"] * scale else "differs"
    raise AssertionError(f"unknown rule {rule!r}")


def _walk(rec, path=()):
    yield path, rec
    for p in rec.get("parts", []):
        yield from _walk(p, (*path, p["name"]))


# --- the report's file ------------------------------------------------------------------

@pytest.fixture(scope="module")
def doc(fast_report):
    out, _ = fast_report
    return json.loads((out / "claims.json").read_text(encoding="utf-8"))


def test_every_record_rechecks_from_its_own_numbers(doc):
    assert doc["schema"] == "ffct-claims/1" and doc["mode"] == "fast" and doc["seed"] == 0
    assert len(doc["claims"]) >= 25
    checked = 0
    for rec in doc["claims"]:
        for field in TOP:
            assert field in rec, (rec["id"], field)
        assert rec["origin"] in ("paper", "ours") and rec["rule"] in doc["rules"]
        for path, r in _walk(rec):
            assert r["verdict"] in WORDS and r["why"], (rec["id"], path)
            assert recheck(r) == r["verdict"], (rec["id"], path, r["why"])
            checked += 1
    assert checked >= 60  # the claims and their parts


def test_one_record_per_sentence(doc):
    quotes = [r["paper_quote"] for r in doc["claims"]]
    ids = [r["id"] for r in doc["claims"]]
    assert len(set(quotes)) == len(quotes) and len(set(ids)) == len(ids)
    # the example: nominal masses and the heavy-body limit, one sentence, one verdict
    fnl = next(r for r in doc["claims"] if r["id"] == "f-nl-zero")
    assert "components of  $f_{NL}$  are zero" in fnl["paper_quote"]
    assert [p["name"] for p in fnl["parts"]] == ["nominal masses, body turning",
                                                "heavy-body limit, drifting and tumbling body"]
    assert [p["verdict"] for p in fnl["parts"]] == ["holds in part", "holds"]
    assert fnl["verdict"] == "holds in part"  # as docs/reproduction.md's citation example


def test_the_held_endpoint_is_a_part_of_the_payload_claim(doc):
    rec = next(r for r in doc["claims"] if r["id"] == "payload-errors-decrease")
    held = next(p for p in rec["parts"] if p["name"].startswith("held endpoint"))
    assert held["rule"] == "decrease" and held["verdict"] == "differs"
    assert held["x"][0] == pytest.approx(1e-3) and held["x"][-1] == pytest.approx(1e3)
    # docs/reproduction.md: 4.63% at the nominal 6.9 kg, 43 m/s^2 per m/s^2 at x1000
    assert held["ours"][held["x"].index(1.0)] == pytest.approx(0.0463, abs=5e-5)
    assert held["ours"][-1] == pytest.approx(43.1, abs=0.05)
    moved = next(p for p in rec["parts"] if p["name"].startswith("moved endpoint"))
    assert [(p["name"], p["verdict"]) for p in moved["parts"]] == [
        ("T_xx", "holds"), ("T_xy", "differs"), ("T_yx", "holds"), ("T_yy", "holds")]
    assert rec["verdict"] == "holds in part"


def test_classes_fit_what_the_paper_says(doc):
    by_id = {r["id"]: r for r in doc["claims"]}
    eq13 = by_id["constant-body-acceleration"]  # "can be easily included": closed loop
    assert eq13["rule"] == "bound" and eq13["tolerance"] == 2 * eq13["reference"]
    assert "easily included" in eq13["paper_quote"]
    assert by_id["body-acceleration-invariant"]["rule"] == "zero"  # "invariant" is exact
    assert by_id["fig7-identical"]["rule"] == "alike" and by_id["fig7-5-mm"]["rule"] == "about"
    samples = [p for r in doc["claims"] for _, p in _walk(r) if p["rule"] == "samples"]
    assert len(samples) == 2 and all(p["ci95"][0] <= p["estimate"] <= p["ci95"][1]
                                     for p in samples)
    eq16 = by_id["eq16"]  # docs/reproduction.md's example: 2 of 4 entries pass
    passes = [abs(o - p) <= t for o, p, t in zip(eq16["ours"], eq16["paper_value"],
                                                 eq16["tolerance"], strict=True)]
    assert passes.count(True) == 2 and eq16["verdict"] == "holds in part"


def test_the_rechecker_catches_a_changed_number(doc):
    rec = copy.deepcopy(next(r for r in doc["claims"] if r["id"] == "eq16"))
    rec["ours"] = list(rec["paper_value"])  # every entry exact: the rule says holds
    assert recheck(rec) == "holds" != rec["verdict"]
    rec = copy.deepcopy(next(r for r in doc["claims"] if r["id"] == "f-nl-zero"))
    rec["parts"][0]["ours"] = 0.0  # f_NL exactly zero at the nominal masses
    with pytest.raises(AssertionError, match="scores"):  # the parent's scores no longer fit
        recheck(rec)
    rec = copy.deepcopy(next(r for r in doc["claims"] if r["id"] == "less-than-mass-uncertainty"))
    sampled = rec["parts"][0]
    sampled["successes"] -= 1
    with pytest.raises(AssertionError):  # estimate and interval no longer follow
        recheck(sampled)


def test_the_summary_table_is_rendered_from_the_file(fast_report, doc):
    _, text = fast_report
    assert report.summary.claims_table(doc["claims"]) in text
    assert f"Of {len(doc['claims'])} claims" in text
    for i, rec in enumerate(doc["claims"], 1):
        row = next(line for line in text.splitlines() if line.startswith(f"| {i} | "))
        assert f"(`{rec['id']}`" in row and f"| **{rec['verdict']}** |" in row


def test_claims_returns_the_records_of_the_file(fast_report, doc):
    out, _ = fast_report
    assert report.claims(out) == doc["claims"] == report.claims(out / "claims.json")
    with pytest.raises(AnalysisError, match="no claims file at"):
        report.claims(out / "data")
    with pytest.raises(AnalysisError, match="expected a report folder"):
        report.claims(3)


# --- the registry of quoted sentences ----------------------------------------------------

def test_quotes_are_unique_and_verbatim():
    claims = list(report.CLAIMS.values())
    assert len({c.quote for c in claims}) == len(claims) == len(report.CLAIMS)
    if not PAPER.is_file():
        pytest.skip(f"the paper's text is not at {PAPER} (set FFCT_PAPER)")
    paper = PAPER.read_text(encoding="utf-8")
    last = -1
    for c in claims:
        at = paper.find(c.quote)
        assert at >= 0, f"{c.id}: not verbatim in the paper"
        assert paper.count(c.quote) == 1, c.id
        assert at > last, f"{c.id}: CLAIMS is in the paper's order"
        last = at
        heads = [m.group(1) for m in re.finditer(r"^#+ \**(.+?)\**$", paper[:at], re.M)]
        assert (heads[1:] or ["Abstract"])[-1] == c.paper_section, c.id  # heads[0]: title


def test_every_claim_is_checked_by_a_section():
    sources = "\n".join(p.read_text(encoding="utf-8")
                        for p in (ROOT / "ffct" / "report").glob("*.py")
                        if p.name != "quotes.py")
    for claim_id in report.CLAIMS:
        assert f'"{claim_id}"' in sources, claim_id


def test_a_check_names_a_known_claim_once(tmp_path):
    v = report.verdicts
    ctx = ReportContext(tmp_path)
    with pytest.raises(AnalysisError, match="unknown claim 'T = I'; claims are: "
                                            "less-than-mass-uncertainty, "):
        ctx.claim("T = I", v.is_zero(0.0, 1.0), paper="", ours="")
    ctx.claim("eq16-small", v.bound(0.003, 0.01), paper="", ours="")
    with pytest.raises(AnalysisError, match="claim 'eq16-small' is already checked .* give "
                                            "each check its own part name"):
        ctx.claim("eq16-small", v.bound(0.003, 0.01), paper="", ours="", part="again")
    ctx.claim("heavy-body", v.bound(0.0, 1.0), paper="", ours="", part="a")
    with pytest.raises(AnalysisError, match="cannot be checked part 'a' again"):
        ctx.claim("heavy-body", v.bound(0.0, 1.0), paper="", ours="", part="a")
    ctx.claim("heavy-body", v.bound(2.0, 1.0), paper="", ours="", part="b")
    recs = report.records.group(ctx.claims)
    assert [r.id for r in recs] == ["heavy-body", "eq16-small"]  # the paper's order
    assert recs[0].verdict.word == "holds in part" and recs[0].in_parts


def test_the_docs_state_each_rule_as_the_code_does():
    docs = " ".join((ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").split())
    for name, text in report.verdicts.RULES.items():
        assert f"- *{name}*: {' '.join(text.split())}." in docs, name


@pytest.mark.slow
def test_the_default_report_checks_every_claim_and_each_rechecks(tmp_path):
    """``make run``'s report (its benchmark section on the committed results)."""
    res = report.generate_report(tmp_path, log=lambda _: None,
                                 bench_results=ROOT / "benchmarks" / "results")
    doc = json.loads(res.claims_path.read_text(encoding="utf-8"))
    assert doc["mode"] == "default"
    assert [r["id"] for r in doc["claims"]] == list(report.CLAIMS)  # all, in the paper's order
    for rec in doc["claims"]:
        for path, r in _walk(rec):
            assert recheck(r) == r["verdict"], (rec["id"], path, r["why"])
