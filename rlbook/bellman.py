"""The Bellman optimality backup (15.6), greedy policies (15.12)/(15.18) and a posteriori error bounds."""

from __future__ import annotations

import numpy as np

from ._backups import Backups
from .evaluation import _check_J
from .mdp import MDP

__all__ = ["bellman_backup", "greedy_policy", "bellman_error_bound", "TIE_TOL"]

#: Two Q-values count as tied when they differ by at most ``TIE_TOL * max(1, |min Q|)``.
TIE_TOL = 1e-9


def bellman_backup(mdp: MDP, J, *, engine: str = "auto") -> np.ndarray:
    """(TJ)(i) = min_{u in U(i)} sum_j P^u(i, j) (g-bar(i, u, j) + alpha J(j)): the Bellman optimality backup, eq. (15.6).

    One sparse matrix-vector product with the action-major matrix ``mdp.P``, then a minimum over the actions.
    ``engine``: ``"numpy"`` (SciPy's sparse product), ``"numba"`` (compiled, parallel over states) or ``"auto"`` (numba
    for models of 20,000 state-action pairs or more, when installed); both engines give the same bits.
    """
    J = _check_J(mdp, J)
    return Backups(mdp, engine).backup(J)


def greedy_policy(Q, *, available=None, tol: float = TIE_TOL) -> np.ndarray:
    """A deterministic policy that is greedy for Q: mu(i) attains min_u Q(i, u), eqs. (15.12) and (15.18).

    Ties are broken deterministically: every action whose Q-value is within ``tol * max(1, |min_u Q(i, u)|)`` of the
    minimum counts as tied, and the lowest action index among them is chosen, so figures reproduce on every machine.
    Where every Q-value of a state is infinite (an SSP state no policy gets out of yet), the lowest action in U(i) is
    chosen; pass ``available`` (the MDP's ``available`` mask) for that, otherwise unavailable actions are recognised by
    their ``+inf`` Q-values only.
    """
    Q = np.asarray(Q, dtype=float)
    if Q.ndim != 2:
        raise ValueError(f"Q must be a 2-D array of shape (n, m); got shape {Q.shape}")
    if not tol >= 0:
        raise ValueError(f"tol must be non-negative; got {tol}")
    if available is None:
        available = ~np.isposinf(Q)
        available[~available.any(axis=1)] = True
    else:
        available = np.asarray(available, dtype=bool)
        if available.shape != Q.shape:
            raise ValueError(f"available must have the shape of Q {Q.shape}; got {available.shape}")
    Qa = np.where(available, Q, np.inf)
    qmin = Qa.min(axis=1, keepdims=True)
    with np.errstate(invalid="ignore"):
        tied = available & (Qa <= qmin + tol * np.maximum(1.0, np.abs(qmin)))
    stuck = ~np.isfinite(qmin[:, 0])
    tied[stuck] = available[stuck]
    return np.argmax(tied, axis=1).astype(np.intp)


def bellman_error_bound(mdp: MDP, J) -> float:
    """A certified bound on ||J - J*||_inf for a discounted problem: ||TJ - J||_inf / (1 - alpha).

    Follows from the contraction property of the operator T of eq. (15.6): ||J - J*|| <= ||J - TJ|| + alpha ||J - J*||.
    For alpha = 1 no such bound exists in general and ``inf`` is returned.
    """
    if mdp.alpha >= 1.0:
        return float("inf")
    J = _check_J(mdp, J)
    return float(np.max(np.abs(bellman_backup(mdp, J) - J)) / (1.0 - mdp.alpha))


def greedy_from_J(mdp: MDP, J, *, engine: str = "auto") -> np.ndarray:
    """The greedy policy (15.12) for a value function J: greedy for the Q-values (15.14) that J induces, with the tie
    rule of :func:`greedy_policy`."""
    return Backups(mdp, engine).greedy_policy(_check_J(mdp, J), TIE_TOL)
