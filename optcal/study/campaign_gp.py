"""A model error correlated in joint space for campaign calibrations (issue 21 item 2; coverage study).

The rigid model's error at a tool point is modelled as a Gaussian process in the joint angles,
independent per axis (Kennedy & O'Hagan, "Bayesian calibration of computer models", JRSS B 63,
2001; Rasmussen & Williams, "Gaussian Processes for Machine Learning", 2006, chapter 2):

    ``f(q) ~ GP(0, tau^2 exp(-|q - q'|^2 / (2 ell^2)) I_3)``

(``|q - q'|`` in radians over all joints). It shows in a calibration's pivot residuals as a
correlation between rows of nearby configurations (MUKCa: 0.1-0.5 between nearest configurations,
docs/uncertainty.md), which independent noise does not have. ``(phi^2, tau^2, ell)`` (``phi^2``:
the variance factor of the rows' stated noise) are estimated by restricted maximum likelihood
(REML, Patterson & Thompson 1971) from the training campaign's residuals alone (kept when a 5 %
likelihood-ratio test rejects independent noise alone, :data:`LR_CRITICAL`): with ``N`` an
orthonormal basis of the residual space of the linearized fit (``N^T J = 0``),

    ``N^T v ~ N(0, N^T (phi^2 I + tau^2 K_ell) N)``

(whitened rows ``v``; ``K_ell`` the kernel on the pivot rows, zero on the others). A held-out
socket's deviations from their centroid, ``e = A (eps_s - J_s G eps_t)`` (``A`` the centring,
``G`` the linearized estimator, ``eps = v - f`` the rows' errors), then have

    ``Cov(e) = A [Sigma_s + K_ss + J_s G (Sigma_t + K_tt) G^T J_s^T - J_s G K_ts - K_st G^T J_s^T] A^T``

exactly, under the model: the parameters' error now holds the model error the fit absorbed
(``G K_tt G^T``), and the held-out rows their own (``K_ss``), correlated with the training rows'
through ``K_ts`` when their configurations are near.
"""
from __future__ import annotations

import math

import numpy as np

ELL_MIN = 0.05
"""Smallest length scale ``ell`` (radians) the likelihood is maximized over; the largest is the
training rows' joint-space diameter (a longer one is a trend the data cannot tell from a constant)."""


LR_CRITICAL = 5.991464547107979
"""The process is kept when twice its log-likelihood gain over independent noise exceeds this,
``chi2_2(0.95)`` (``scipy.stats.chi2.ppf(0.95, 2)``: two more parameters, a 5 % likelihood-ratio
test)."""


def sq_distances(Qa, Qb) -> np.ndarray:
    """``|q_a - q_b|^2`` ``(len(Qa), len(Qb))``: squared joint-space distances (radians^2)."""
    return np.sum((Qa[:, None, :] - Qb[None, :, :]) ** 2, axis=2)


def _kernel(Qa, Qb, ell: float) -> np.ndarray:
    return np.exp(-0.5 * sq_distances(Qa, Qb) / ell ** 2)


def training_rows(problem, x) -> tuple:
    """``(v (n,), Jc (n, n_x), Q (p, N), rows (p, 3) int, w (p, 3))`` of a campaign problem at ``x``:
    the whitened residual rows and their column-scaled Jacobian (rows with weight 0 left out), the
    joints of the fully seen pivot observations, the indices of their 3 rows in ``v`` and their
    whitening weights (1 / stated sigma)."""
    c = np.asarray(problem.column_scales, dtype=float)
    blocks = problem.campaign.blocks
    vs, Js, Qs, idx, ws = [], [], [], [], []
    n = 0
    for lo, hi, r, J in problem.data_blocks(x):
        b = problem.block_of_rows(lo)
        blk = blocks[b]
        a0 = problem.block_row_start(b)
        w = blk.weights.reshape(-1)[lo - a0: hi - a0]
        keep = w > 0
        if blk.type.name == "pivot":
            obs = w.reshape(-1, 3)
            full = np.all(obs > 0, axis=1)
            keep = np.repeat(full, 3)
            first = (lo - a0) // 3
            Qs.append(blk.Q[first: first + len(obs)][full])
            idx.append(n + np.arange(3 * int(full.sum())).reshape(-1, 3))
            ws.append(obs[full])
        vs.append(np.asarray(r)[keep])
        Js.append((np.asarray(J) * c[None, :])[keep])
        n += int(keep.sum())
    cat = (lambda a, shape: np.concatenate(a) if a else np.zeros(shape))
    return (np.concatenate(vs), np.concatenate(Js), cat(Qs, (0, 0)), cat(idx, (0, 3)).astype(int),
            cat(ws, (0, 3)))


def _embedded(K, rows, w, n) -> np.ndarray:
    """The pivot rows' kernel ``K`` ``(p, p)`` as a whitened ``(n, n)`` row covariance (per axis)."""
    out = np.zeros((n, n))
    for k in range(3):
        i = rows[:, k]
        out[np.ix_(i, i)] = K * np.outer(w[:, k], w[:, k])
    return out


def fit_hyperparameters(v, Jc, Q, rows, w) -> dict:
    """The process' hyper-parameters by REML (module docstring).

    Parameters
    ----------
    v : ndarray, shape ``(n,)``
        Whitened residual rows of the training fit.
    Jc : ndarray, shape ``(n, n_x)``
        Their column-scaled Jacobian.
    Q : ndarray, shape ``(p, N)``
        Joints of the pivot observations.
    rows : ndarray of int, shape ``(p, 3)``
        Their rows in ``v``.
    w : ndarray, shape ``(p, 3)``
        Their whitening weights.

    Returns
    -------
    dict
        ``{phi2, tau2, ell, loglik}``: the noise's variance factor, the process' variance (length
        unit squared) and length scale (radians; ``inf`` without a process), the restricted
        log-likelihood; ``tau2 = 0`` when independent noise is not rejected (:data:`LR_CRITICAL`)
        or there are too few rows.
    """
    from scipy.optimize import minimize

    n = len(v)
    U, s, _ = np.linalg.svd(Jc, full_matrices=True)
    rank = int(np.sum(s > 1e-10 * s[0])) if s.size else 0
    N = U[:, rank:]
    y = N.T @ v
    m = N.shape[1]
    base = float(y @ y) / max(m, 1)
    if len(Q) < 2 or m < 3:
        return {"phi2": base, "tau2": 0.0, "ell": math.inf, "loglik": math.nan}
    NN = np.eye(m)  # N^T N: the noise term
    scale_w = float(np.mean(w) ** 2)
    ell_max = float(np.sqrt(np.max(sq_distances(Q, Q))))

    def nll(t):
        phi2, tau2, ell = math.exp(t[0]), math.exp(t[1]), math.exp(t[2])
        if not ELL_MIN <= ell <= ell_max:
            return 1e300
        S = phi2 * NN + tau2 * (N.T @ _embedded(_kernel(Q, Q, ell), rows, w, n) @ N)
        try:
            L = np.linalg.cholesky(S)
        except np.linalg.LinAlgError:
            return 1e300
        z = np.linalg.solve(L, y)
        return float(np.sum(np.log(np.diag(L))) + 0.5 * z @ z)

    starts = [(math.log(base), math.log(f * base / scale_w), math.log(ell)) for f in (0.1, 1.0) for ell in (0.3, 1.0, 3.0)]
    best = min((minimize(nll, np.array(t0), method="Nelder-Mead", options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 600})
                for t0 in starts), key=lambda r: r.fun)
    noise_only = 0.5 * m * (math.log(base) + 1.0)
    if 2.0 * (noise_only - best.fun) <= LR_CRITICAL:  # independent noise alone is not rejected: no model error
        return {"phi2": base, "tau2": 0.0, "ell": math.inf, "loglik": -noise_only}
    phi2, tau2, ell = (math.exp(t) for t in best.x)
    return {"phi2": phi2, "tau2": tau2, "ell": ell, "loglik": -float(best.fun)}


class CorrelatedModelError:
    """The fitted process of a training campaign and the deviation covariance it predicts.

    Parameters
    ----------
    problem : CampaignProblem
    result : CampaignResult
        Its least-squares fit (its ``uncertainty`` gives the determined directions).
    """

    def __init__(self, problem, result):
        v, Jc, Q, rows, w = training_rows(problem, result.x)
        self.hyper = fit_hyperparameters(v, Jc, Q, rows, w)
        unc = result.uncertainty
        T, inv = unc.basis, unc.inverse_hessian
        c = np.asarray(problem.column_scales, dtype=float)
        robot = np.flatnonzero(problem.kept < problem.layout.n)  # the predictor's variables, in order
        self.G = (c[:, None] * (T @ (inv[:, None] * (T.T @ Jc.T))))[robot]  # (n_robot, n) whitened rows -> x
        self.Q, self.rows, self.w, self.n = Q, rows, w, len(v)
        self.param_cov = self.parameter_covariance()

    def training_covariance(self) -> np.ndarray:
        """``Sigma_t + K_tt`` ``(n, n)``: the whitened training rows' error covariance under the model."""
        h, n = self.hyper, self.n
        K_tt = _embedded(_kernel(self.Q, self.Q, h["ell"]), self.rows, self.w, n) if h["tau2"] > 0 else 0.0
        return h["phi2"] * np.eye(n) + h["tau2"] * K_tt

    def parameter_covariance(self) -> np.ndarray:
        """``G (Sigma_t + K_tt) G^T`` ``(n_robot, n_robot)``: the robot errors' covariance, the model
        error the fit absorbed included."""
        return self.G @ self.training_covariance() @ self.G.T

    @property
    def tau(self) -> float:
        """The process' standard deviation per axis (length unit)."""
        return math.sqrt(self.hyper["tau2"])

    def deviation_covariance(self, Jp, Q, sigma_stated: float) -> np.ndarray:
        """``(K, 3, 3)`` covariance of a held-out socket's deviations (module docstring): ``Jp``
        ``(K, 3, n_robot)`` the tool point's Jacobian at its joints ``Q`` ``(K, N)``, its rows'
        stated noise ``sigma_stated`` (scaled by ``phi^2``)."""
        h = self.hyper
        K = len(Q)
        A = np.eye(K) - 1.0 / K
        Jd = np.einsum("ij,jab->iab", A, Jp)  # centred Jacobian (K, 3, n_robot)
        out = np.einsum("kia,ab,kjb->kij", Jd, self.param_cov, Jd)
        noise = h["phi2"] * sigma_stated ** 2
        out = out + (1.0 - 1.0 / K) * noise * np.eye(3)[None]
        if h["tau2"] > 0:
            Kss = _kernel(Q, Q, h["ell"])
            out = out + h["tau2"] * np.diag(A @ Kss @ A)[:, None, None] * np.eye(3)[None]
            kst = _kernel(Q, self.Q, h["ell"])  # (K, p)
            JG = np.einsum("kia,an->kin", Jd, self.G)  # (K, 3, n): J_s G, the same for every axis
            for ax in range(3):  # - J_s G K_ts - K_st G^T J_s^T, per axis of the process
                Kts = np.zeros((self.n, K))
                Kts[self.rows[:, ax]] = (kst * self.w[None, :, ax]).T
                M = JG @ Kts  # (K, 3, K): J_s G K_ts, columns = held-out rows
                cross = np.einsum("kil,lj->kij", M, A)[np.arange(K), :, np.arange(K)]  # (K, 3): row k, axis ax of f
                out[:, :, ax] -= h["tau2"] * cross
                out[:, ax, :] -= h["tau2"] * cross
        return 0.5 * (out + out.transpose(0, 2, 1))
