"""How redundancy and prior knowledge enter the identification: :class:`Formulation`.

Kinds (:data:`KINDS`):

``full``
    Every free parameter of the layout is a variable. Rank deficient on purpose (paper eq. 35):
    the redundant directions are not determined by the data.
``reduced``
    Only the identifiable parameters of the redundancy analysis
    (:func:`optcal.analysis.numeric.identifiability` on the calibration poses) are variables; the
    redundant ones are held at 0 (paper's "non-redundant model", eq. 39-42). The kept values are
    then the identifiable combinations (e.g. ``d3~ = d2 + d3``).
``constrained``
    Every free parameter is a variable, with linear equality constraints ``C dp = 0``: by default
    one row per redundant parameter of the analysis (``dp_d = 0``), which gives the same solution
    as ``reduced``; or the user's ``constraints`` matrix ``(k, n)`` (internal units). On a
    campaign (:class:`optcal.measures.problem.CampaignProblem`) the variables are the robot's own
    errors (every one) and the identifiable frame and nuisance entries; the default rows hold the
    robot errors the campaign's gauges leave free.
``regularized``
    Every free parameter, objective ``1/2 ||r||^2 + 1/2 lam ||S dp||^2`` (Tikhonov). ``S`` is
    diagonal, default 1 for length parameters and ``L`` (characteristic length) for angle
    parameters so that ``S dp`` is in length units, and **0 for the base/tool frame parameters**
    (nuisance parameters: a measurement frame is unknown a priori, it is never pulled towards
    the file's frame unless ``scaling`` names it); ``lam`` is a number, or ``'gcv'`` /
    ``'lcurve'`` to have :func:`optcal.problem.lambda_choice.choose_lambda` pick it.
``bounded``
    Every free parameter with box bounds ``|dp_k| <= b_k`` (``bounds``: one number for all the
    robot's error parameters, in the file's units of each parameter, the base/tool frames left
    free; or ``{name: bound}``, which may bound a frame parameter explicitly), optionally with
    ``lam`` as for ``regularized``.

On any kind, ``loss`` (``'linear'``, ``'huber'``, ``'cauchy'``) with ``loss_scale`` (robot length
unit, on the whitened residual norm of one pose) selects a robust loss solved by iteratively
reweighted least squares (:func:`optcal.problem.robust.irls_weights`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ProblemError

KINDS = ("full", "reduced", "constrained", "regularized", "bounded")
LOSSES = ("linear", "huber", "cauchy")
LAMBDA_METHODS = ("gcv", "lcurve")


@dataclass(frozen=True, eq=False)
class Formulation:
    """A formulation of the identification problem (see the module docstring).

    Attributes
    ----------
    kind : {'full', 'reduced', 'constrained', 'regularized', 'bounded'}
    lam : float or {'gcv', 'lcurve'} or None
        Tikhonov weight (``regularized``: required; ``bounded``: optional; others: must be None).
    scaling : None, mapping or array_like
        Diagonal of ``S``: None = default (1 for lengths, ``L`` for angles, 0 for base/tool
        frame parameters); a mapping ``{name: s}`` overriding entries of the default; or an
        array ``(n,)``.
    bounds : None, float or mapping
        ``bounded`` only: one bound (file units of each parameter) on every joint parameter
        (frames free), or ``{name: bound}``; parameters missing from a mapping are unbounded.
    constraints : None or array_like, shape ``(k, n)``
        ``constrained`` only: user constraints ``C dp = 0`` (internal units); None = hold the
        redundant parameters of the analysis at 0.
    loss : {'linear', 'huber', 'cauchy'}
    loss_scale : float
        Robust-loss scale ``c`` (robot length unit), > 0.
    rtol : float or None
        Rank tolerance of the redundancy analysis (None: the analysis default).
    keep : tuple of str or None
        Parameters the redundancy analysis keeps first when a choice exists (its ``prefer``,
        :func:`optcal.analysis.numeric.identifiability`); None: the default preference (frames,
        then joints from the last to the first).
    """

    kind: str = "reduced"
    lam: float | str | None = None
    scaling: object = None
    bounds: object = None
    constraints: object = None
    loss: str = "linear"
    loss_scale: float = 1.0
    rtol: float | None = None
    keep: tuple | None = None

    def __post_init__(self):
        kind = self.kind
        if self.keep is not None:
            if isinstance(self.keep, str) or not all(isinstance(n, str) for n in self.keep):
                raise ProblemError(f"formulation {kind}, field 'keep': expected a list of parameter "
                                   f"names, got {self.keep!r}")
            object.__setattr__(self, "keep", tuple(self.keep))
        if kind not in KINDS:
            raise ProblemError(f"formulation {kind!r}: expected one of {', '.join(KINDS)}")
        if self.loss not in LOSSES:
            raise ProblemError(f"formulation {kind}, field 'loss': expected one of "
                               f"{', '.join(LOSSES)}, got {self.loss!r}")
        if not (np.isfinite(self.loss_scale) and self.loss_scale > 0):
            raise ProblemError(f"formulation {kind}, field 'loss_scale': expected a positive number, "
                               f"got {self.loss_scale!r}")
        lam = self.lam
        if kind == "regularized" and lam is None:
            raise ProblemError("formulation regularized, field 'lambda': required (a number >= 0, "
                               "'gcv' or 'lcurve')")
        if lam is not None:
            if kind not in ("regularized", "bounded"):
                raise ProblemError(f"formulation {kind}, field 'lambda': only regularized and "
                                   f"bounded take a lambda")
            if isinstance(lam, str):
                if lam not in LAMBDA_METHODS:
                    raise ProblemError(f"formulation {kind}, field 'lambda': expected a number, "
                                       f"'gcv' or 'lcurve', got {lam!r}")
            elif not (np.isfinite(float(lam)) and float(lam) >= 0):
                raise ProblemError(f"formulation {kind}, field 'lambda': expected a finite number "
                                   f">= 0, got {lam!r}")
        if self.bounds is not None and kind != "bounded":
            raise ProblemError(f"formulation {kind}, field 'bounds': only the bounded formulation "
                               f"takes bounds")
        if kind == "bounded" and self.bounds is None:
            raise ProblemError("formulation bounded, field 'bounds': required (one bound or "
                               "{name: bound})")
        if self.constraints is not None and kind != "constrained":
            raise ProblemError(f"formulation {kind}, field 'constraints': only the constrained "
                               f"formulation takes constraints")

    @property
    def lambda_method(self) -> str | None:
        """'gcv' / 'lcurve' when lambda is to be chosen, else None."""
        return self.lam if isinstance(self.lam, str) else None

    @property
    def is_robust(self) -> bool:
        return self.loss != "linear"

    def describe(self) -> str:
        """Short label, e.g. ``'regularized(lam=1e-06)'``."""
        extra = []
        if self.lam is not None:
            extra.append(f"lam={self.lam}")
        if self.bounds is not None:
            extra.append("bounds")
        if self.is_robust:
            extra.append(f"{self.loss}({self.loss_scale:g})")
        return self.kind + (f"({', '.join(extra)})" if extra else "")
