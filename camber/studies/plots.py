"""Sensitivity plots of a study: tornado charts and a scatter matrix (matplotlib, no pyplot).

The tornado chart ranks the swept parameters by their effect on a metric.  The effect is that of
a linear fit over the cases: the metric is regressed on the parameters standardised to zero mean
and unit standard deviation (least squares, intercept included; failed cases left out), and the
bar of parameter i spans ``y_mean -+ b_i (q90_i - q10_i) / (2 s_i)``: the change of the fitted
metric when parameter i moves from its 10th to its 90th percentile with the others at their mean
(``b_i`` the standardised coefficient, ``s_i`` the parameter's standard deviation).  This works for
grids, Monte Carlo and hypercube samples alike.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linear_effects", "tornado_figure", "scatter_matrix_figure"]


def linear_effects(X: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Effects [metric units] of every parameter over its 10-90 % range, and the metric's mean.

    Parameters
    ----------
    X : numpy.ndarray
        n_cases x n_parameters (SI).
    y : numpy.ndarray
        n_cases metric values (NaN: a failed case, left out).

    Returns
    -------
    (numpy.ndarray, float)
        ``effect_i = b_i (q90_i - q10_i) / s_i`` (0 for a parameter that does not vary) and ``mean(y)``.
    """
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    ok = np.isfinite(y) & np.all(np.isfinite(X), axis=1)
    X, y = X[ok], y[ok]
    if y.size < 2:
        return np.zeros(X.shape[1]), float(np.mean(y)) if y.size else float("nan")
    mu, s = X.mean(axis=0), X.std(axis=0)
    varies = s > 0
    Z = np.zeros_like(X)
    Z[:, varies] = (X[:, varies] - mu[varies]) / s[varies]
    A = np.column_stack([np.ones(y.size), Z])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    span = np.percentile(X, 90, axis=0) - np.percentile(X, 10, axis=0)
    effect = np.zeros(X.shape[1])
    effect[varies] = coef[1:][varies] * span[varies] / s[varies]
    return effect, float(y.mean())


def tornado_figure(result, metrics: list[str] | None = None, max_metrics: int = 4):
    """Tornado charts (one panel per metric) of a :class:`~camber.studies.sweep.SweepResult`."""
    from camber.plot_style import new_figure, style

    names = list(result.cases.names)
    metrics = [m for m in (metrics or result.metric_names) if np.isfinite(result.metrics[m]).sum() > 1][:max_metrics]
    with style():
        rows = max(1, len(metrics))
        fig = new_figure(1, rows, width=8.0, height=1.2 + rows * (0.5 + 0.35 * len(names)))
        axes = fig.subplots(max(1, len(metrics)), 1, squeeze=False)[:, 0]
        for ax, m in zip(axes, metrics):
            effect, mean = linear_effects(result.cases.values, result.metrics[m])
            order = np.argsort(np.abs(effect))
            for row, i in enumerate(order):
                lo, hi = mean - effect[i] / 2, mean + effect[i] / 2
                ax.barh(row, hi - mean, left=mean, color="tab:red", alpha=0.8)
                ax.barh(row, lo - mean, left=mean, color="tab:blue", alpha=0.8)
            ax.set_yticks(range(len(order)), [names[i] for i in order])
            ax.axvline(mean, color="k", lw=0.8)
            unit = result.units.get(m, "")
            ax.set_xlabel(f"{m} [{unit}]" if unit else m)
            ax.set_title(f"{m}: parameter from its 10th (blue) to 90th (red) percentile", fontsize=9)
        if not metrics:
            axes[0].text(0.5, 0.5, "no metric with two finished cases", ha="center", va="center")
    return fig


def scatter_matrix_figure(result, metrics: list[str] | None = None, max_metrics: int = 4):
    """Scatter matrix: every metric (rows) against every swept parameter (columns)."""
    from camber.plot_style import new_figure, style

    names = list(result.cases.names)
    metrics = [m for m in (metrics or result.metric_names)][:max_metrics] or []
    rows, cols = max(1, len(metrics)), len(names)
    with style():
        fig = new_figure(cols, rows, width=2.6 * cols + 0.6, height=2.1 * rows + 0.6)
        axes = fig.subplots(rows, cols, squeeze=False)
        failed = np.array([i in result.errors for i in range(len(result.cases))], bool)
        for r, m in enumerate(metrics):
            y = result.metrics[m]
            for c, n in enumerate(names):
                ax = axes[r, c]
                x = result.cases.values[:, c]
                ax.scatter(x[~failed], y[~failed], s=8, alpha=0.7)
                if r == rows - 1:
                    ax.set_xlabel(n)
                if c == 0:
                    unit = result.units.get(m, "")
                    ax.set_ylabel(f"{m} [{unit}]" if unit else m, fontsize=8)
    return fig
