"""Weighted least squares of declared parameters to declared observations, with uncertainty,
correlation and identifiability from the Jacobian, and optional posterior sampling.

The fit works in scaled parameters u = (θ − lower)/(upper − lower) ∈ [0, 1] (scipy
``least_squares``, trust-region reflective, bounds [0, 1]), so that parameters of very different
size (a damping ratio of 0.01, a stiffness of 460 N/m) have comparable steps. Residuals are
r_i = (model_i(θ) − y_i)/σ_i, plus (θ_j − μ_j)/σ_pj for each parameter with a Gaussian prior.

Jacobian
--------
Forward differences in u with a step of 1e-4 of the bounds (backward at the upper bound), the
n columns evaluated together (on Dask when a client is given); the residual at u is reused from
the function call, so a Jacobian costs n evaluations, not n + 1. The step is 1e-4 of the bounds
instead of scipy's default √ε·|θ| because the chain's numbers come from iterative solvers
(eigenvalues, periodic thermal states) whose last digits are not smooth in θ.

Smoothness check: at the solution each column is taken a second time, over the step in the
other direction (twice the step where that would leave the bounds). A smooth model gives two
difference quotients that agree to O(step); a model that is not smooth at the step's scale (a
chaotic one: the mechanisms' slip sequence) gives two unrelated ones. A parameter whose two
columns differ by more than `SMOOTHNESS_TOLERANCE` of the larger is reported *not smooth*
(uncertainty null, with a warning) instead of with the tiny uncertainty that the step's noise
would give it. This costs n evaluations per fit.

Uncertainty and identifiability
-------------------------------
At the solution, with the weighted Jacobian J (in SI units of θ), the covariance is
C = (JᵀJ)⁻¹ (the σ_i are absolute uncertainties); with ``absolute_sigma=False`` it is scaled by
the residual variance s² = Σr²/(m − n) (σ_i then give relative weights only). A parameter is
reported *not constrained* (uncertainty null, not a small fake number) when

- its column norm test fails: moving it across its whole bounds changes the observations by less
  than one standard deviation (‖J_u[:, j]‖ < 1, J_u the Jacobian in scaled units),
- it passes that test but its Jacobian column fails the smoothness check above, or
- it takes part (|v_j| > 0.5) in a singular direction of J_u whose singular value is below 1
  (a combination of parameters that the observations do not fix within the bounds);

with a prior, such a parameter (unless it failed the smoothness check) is reported with the
prior-dominated uncertainty and a warning.
Pairs with |correlation| > 0.95 are reported as trading off.

Offers
------
Calibration       result (`Calibration.document` is the ``calibrate --json`` document)
calibrate         parameters + observations + model -> Calibration
FD_STEP           the scaled finite-difference step
SMOOTHNESS_TOLERANCE   relative disagreement of the two difference quotients that fails the check
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from jitterlab.calibration.model import evaluate_many
from jitterlab.calibration.spec import Observation, Parameter
from jitterlab.errors import InputError

__all__ = ["Calibration", "calibrate", "FD_STEP", "CORRELATION_WARNING", "SMOOTHNESS_TOLERANCE"]

#: Forward-difference step in scaled parameters (fraction of the bounds).
FD_STEP = 1e-4
#: Relative difference ‖J_fwd − J_other‖ / max(‖J_fwd‖, ‖J_other‖) of a parameter's two
#: difference quotients (data rows) above which it is reported not smooth. A smooth model's
#: quotients differ by about the step times the relative curvature over the bounds (1e-4 x a few),
#: a chaotic model's by order 1: 0.5 separates the two with room on both sides.
SMOOTHNESS_TOLERANCE = 0.5
#: |correlation| above which a pair is reported as trading off.
CORRELATION_WARNING = 0.95
#: Fraction of a parameter's Fisher information an observation must supply to be listed as
#: one of the observations that set it.
SET_BY_FRACTION = 0.1


@dataclasses.dataclass(frozen=True)
class Calibration:
    """Result of `calibrate` (all values SI, in each parameter's unit).

    Attributes
    ----------
    parameters : tuple of Parameter
    observations : tuple of Observation
    estimate : ndarray (n,)
    uncertainty : ndarray (n,)          one standard deviation; NaN for a parameter not constrained
    covariance, correlation : ndarray (n, n)   NaN rows/columns for parameters not constrained
    identifiable : ndarray (n,) bool
    predicted_before, predicted_after : ndarray (m,)
    warnings : tuple of str
    set_by : tuple of tuple of str      per parameter, the observations that set it
    n_evaluations : int                 model evaluations in all
    n_jacobians : int
    chi2_before, chi2_after : float     Σ r² over the observations (priors excluded)
    converged : bool
    message : str
    singular_values : ndarray           of the scaled, weighted data Jacobian
    posterior : dict or None            emcee summary (median, std per parameter, acceptance)
    absolute_sigma : bool
    """

    parameters: tuple
    observations: tuple
    estimate: np.ndarray
    uncertainty: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    identifiable: np.ndarray
    predicted_before: np.ndarray
    predicted_after: np.ndarray
    warnings: tuple
    set_by: tuple
    n_evaluations: int
    n_jacobians: int
    chi2_before: float
    chi2_after: float
    converged: bool
    message: str
    singular_values: np.ndarray
    posterior: dict | None = None
    absolute_sigma: bool = True

    @property
    def observed(self) -> np.ndarray:
        return np.array([o.value for o in self.observations])

    @property
    def sigma(self) -> np.ndarray:
        return np.array([o.sigma for o in self.observations])

    @property
    def residuals_before(self) -> np.ndarray:
        """(predicted − observed)/σ at the start."""
        return (self.predicted_before - self.observed) / self.sigma

    @property
    def residuals_after(self) -> np.ndarray:
        """(predicted − observed)/σ at the estimate."""
        return (self.predicted_after - self.observed) / self.sigma

    @property
    def dof(self) -> int:
        return len(self.observations) - int(np.sum(self.identifiable))

    def document(self) -> dict:
        """The ``calibrate --json`` document.

        ``parameters``: ``key``, ``value``, ``uncertainty`` (one standard deviation, null when
        the observations do not constrain it), ``unit`` (SI; "1" dimensionless), and ``start``,
        ``bounds``, ``identifiable``, ``set_by``, ``label``; ``observations``: ``key``, ``value``,
        ``sigma``, ``source``, ``predicted_before``, ``predicted_after``; ``residuals_before`` /
        ``residuals_after``: (predicted − observed)/σ in observation order; ``warnings``;
        ``correlation`` (rows in parameter order), ``chi2_before``, ``chi2_after``, ``dof``,
        ``n_evaluations``, ``n_jacobians``, ``converged``, ``message``, ``posterior``.
        """
        def num(x):
            return None if x is None or not np.isfinite(x) else float(x)

        params = []
        for j, p in enumerate(self.parameters):
            params.append({"key": p.name, "value": float(self.estimate[j]), "uncertainty": num(self.uncertainty[j]),
                           "unit": p.unit, "start": p.start, "bounds": [p.lower, p.upper],
                           "identifiable": bool(self.identifiable[j]), "set_by": list(self.set_by[j]),
                           "label": p.label})
        obs = [{"key": o.key, "value": o.value, "sigma": o.sigma, "source": o.source,
                "predicted_before": float(self.predicted_before[i]), "predicted_after": float(self.predicted_after[i])}
               for i, o in enumerate(self.observations)]
        return {
            "parameters": params,
            "observations": obs,
            "residuals_before": [float(x) for x in self.residuals_before],
            "residuals_after": [float(x) for x in self.residuals_after],
            "warnings": list(self.warnings),
            "correlation": [[num(x) for x in row] for row in self.correlation],
            "chi2_before": self.chi2_before,
            "chi2_after": self.chi2_after,
            "dof": self.dof,
            "absolute_sigma": self.absolute_sigma,
            "n_evaluations": self.n_evaluations,
            "n_jacobians": self.n_jacobians,
            "converged": self.converged,
            "message": self.message,
            "singular_values": [float(s) for s in self.singular_values],
            "posterior": self.posterior,
        }


class _Counter:
    def __init__(self, on_eval):
        self.n = 0
        self.on_eval = on_eval

    def add(self, k, what):
        self.n += k
        if self.on_eval is not None:
            self.on_eval(self.n, what)


def _identifiability(ju: np.ndarray, params: Sequence[Parameter]) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Column-norm and singular-value tests on the scaled data Jacobian (module docstring)."""
    n = ju.shape[1]
    ok = np.ones(n, bool)
    warnings = []
    cn = np.linalg.norm(ju, axis=0)
    for j in range(n):
        if not cn[j] >= 1.0:
            ok[j] = False
            warnings.append(f"{params[j].name}: not constrained by the observations (moving it across its bounds "
                            f"changes them by {cn[j]:.3g} standard deviations in all; column norm test)")
    s = np.linalg.svd(ju, compute_uv=False) if min(ju.shape) else np.zeros(0)
    if ju.shape[0] and n:
        _, s_full, vt = np.linalg.svd(ju, full_matrices=True)
        s_all = np.concatenate([s_full, np.zeros(max(0, n - s_full.size))])
        for k in range(n):
            if s_all[k] < 1.0:
                v = vt[k]
                members = [j for j in range(n) if abs(v[j]) > 0.5]
                newly = [j for j in members if ok[j]]
                if len(members) >= 2 and newly:
                    combo = " and ".join(f"{params[j].name}" for j in members)
                    warnings.append(f"{combo}: only a combination of these is constrained (singular value "
                                    f"{s_all[k]:.3g} < 1 across the bounds); the parameters are not identifiable "
                                    "separately from these observations")
                elif newly:
                    warnings.append(f"{params[newly[0]].name}: not constrained by the observations (it dominates a "
                                    f"direction of singular value {s_all[k]:.3g} < 1 across the bounds)")
                for j in newly:
                    ok[j] = False
    return ok, warnings, s


def calibrate(parameters: Sequence[Parameter], observations: Sequence[Observation], model: Callable, *,
              client=None, absolute_sigma: bool = True, mcmc_steps: int = 0, mcmc_walkers: int | None = None,
              seed: int = 0, on_eval: Callable[[int, str], None] | None = None, max_nfev: int = 60,
              xtol: float = 1e-8, ftol: float = 1e-8, gtol: float = 1e-8) -> Calibration:
    """Fit `parameters` so that ``model(θ)`` matches `observations`.

    Parameters
    ----------
    parameters : sequence of Parameter
    observations : sequence of Observation
    model : callable
        ``model(θ) -> ndarray (m,)``, θ in SI in parameter order, one output per observation
        (a `jitterlab.calibration.model.ChainModel` or any picklable callable).
    client : distributed.Client, optional
        Evaluate the Jacobian's columns (and emcee's walkers) as Dask tasks.
    absolute_sigma : bool
        True: the σ are absolute uncertainties. False: scale the covariance by the residual
        variance (σ as relative weights).
    mcmc_steps : int
        With > 0, sample the posterior with emcee (flat within the bounds × the priors × the
        Gaussian likelihood) for this many steps after the least-squares fit.
    mcmc_walkers : int, optional
        Default max(2 n + 2, 8).
    seed : int
        Seed of the walkers' start and moves.
    on_eval : callable, optional
        Progress: ``on_eval(n_evaluations, what)``.
    max_nfev : int
        Bound on least-squares iterations (function evaluations of scipy, each followed by one
        Jacobian when the step is accepted).

    Returns
    -------
    Calibration
    """
    from scipy.optimize import least_squares

    params = list(parameters)
    obs = list(observations)
    n, m = len(params), len(obs)
    if n == 0 or m == 0:
        raise InputError("calibrate: expected at least one parameter and one observation")
    y = np.array([o.value for o in obs])
    sig = np.array([o.sigma for o in obs])
    lo = np.array([p.lower for p in params])
    span = np.array([p.span for p in params])
    has_prior = np.array([p.prior_sigma is not None for p in params])
    pm = np.array([p.prior_mean if p.prior_mean is not None else 0.0 for p in params])
    ps = np.array([p.prior_sigma if p.prior_sigma is not None else 1.0 for p in params])
    count = _Counter(on_eval)
    cache: dict[bytes, np.ndarray] = {}

    def theta(u):
        return lo + np.clip(u, 0.0, 1.0) * span

    def predict_many(us, what):
        keys = [np.asarray(u, float).tobytes() for u in us]
        todo = [u for u, k in zip(us, keys) if k not in cache]
        if todo:
            outs = evaluate_many(model, [theta(u) for u in todo], client=client)
            for u, f in zip(todo, outs):
                f = np.asarray(f, float)
                if f.shape != (m,) or not np.all(np.isfinite(f)):
                    at = ", ".join(f"{p.name} = {v:.6g}" for p, v in zip(params, theta(u)))
                    raise InputError(f"model evaluation at {at}: expected {m} finite numbers, got {f!r}")
                cache[np.asarray(u, float).tobytes()] = f
            count.add(len(todo), what)
        return [cache[k] for k in keys]

    def resid_from(u, f):
        r = (f - y) / sig
        if has_prior.any():
            th = theta(u)
            r = np.concatenate([r, ((th - pm) / ps)[has_prior]])
        return r

    def fun(u):
        return resid_from(u, predict_many([u], "residual")[0])

    n_jac = [0]

    def forward_steps(u):
        return np.where(u + FD_STEP <= 1.0, FD_STEP, -FD_STEP)

    def columns(u, steps, what):
        f0 = predict_many([u], "residual")[0]
        pts = []
        for j in range(n):
            uj = u.copy()
            uj[j] += steps[j]
            pts.append(uj)
        fs = predict_many(pts, what)
        r0 = resid_from(u, f0)
        cols = [(resid_from(p, f) - r0) / steps[j] for j, (p, f) in enumerate(zip(pts, fs))]
        return np.column_stack(cols)

    def jac(u):
        u = np.asarray(u, float)
        n_jac[0] += 1
        return columns(u, forward_steps(u), "jacobian")

    u0 = np.array([p.to_scaled(p.start) for p in params])
    f_start = predict_many([u0], "start")[0]
    res = least_squares(fun, u0, jac=jac, bounds=(np.zeros(n), np.ones(n)), method="trf", x_scale="jac",
                        xtol=xtol, ftol=ftol, gtol=gtol, max_nfev=max_nfev)
    u_hat = np.clip(res.x, 0.0, 1.0)
    f_hat = predict_many([u_hat], "residual")[0]
    ju_full = jac(u_hat)                       # residual rows incl. priors, scaled units
    ju = ju_full[:m]                           # data rows
    ok, warnings, svals = _identifiability(ju, params)
    fwd = forward_steps(u_hat)
    other = np.where((u_hat - fwd >= 0.0) & (u_hat - fwd <= 1.0), -fwd, 2.0 * fwd)
    ju_other = columns(u_hat, other, "smoothness check")[:m]
    rough = np.zeros(n, bool)
    for j in range(n):
        big = max(np.linalg.norm(ju[:, j]), np.linalg.norm(ju_other[:, j]))
        diff = np.linalg.norm(ju[:, j] - ju_other[:, j])
        if ok[j] and big > 0 and diff > SMOOTHNESS_TOLERANCE * big:   # an unconstrained one is reported so
            rough[j] = True
            ok[j] = False
            warnings.append(f"{params[j].name}: the observations are not a smooth function of it at the "
                            f"finite-difference step: the difference quotients over {fwd[j]:+.0e} and "
                            f"{other[j]:+.0e} of its bounds differ by {diff / big:.0%} of the larger; no "
                            "uncertainty is given and the estimate is not a fit")
    jt = ju_full / span[None, :]               # per SI unit of θ
    r_data = (f_hat - y) / sig
    chi2 = float(r_data @ r_data)
    # prior-constrained parameters keep a (prior-dominated) uncertainty
    use = (ok | has_prior) & ~rough
    for j in np.flatnonzero(~ok & has_prior & ~rough):
        warnings.append(f"{params[j].name}: its uncertainty comes from its prior, not from the observations")
    cov = np.full((n, n), np.nan)
    if use.any():
        sub = jt[:, use]
        try:
            c = np.linalg.inv(sub.T @ sub)
        except np.linalg.LinAlgError:
            c = np.linalg.pinv(sub.T @ sub)
        if not absolute_sigma:
            dof = m - int(ok.sum())
            if dof <= 0:
                warnings.append("no residual degrees of freedom: the covariance cannot be scaled by the residual "
                                "variance; reported with the σ as given")
            else:
                c = c * (chi2 / dof)
        idx = np.flatnonzero(use)
        cov[np.ix_(idx, idx)] = c
    unc = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(unc, unc)
    for a in range(n):
        for b in range(a + 1, n):
            if np.isfinite(corr[a, b]) and abs(corr[a, b]) > CORRELATION_WARNING:
                warnings.append(f"{params[a].name} and {params[b].name} trade off (correlation {corr[a, b]:+.3f}): "
                                "the observations fix mainly a combination of the two")
    for j, p in enumerate(params):
        if ok[j] and (u_hat[j] <= 1e-9 or u_hat[j] >= 1 - 1e-9):
            warnings.append(f"{p.name}: the estimate is at its {'lower' if u_hat[j] < 0.5 else 'upper'} bound; "
                            "its uncertainty is a linearisation there and the bounds may be too narrow")
    set_by = []
    for j in range(n):
        if not ok[j]:
            set_by.append(())
            continue
        info = ju[:, j] ** 2
        tot = info.sum()
        order = np.argsort(-info)
        set_by.append(tuple(obs[i].key for i in order if tot > 0 and info[i] >= SET_BY_FRACTION * tot))
    if not res.success:
        warnings.append(f"least squares stopped without converging: {res.message}")
    posterior = None
    if mcmc_steps:
        posterior = _sample(model, params, y, sig, u_hat, cov, span, lo, has_prior, pm, ps, mcmc_steps,
                            mcmc_walkers, seed, client, count)
    r_start = (f_start - y) / sig
    return Calibration(
        parameters=tuple(params), observations=tuple(obs), estimate=theta(u_hat), uncertainty=unc,
        covariance=cov, correlation=corr, identifiable=ok, predicted_before=f_start, predicted_after=f_hat,
        warnings=tuple(warnings), set_by=tuple(set_by), n_evaluations=count.n, n_jacobians=n_jac[0],
        chi2_before=float(r_start @ r_start), chi2_after=chi2, converged=bool(res.success), message=str(res.message),
        singular_values=svals, posterior=posterior, absolute_sigma=absolute_sigma)


@dataclasses.dataclass(frozen=True)
class _LogPosterior:
    """log p(u | y) up to a constant, in scaled parameters (picklable for Dask)."""

    model: Callable
    y: np.ndarray
    sig: np.ndarray
    lo: np.ndarray
    span: np.ndarray
    has_prior: np.ndarray
    pm: np.ndarray
    ps: np.ndarray

    def __call__(self, u):
        u = np.asarray(u, float)
        if np.any(u < 0) or np.any(u > 1):
            return -np.inf
        th = self.lo + u * self.span
        r = (np.asarray(self.model(th), float) - self.y) / self.sig
        lp = -0.5 * float(r @ r)
        if self.has_prior.any():
            q = ((th - self.pm) / self.ps)[self.has_prior]
            lp -= 0.5 * float(q @ q)
        return lp if np.isfinite(lp) else -np.inf


class _ClientPool:
    """The ``map`` emcee needs, on a Dask client."""

    def __init__(self, client):
        self.client = client

    def map(self, fn, iterable):
        items = list(iterable)
        futs = self.client.map(fn, items, pure=False)
        try:
            return self.client.gather(futs)
        finally:
            for f in futs:
                f.release()


def _sample(model, params, y, sig, u_hat, cov, span, lo, has_prior, pm, ps, steps, walkers, seed, client, count):
    try:
        import emcee
    except ImportError:
        raise InputError("--mcmc: posterior sampling needs the emcee package (pip install emcee)") from None
    n = len(params)
    nw = int(walkers or max(2 * n + 2, 8))
    if nw < 2 * n:
        raise InputError(f"--mcmc-walkers: expected at least {2 * n} (twice the parameters), got {nw}")
    rng = np.random.default_rng(seed)
    sd_u = np.where(np.isfinite(np.diag(cov)), np.sqrt(np.abs(np.diag(cov))) / span, 0.1)
    sd_u = np.clip(np.nan_to_num(sd_u, nan=0.1), 1e-6, 0.2)
    p0 = np.clip(u_hat[None, :] + sd_u[None, :] * rng.standard_normal((nw, n)), 1e-9, 1 - 1e-9)
    logp = _LogPosterior(model, y, sig, lo, span, has_prior, pm, ps)
    pool = _ClientPool(client) if client is not None else None
    sampler = emcee.EnsembleSampler(nw, n, logp, pool=pool)
    sampler.random_state = np.random.RandomState(int(seed) % 2**32).get_state()
    sampler.run_mcmc(p0, int(steps), progress=False)
    count.add(nw * int(steps), "mcmc")
    burn = int(steps) // 2
    chain = sampler.get_chain(discard=burn, flat=True)
    th = lo[None, :] + chain * span[None, :]
    return {"walkers": nw, "steps": int(steps), "burn_in": burn,
            "acceptance_fraction": float(np.mean(sampler.acceptance_fraction)),
            "median": [float(x) for x in np.median(th, axis=0)],
            "std": [float(x) for x in np.std(th, axis=0, ddof=1)],
            "p05": [float(x) for x in np.percentile(th, 5, axis=0)],
            "p95": [float(x) for x in np.percentile(th, 95, axis=0)]}
