"""``suspension-inertial``: seed 004's push-rod suspension, its base dynamic parameters from rig loads.

The mathematics is in :mod:`camber.ocp.identification.suspension`: the bundled, illustrative
22-body geometry (``camber/data/suspensions/pushrod_front.toml``) as a closed-loop multibody
system (4 DOF); the identification equations D^-1 K(q, q', q'') phi = tau, linear in the 220
inertial and 10 spring/damper parameters, for the rig loads tau (vertical force and spin torque at
each wheel centre); base parameters by SVD (method 1) and by elimination of low-contribution
parameters then SVD (method 2); weighted least squares and cross-validation on unseen trajectories.

Two ways to run it:

* **Measured data** (``--data rig.csv [--data validation.csv ...]``): the first file is the
  identification set, the others are validation sets; the layout (columns ``t``, ``z_FL``,
  ``z_FR``, ``beta2_FL``, ``beta2_FR``, ``Fz_FL``, ``Fz_FR``, ``T_FL``, ``T_FR``, optionally the
  rates and accelerations; SI or unit-suffixed) is in :mod:`camber.ocp.identification.rig_data`.
  There is no truth: the estimates come with standard deviations, the fit residual and the
  cross-validation errors on the validation files.
* **Virtual rig** (no ``--data``): camber's own forward model (Lagrange multipliers on the
  Euler-parameter bodies' kinetic energy, independent of the regressor; the paper used MSC Adams)
  with Gaussian noise, identified with and without noise against the known truth; the data it used
  are written as ``rig_data.csv`` and ``validation_1.csv`` ... in the measured-data layout, so
  ``camber identify suspension-inertial --data rig_data.csv --data validation_1.csv`` runs them.
"""

from __future__ import annotations

import functools
import math

from camber.maneuvers.base import ManeuverResult
from camber.symbolic.errors import CamberError

from . import Identification, Option
from ._common import rows_csv

__all__ = ["SuspensionInertial"]

_GEOMETRY = "camber/data/suspensions/pushrod_front.toml (illustrative)"


@functools.lru_cache(maxsize=1)
def _rig():
    """The bundled rig (:func:`~camber.ocp.identification.suspension.build_rig`, 10-30 s of symbolic
    set-up), built once per process and shared by the virtual and the measured runs."""
    from camber.ocp.identification.suspension import build_rig

    return build_rig()


def _key(method: str) -> str:
    return "svd" if method == "svd" else "elimination_svd"


def _sigma_option(text, name: str) -> list[float] | None:
    """``None`` (estimate) or the four sigmas of ``'Fz_FL,Fz_FR,T_FL,T_FR'`` text [N, N, N m, N m]."""
    if text is None or str(text).strip() in ("", "auto"):
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise CamberError(f"identification '{name}': option 'sigma' must be 4 numbers Fz_FL,Fz_FR,T_FL,T_FR "
                          f"[N,N,N m,N m] or 'auto', got {text!r}") from None
    if len(vals) != 4 or not all(math.isfinite(v) and v > 0 for v in vals):
        raise CamberError(f"identification '{name}': option 'sigma' must be 4 positive numbers Fz_FL,Fz_FR,T_FL,T_FR "
                          f"[N,N,N m,N m], got {text!r}")
    return vals


class SuspensionInertial(Identification):
    """Seed 004's identification from rig data files, or on the virtual rig (module docstring).

    Metrics per method (``svd``, ``elimination_svd``): base parameter count, condition number, fit and
    cross-validation errors; on the virtual rig also per noise level (``clean``, ``noisy``) the
    identification error against the truth, the paper's conclusion (method 2 more robust with noise)
    as ``paper_conclusion_holds`` and the regressor's agreement with the independent forward model;
    from measured data the estimated noise (``noise_estimated``, ``sigma_<channel>``).  Documents:
    ``estimates.csv`` (every base parameter of both methods, with std; on the virtual rig from the
    noisy data, with the true value and the error in sigma), ``report.txt``, ``identification.json``;
    on the virtual rig also ``rig_data.csv`` and ``validation_<k>.csv`` (the data, in the layout
    ``--data`` reads).
    """

    name = "suspension-inertial"
    description = ("seed 004: base inertial and spring/damper parameters of a 22-body push-rod suspension from "
                   "rig loads (SVD, and contribution elimination + SVD), from rig data files or camber's virtual rig")
    source = "Mejia, Valero, Mata (2014), Ingenieria y Competitividad 16(1); issue 14"
    options = {
        "samples": Option(2000, "", "virtual rig: samples of the identification trajectory (one period)"),
        "noise": Option(0.01, "", "virtual rig: relative noise on the measured loads (sigma = noise x the "
                                  "channel's RMS)"),
        "seed": Option(0, "", "seed of the trajectories, the noise and the random states"),
        "optimize": Option(False, "", "virtual rig: optimise the excitation for the regressor's condition number "
                                      "(about 3 min on 2 cores)"),
        "margin": Option(0.005, "", "method 2: a removal is accepted while the prediction error stays below the "
                                    "full model's plus this"),
        "frequency": Option(None, "rad/s", "data files without rate columns: fundamental frequency of the periodic "
                                           "excitation for the Fourier fit of the positions (default: the file's "
                                           "'# excitation' comment, else finite differences)"),
        "harmonics": Option(None, "", "harmonics of that Fourier fit (default: the file's comment, else 5)"),
        "sigma": Option("auto", "N, N m", "data files: noise sigma of Fz_FL,Fz_FR,T_FL,T_FR (comma-separated) "
                                          "for the weights, or 'auto' (estimated from the fit residual)"),
    }

    def run(self, data, cm=None, params=None, progress=None) -> ManeuverResult:
        """Identify from the rig data files in ``data`` (paths or RigData), or on the virtual rig if empty."""
        if not (0 <= float(self.margin) < 1):
            raise CamberError(f"identification '{self.name}': option 'margin' must be in [0, 1), got {self.margin}")
        if data:
            return self._measured(list(data), progress)
        return self._virtual(progress)

    # --- measured data -----------------------------------------------------------------------
    def _measured(self, items: list, progress) -> ManeuverResult:
        from camber.ocp.identification.rig_data import read_rig_data
        from camber.ocp.identification.suspension import EQUATIONS, identify_rig_measurements

        sigma = _sigma_option(self.sigma, self.name)
        w = None if self.frequency is None else float(self.frequency)
        if w is not None and not w > 0:
            raise CamberError(f"identification '{self.name}': option 'frequency' must be > 0 rad/s, got {w}")
        L = None
        if self.harmonics is not None:
            L = float(self.harmonics)
            if L != int(L) or L < 1:
                raise CamberError(f"identification '{self.name}': option 'harmonics' must be an integer >= 1, "
                                  f"got {self.harmonics}")
            L = int(L)
        hint = f" (identification '{self.name}' reads rig data files; without --data it runs on camber's virtual rig)"
        sets = [d if hasattr(d, "q_ind") else read_rig_data(d, frequency=w, n_harmonics=L, hint=hint) for d in items]
        if progress is not None:
            progress(f"rig data: {sets[0].name} ({sets[0].samples} samples) for the identification, "
                     f"{len(sets) - 1} validation set(s); building the 22-body model")
        rig = _rig()
        if progress is not None:
            progress("regressor, base parameters (both methods), weighted least squares, cross-validation")
        res = identify_rig_measurements(rig, sets[0], sets[1:], noise_sigma=sigma, margin=float(self.margin),
                                        seed=int(self.seed))
        metrics = {"parameters": len(res.names), "structurally_null": len(res.null),
                   "rank_over_samples": list(res.rank_over_samples), "samples": int(res.samples),
                   "validation_sets": len(sets) - 1, "noise_estimated": float(res.noise)}
        units = {k: "" for k in metrics}
        for e, s in zip(EQUATIONS, res.sigma):
            metrics[f"sigma_{e}"] = float(s)
            units[f"sigma_{e}"] = "N" if e.startswith("Fz") else "N*m"
        for (method, _), m in res.methods.items():
            row = m.row()
            for k in ("n_base", "condition", "fit_error", "cv_relative_error"):
                if row[k] is not None:
                    metrics[f"{_key(method)}_{k}"] = row[k]
                    units[f"{_key(method)}_{k}"] = ""
        rows = []
        for (method, _), m in res.methods.items():
            est = m.estimate
            for j, combo in enumerate(m.base.combinations()):
                rows.append({"method": method, "base_parameter": combo, "value": float(est.values[j]),
                             "std": float(est.std[j])})
        notes = [f"measured data, no truth: quality from the fit residual, the standard deviations and the "
                 f"cross-validation on {len(sets) - 1} validation set(s); model {_GEOMETRY}"]
        for d in sets:
            src = getattr(d, "rates", "file")
            if src == "fourier":
                notes.append(f"{d.name}: rates and accelerations from a Fourier fit of the positions "
                             f"({d.n_harmonics} harmonics of {d.frequency:.6g} rad/s; position residual RMS "
                             + ", ".join(f"{r:.2g}" for r in d.position_residual) + ")")
            elif src == "gradient" or getattr(d, "accelerations", "file") == "gradient":
                notes.append(f"{d.name}: rates/accelerations by second-order finite differences (no fundamental "
                             f"frequency given; option 'frequency' for the Fourier fit)")
        result = self.result("pushrod_front", metrics=metrics, units=units,
                             documents={"estimates.csv": rows_csv(rows), "report.txt": res.report() + "\n",
                                        "identification.json": res.to_json() + "\n"}, notes=notes)
        result.identification = res
        return result

    # --- virtual rig ----------------------------------------------------------------------------
    def _virtual(self, progress) -> ManeuverResult:
        from camber.ocp.identification.rig_data import rig_data_csv
        from camber.ocp.identification.suspension import seed004_identification

        if int(self.samples) < 50:
            raise CamberError(f"identification '{self.name}': option 'samples' must be at least 50, got {self.samples}")
        if not (0 <= float(self.noise) < 1):
            raise CamberError(f"identification '{self.name}': option 'noise' must be in [0, 1), got {self.noise}")
        if progress is not None:
            progress(f"virtual rig: {int(self.samples)} samples, noise {float(self.noise):g}; both methods")
        res = seed004_identification(samples=int(self.samples), noise=float(self.noise), seed=int(self.seed),
                                     rig=_rig(), optimize=bool(self.optimize), margin=float(self.margin))
        metrics = {"parameters": len(res.names), "structurally_null": len(res.null),
                   "rank_over_samples": list(res.rank_over_samples), "regressor_agreement": float(res.agreement),
                   "paper_conclusion_holds": bool(res.paper_conclusion_holds)}
        units = {k: "" for k in metrics}
        for (method, noise), m in res.methods.items():
            key = f"{_key(method)}_{'noisy' if noise else 'clean'}"
            row = m.row()
            for k in ("n_base", "condition", "identification_error", "cv_truth_relative_error"):
                metrics[f"{key}_{k}"] = row[k]
                units[f"{key}_{k}"] = ""
        rows = []
        top = max(noise for _, noise in res.methods)
        for (method, noise), m in res.methods.items():
            if noise != top:
                continue
            est = m.estimate
            for j, combo in enumerate(m.base.combinations()):
                true = float(m.reference[j])
                rows.append({"method": method, "base_parameter": combo, "value": float(est.values[j]),
                             "std": float(est.std[j]), "true": true,
                             "error_in_sigma": float((est.values[j] - true) / est.std[j]) if est.std[j] > 0 else float("nan")})
        docs = {"estimates.csv": rows_csv(rows), "report.txt": res.report() + "\n",
                "identification.json": res.to_json() + "\n"}
        trajectories = [res.trajectory, *res.validation_trajectories]
        for meas, traj in zip(res.measurements, trajectories):
            sig = ", ".join(f"{e} {s:.6g}" for e, s in zip(("Fz_FL", "Fz_FR", "T_FL", "T_FR"), res.sigma))
            prov = [f"camber virtual rig, seed 004 push-rod front suspension, geometry {_GEOMETRY}",
                    f"{'identification' if meas.name == 'rig_data' else 'validation'} set '{meas.name}': "
                    f"{meas.samples} samples over one period; loads from the Lagrange-multiplier inverse dynamics "
                    f"with Gaussian noise sigma = {float(self.noise):g} x channel RMS ({sig}); seed {int(self.seed)}"]
            docs[f"{meas.name}.csv"] = rig_data_csv(meas, frequency=traj.frequency, n_harmonics=traj.n_harmonics,
                                                    comments=prov)
        result = self.result("pushrod_front", metrics=metrics, units=units, documents=docs)
        result.notes.append("the geometry, masses and rates are illustrative (the paper gives none); the rig is "
                            "camber's own inverse dynamics, independent of the regressor")
        result.notes.append("rig_data.csv and validation_*.csv are the data used, in the layout --data reads")
        result.identification = res
        return result
