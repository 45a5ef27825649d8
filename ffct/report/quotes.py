"""The claims the report checks: each one sentence or equation of the paper, quoted.

:data:`CLAIMS` is the one list of them, in the paper's order. A section records its
check of a claim with ``ctx.claim(ID, verdict, ...)``; checks of the same claim from
several sections (or several checks in one) are its named *parts*, judged together
by the rule ``parts`` (:func:`ffct.report.verdicts.combine`). So each sentence of
the paper gets one verdict, and no two claims quote the same sentence.

A claim *of ours* (``origin="ours"``) extends the paper beyond what it shows (another
robot, a rule of thumb); it quotes the sentence it extends.

Quotes are verbatim: exact substrings of the paper's text as distributed with the
project (``shared/paper``), LaTeX and the text's double spaces included, so that a
reader can find them with a text search.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from ffct.errors import AnalysisError

__all__ = ["CLAIMS", "ORIGINS", "PaperClaim", "paper_claim"]

#: Where a claim comes from: the paper, or our extension of it.
ORIGINS = ("paper", "ours")


@dataclass(frozen=True)
class PaperClaim:
    """A claim the report checks.

    Attributes:
        id: Stable identifier (cite a claim by it and its quote).
        title: A short statement of the claim, for the summary table.
        quote: The paper's sentence or equation, verbatim.
        paper_section: The paper's heading the quote stands under ("Abstract" before
            the first heading).
        origin: ``"paper"``, or ``"ours"`` for an extension of the quoted sentence.
    """

    id: str
    title: str
    quote: str
    paper_section: str
    origin: str = "paper"

    def __post_init__(self) -> None:
        """Validate the origin and the identifier."""
        if self.origin not in ORIGINS:
            raise AnalysisError(f"claim {self.id!r}: origin {self.origin!r}; origins are: "
                                f"{', '.join(ORIGINS)}")
        if not self.id or not all(c.isalnum() or c == "-" for c in self.id):
            raise AnalysisError(f"claim id {self.id!r}: use letters, digits and '-'")


_ABSTRACT = "Abstract"
_INTRO = "Introduction"
_FREE = "Free-Flying Robot: Endpoint Control"
_SIMPLIFY = "Model Simplification"
_MOMENTUM = "Momentum and/or Base Control"
_OPEN = "Effect of Model Simplification on Open-Loop Control"
_BODY = "Effects of Variations in Robot Body Mass"
_PAYLOAD = "Effects of Variations in Payload Mass"
_CLOSED = "Effect of Simplification on Closed-Loop Control"
_ENDPOINT = "Manipulator Endpoint Control Experiment"
_COOP = "Cooperative-Arm Object Control"
_OPS = "Computational Savings"
_CONCLUDE = "Conclusions"

_LIST = (
    PaperClaim(
        "less-than-mass-uncertainty",
        "the simplification's error is below a 1% mass uncertainty's",
        "The error introduced is less than that typically due to uncertainties in mass "
        "distribution (1%).", _ABSTRACT),
    PaperClaim(
        "generalized-jacobian-with-dynamics",
        "the generalized Jacobian, in a computed-torque law that models the dynamics, "
        "tracks as the full-order controller",
        "The Jacobian transpose method, however, does not model the dynamics of the system, "
        "and precise, high-performance control was not attainable.", _INTRO, "ours"),
    PaperClaim(
        "order-of-magnitude-saving",
        "neglecting body accelerations saves an order of magnitude of computation",
        "By neglecting robot body accelerations in the model, a potential saving of an "
        "order of magnitude in computation in the manipulator controller can be realized.",
        _INTRO),
    PaperClaim(
        "full-order-exact",
        "the full-order controller solves the accelerations exactly (T = I)",
        "The augmented Jacobian matrix to solve for the five-system accelerations exactly is",
        _FREE),
    PaperClaim(
        "momentum-objectives-zero",
        "the momentum objectives must be zero only without thrusters",
        "Note that if no external forces or torques are to be applied to the robot via "
        "thrusters, etc., then the momentum change objectives must be zero.", _FREE),
    PaperClaim(
        "augmentation-momentum-cooperative",
        "Jacobian augmentation takes momentum objectives and closed chains",
        "Jacobian augmentation allows additional controls to be specified directly to the "
        "CT controller (i.e., momentum) and is readily adaptable to cooperative-arm "
        "manipulation by expressing closed kinematic chains as velocity constraints.",
        _FREE),
    PaperClaim(
        "constant-body-acceleration",
        "a constant body acceleration (thrusters) is easily included (Eq. 13)",
        "Constant body acceleration, such as that due to rocket (thruster) activity, can be "
        "easily included in the model and is discussed separately in the following "
        "section.", _SIMPLIFY),
    PaperClaim(
        "heavy-body",
        "a heavy body's accelerations are small: the controllers tend to the fixed-base arm",
        "If the robot body's mass and inertia are very large with respect to those of the "
        "manipulator(s) and its payload(s) then they will be small compared to manipulator "
        "endpoint accelerations.", _SIMPLIFY),
    PaperClaim(
        "fixed-base-jacobian",
        "the reduced Jacobian is the fixed-base one; the nonlinear terms are not",
        "The resulting reduced Jacobian matrix is the (original) fixed-base manipulator "
        "Jacobian, however, the nonlinear terms when solving for system accelerations are "
        "not the same.", _SIMPLIFY),
    PaperClaim(
        "body-acceleration-invariant",
        "body accelerations from thrust are invariant to the arms: Eq. 13 includes them "
        "as constants",
        "Momentum control (for stationkeeping and maneuvering) could potentially produce "
        "large robot body accelerations  $\\dot{u}_{1,\\dots,3}$ , but these can be treated "
        "as invariant to manipulator activity, so that the Jacobian equation can include "
        "them as constants.", _MOMENTUM),
    PaperClaim(
        "f-nl-zero",
        "f_NL is zero when the body's angular velocity is accounted for",
        "For the case of manipulators attached to free-flying robots, components of  "
        "$f_{NL}$  are zero if the robot body's angular velocity is accounted for, since "
        "the nonlinear terms are functions of only the state (joint angles, angular rates) "
        "and are independent of the system accelerations  $\\dot{u}_{1,...,n}$ .", _OPEN),
    PaperClaim(
        "rule-of-thumb",
        "a rule of thumb max |T - I| ~ c (m_arms/m_body) reach^b predicts the computed T "
        "within a factor 2",
        "The elements of the matrix **T** are functions of the mass distribution in the "
        "robot and payload.", _OPEN, "ours"),
    PaperClaim(
        "fig1-within-3-percent",
        "T within 3% over a very wide range of body masses (Fig. 1)",
        "The matrix  $\\mathbf{T}$  deviates from unity by no more than 3% with very little "
        "cross coupling for a very wide range of base masses, making this simplified "
        "controller an excellent candidate.", _BODY),
    PaperClaim(
        "eq16",
        "nominal T (Eq. 16)",
        "$$\\mathbf{T} = \\begin{bmatrix} 1.004 & 0.008 \\\\ 0.003 & 1.000 \\end{bmatrix} "
        "\\tag{16}$$", _BODY),
    PaperClaim(
        "fig2-within-1-percent",
        "T within 1% over the payload range (Fig. 2)",
        "The matrix  $\\mathbf{T}$  deviates from unity by less than a percent with very "
        "little cross coupling, making it an excellent candidate.", _PAYLOAD),
    PaperClaim(
        "payload-errors-decrease",
        "errors decrease as the payload mass increases (Fig. 2)",
        "Interestingly enough, as the mass of the payload increases, the errors due to "
        "neglecting robot body accelerations decrease; this is because the manipulator "
        "dynamics become less significant than the interaction of two effectively point "
        "masses—the base and the payload.", _PAYLOAD),
    PaperClaim(
        "cooperative-similar",
        "the cooperative T is as close to I over body masses (as Fig. 1)",
        "These numerical predictions are very similar when the robot is used to perform "
        "cooperative-arm object manipulation.", _PAYLOAD),
    PaperClaim(
        "eq17",
        "cooperative T for a 6.9 kg object (Eq. 17)",
        "$$\\mathbf{T} = \\begin{bmatrix} 1.0005 & 0.0054 \\\\ 0.0015 & 1.0007 "
        "\\end{bmatrix} \\tag{17}$$", _PAYLOAD),
    PaperClaim(
        "small-bandwidth-change",
        "only small changes to bandwidth and little cross coupling (Eqs. 18-20)",
        "Based on the results obtained for the matrix T in the preceding simulations, in "
        "all cases we can expect only small changes to the bandwidth and a small amount of "
        "cross coupling.", _CLOSED),
    PaperClaim(
        "eq16-loop-gain",
        "Eq. 16's cross coupling is about 0.008, its loop gain 1.004 a 0.4% mass error",
        "The cross coupling expected from the simplified controller model, as shown in Eq. "
        "(16) is approximately 0.008, whereas the loop gain is expected to change by 1.004, "
        "an amount equivalent to an error in the mass and inertia estimates of the robot "
        "of roughly the same magnitude: 0.4%.", _ENDPOINT),
    PaperClaim(
        "eq16-small",
        "the nominal T's deviations from I are small (within 1%)",
        "Based on these small deviations from the ideal, we expect to see no difference "
        "when using the simplified controller instead of the full-model controller.",
        _ENDPOINT),
    PaperClaim(
        "fig7-identical",
        "endpoint experiment: simplified and full order indistinguishable (Fig. 7)",
        "The simplified controller performance was almost identical to that of the "
        "full-order controller, as the side-by-side comparison of right endpoint position "
        "errors presented in Fig. 7 show.", _ENDPOINT),
    PaperClaim(
        "fig7-5-mm",
        "endpoint experiment: errors about 5 mm peak to peak (Fig. 7)",
        "For both full-order and simplified controllers, errors are about 5 mm peak to "
        "peak and are due to spring forces in the joints due to wiring and tubing and due "
        "to sensor limitations.", _ENDPOINT),
    PaperClaim(
        "eq17-small",
        "the cooperative T's errors are small against mass uncertainties (within 1%)",
        "Once again, these errors are small compared to friction effects and mass "
        "parameter uncertainties.", _COOP),
    PaperClaim(
        "fig10-identical",
        "cooperative experiment: simplified and full order indistinguishable (Fig. 10)",
        "The simplified object controller performance was almost identical to that of the "
        "full-order object controller, as the side-by-side comparison of object position "
        "error in Fig. 10 shows.", _COOP),
    PaperClaim(
        "fig10-4-10-mm",
        "cooperative experiment: errors about 4 mm (x) and 10 mm (y) peak to peak (Fig. 10)",
        "In both cases the errors visible are about 4 mm peak to peak for x and 10 mm\n\n"
        "peak to peak for y, which is an artifact of the vision sensor that has different "
        "resolutions in the x and y directions.", _COOP),
    PaperClaim(
        "operations-one-arm",
        "operations of the Jacobian solve, one 7-DoF arm: 1794 full, 322 simplified",
        "For example, using the techniques presented here, a three-dimensional robot with "
        "a single seven-degree-of-freedom manipulator arm n=6+7 would require 1794 "
        "operations to solve the full Jacobian matrix equation, and 322 operations to "
        "solve the simplified Jacobian equation.", _OPS),
    PaperClaim(
        "operations-two-arms",
        "operations of the Jacobian solve, two 7-DoF arms: 6132 full, 644 simplified",
        "A three-dimension robot with two seven-degree-of-freedom manipulator arms (n=20) "
        "would require 6132 operations to solve the full Jacobian equation, but only 644 "
        "operations  $[2 \\times (n=7)]$  after the manipulator Jacobian matrix is "
        "decomposed.", _OPS),
    PaperClaim(
        "velocity-terms-cheap",
        "the body-velocity terms add little to the cost (47 of 265 operations)",
        "The forward kinematics and inverse dynamics for a two-dimensional free-flying "
        "robot with two two-link arms can be evaluated in 265 operations; therefore, "
        "including the robot body's angular speed does not add significantly to the cost "
        "of doing CT control.", _OPS),
    PaperClaim(
        "three-dimensional-robots",
        "on 3D two-arm robots too, the simplification costs less than a 1% mass error",
        "The savings in computations offered by neglecting robot body accelerations in "
        "this class of manipulator control system—together with the negligible "
        "performance degradation that this paper has shown—make it a practical technique "
        "for assuring high-performance endpoint control at a more reasonable "
        "computational cost.", _CONCLUDE, "ours"),
)

#: Every claim the report checks, by id, in the paper's order.
CLAIMS: Mapping[str, PaperClaim] = MappingProxyType({c.id: c for c in _LIST})


def paper_claim(claim_id: str) -> PaperClaim:
    """The claim with this id.

    Raises:
        AnalysisError: An unknown id (the message lists the known ones).
    """
    try:
        return CLAIMS[claim_id]
    except KeyError:
        raise AnalysisError(f"unknown claim {claim_id!r}; claims are: "
                            f"{', '.join(CLAIMS)}") from None
