"""What a fit returns: coefficients, accuracy per channel and per load/camber group, solver
status, and approximate confidence intervals from the Jacobian at the solution."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from camber.symbolic.parameters import html_table

__all__ = ["StageResult", "FitResult", "confidence_intervals", "confidence_intervals_gram", "group_errors"]


def confidence_intervals(J: np.ndarray, r: np.ndarray, level_z: float = 1.96) -> np.ndarray:
    """Half-widths of approximate 95 % intervals: z sqrt(diag(s^2 (J^T J)^-1)), s^2 = SSR/(N - n)."""
    n_pts, n = J.shape
    dof = max(n_pts - n, 1)
    s2 = float(r @ r) / dof
    norms = np.linalg.norm(J, axis=0)
    ok = norms > 0
    out = np.full(n, np.inf)           # a coefficient the residual does not depend on is not determined
    if not ok.any():
        return out
    A = J[:, ok] / norms[ok]           # unit columns: the pseudo-inverse then treats every coefficient alike
    try:
        cov = np.linalg.pinv(A.T @ A, rcond=1e-12) * s2
    except np.linalg.LinAlgError:  # pragma: no cover
        return np.full(n, np.nan)
    out[ok] = level_z * np.sqrt(np.maximum(np.diag(cov), 0.0)) / norms[ok]
    return out


def confidence_intervals_gram(G: np.ndarray, ssr: float, n_points: int, level_z: float = 1.96) -> np.ndarray:
    """:func:`confidence_intervals` from the Gram matrix G = J^T J (n, n) and the sum of squared
    residuals ``ssr``: the same numbers without another pass over the N x n Jacobian."""
    G = np.asarray(G, float)
    n = G.shape[0]
    s2 = float(ssr) / max(n_points - n, 1)
    norms = np.sqrt(np.maximum(np.diag(G), 0.0))
    ok = norms > 0
    out = np.full(n, np.inf)
    if not ok.any():
        return out
    A = G[np.ix_(ok, ok)] / np.outer(norms[ok], norms[ok])
    cov = np.linalg.pinv(A, rcond=1e-12) * s2
    out[ok] = level_z * np.sqrt(np.maximum(np.diag(cov), 0.0)) / norms[ok]
    return out


def group_errors(inputs: dict, residual: np.ndarray, fz_step: float, camber_step: float = np.radians(0.5)):
    """RMSE of ``residual`` per (load, camber) group: list of dicts with Fz [N], gamma [rad], n, rmse."""
    i_fz = np.round(inputs["Fz"] / fz_step).astype(np.int64)
    i_g = np.round(inputs.get("gamma", np.zeros_like(inputs["Fz"])) / camber_step).astype(np.int64)
    span = int(i_g.max() - i_g.min()) + 1 if i_g.size else 1
    keys, inverse = np.unique(i_fz * span + (i_g - (i_g.min() if i_g.size else 0)), return_inverse=True)
    inverse = inverse.ravel()
    counts = np.bincount(inverse, minlength=len(keys))
    ssr = np.bincount(inverse, weights=np.asarray(residual, float) ** 2, minlength=len(keys))
    first = np.zeros(len(keys), np.int64)
    first[inverse[::-1]] = np.arange(len(inverse))[::-1]       # one point of each group
    return [{"Fz": float(i_fz[j] * fz_step), "gamma": float(i_g[j] * camber_step), "n": int(c),
             "rmse": float(np.sqrt(q / c))} for j, c, q in zip(first, counts, ssr)]


@dataclass
class StageResult:
    """One fit stage.

    Attributes
    ----------
    name, channel, output : str
        Stage name (e.g. 'fy0'), measured channel ('Fy'), model output ('Fy0').
    fitted : list of str
        Coefficients fitted (determined by the data).
    held : list of str
        Coefficients of the stage the data do not determine (kept at their start values).
    values, start, ci : dict
        Fitted values, start values and 95 % half-widths, by coefficient.
    rmse : float
        Root-mean-square error [N or N m]; ``nrmse`` is rmse over the channel's range.
    groups : list of dict
        RMSE per (Fz, gamma) group.
    iterations, evaluations, jacobian_evaluations : int
        Solver iterations, residual evaluations, Jacobian evaluations.
    """

    name: str
    channel: str
    output: str
    fitted: list
    held: list
    values: dict
    start: dict
    ci: dict
    n_points: int
    rmse: float
    nrmse: float
    rmse_start: float
    iterations: int
    evaluations: int
    status: str
    success: bool
    seconds: float
    groups: list = field(default_factory=list)
    jacobian_evaluations: int = 0

    def line(self) -> str:
        return (f"{self.name:>4} {self.channel}: {self.n_points} points, {len(self.fitted)} coefficients fitted "
                f"({len(self.held)} not determined by the data), RMSE {self.rmse:.4g} ({100 * self.nrmse:.2f} % of range; "
                f"start {self.rmse_start:.4g}), {self.iterations} iterations, {self.seconds:.2f} s, {self.status}")


@dataclass
class FitResult:
    """The result of :func:`~camber.ocp.fitting.fit.fit_tyre`.

    Attributes
    ----------
    model : str
        'mf52', 'mf61', 'mf62' or a classic model name.
    values : dict
        Every coefficient after the fit (start values where not fitted), SI.
    stages : list of StageResult
    solver : str
    notes : list of str
        Data problems reported and stages skipped.
    """

    model: str
    values: dict
    stages: list
    solver: str
    seconds: float
    notes: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return all(s.success for s in self.stages)

    def stage(self, name: str) -> StageResult:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(name)

    def summary(self) -> str:
        """Readable multi-line summary."""
        lines = [f"fit of {self.model} with {self.solver}: {len(self.stages)} stage(s) in {self.seconds:.2f} s"]
        lines += [s.line() for s in self.stages]
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        """Jupyter's view: a table of the stages (points, RMSE [N or N m], NRMSE [% of the channel's
        range], start RMSE, iterations, time [s], status) and one of the coefficients (stage, value
        after the fit, start value, 95 % half-width; coefficients the data do not determine are
        marked held), SI."""
        stages = html_table(
            ["stage", "channel", "points", "fitted", "RMSE", "NRMSE [%]", "start RMSE", "iterations", "time [s]",
             "status"],
            ([s.name, s.channel, s.n_points, len(s.fitted), s.rmse, 100 * s.nrmse, s.rmse_start, s.iterations,
              s.seconds, "ok" if s.success else s.status] for s in self.stages),
            caption=f"fit of {self.model} with {self.solver}: {len(self.stages)} stage(s) in {self.seconds:.2f} s",
            notes=[f"note: {n}" for n in self.notes])
        rows = []
        for s in self.stages:
            rows += [[k, s.name, s.values.get(k, self.values.get(k)), s.start.get(k), s.ci.get(k), "fitted"]
                     for k in s.fitted]
            rows += [[k, s.name, self.values.get(k), s.start.get(k), None, "held (not determined by the data)"]
                     for k in s.held]
        coefficients = html_table(["coefficient", "stage", "value", "start", "95 % half-width", ""], rows,
                                  caption="coefficients (SI)")
        return stages + "\n" + coefficients

    def table(self) -> str:
        """Markdown table: stage, channel, points, RMSE, NRMSE, iterations, status."""
        rows = ["| stage | channel | points | fitted | RMSE | NRMSE | start RMSE | iterations | time [s] | status |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for s in self.stages:
            rows.append(f"| {s.name} | {s.channel} | {s.n_points} | {len(s.fitted)} | {s.rmse:.4g} | "
                        f"{100 * s.nrmse:.2f} % | {s.rmse_start:.4g} | {s.iterations} | {s.seconds:.2f} | "
                        f"{'ok' if s.success else s.status} |")
        return "\n".join(rows)
