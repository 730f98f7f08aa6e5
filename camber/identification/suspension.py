"""``suspension-inertial``: seed 004's push-rod suspension, its base dynamic parameters from rig loads.

The mathematics is in :mod:`camber.ocp.identification.suspension`: the bundled, illustrative
22-body geometry (``camber/data/suspensions/pushrod_front.toml``) as a closed-loop multibody
system (4 DOF); the identification equations D^-1 K(q, q', q'') phi = tau, linear in the 220
inertial and 10 spring/damper parameters, for the rig loads tau (vertical force and spin torque at
each wheel centre); a periodic excitation; "measured" loads from an inverse dynamics independent of
the regressor (Lagrange multipliers on the Euler-parameter bodies' kinetic energy) with Gaussian
noise; base parameters by SVD (method 1) and by elimination of low-contribution parameters then
SVD (method 2); weighted least squares and cross-validation on unseen trajectories.

The rig is camber's own forward model (the paper used MSC Adams as its virtual rig), so this
identification takes no data files: its options set the virtual rig (samples, noise, seed).
"""

from __future__ import annotations

from camber.maneuvers.base import ManeuverResult
from camber.symbolic.errors import CamberError

from . import Identification, Option
from ._common import rows_csv

__all__ = ["SuspensionInertial"]


class SuspensionInertial(Identification):
    """Seed 004's identification on the virtual rig (module docstring).

    Metrics per method (``svd``, ``elimination_svd``) and noise (``clean``, ``noisy``): base
    parameter count, condition number, identification and cross-validation errors; the paper's
    conclusion (method 2 more robust with noise) as ``paper_conclusion_holds``; the regressor's
    agreement with the independent forward model.  Documents: ``estimates.csv`` (every base
    parameter of both methods from the noisy data, with std, true value and error in sigma),
    ``report.txt``, ``identification.json``.
    """

    name = "suspension-inertial"
    description = ("seed 004: base inertial and spring/damper parameters of a 22-body push-rod suspension from "
                   "rig loads (SVD, and contribution elimination + SVD), on camber's virtual rig")
    source = "Mejia, Valero, Mata (2014), Ingenieria y Competitividad 16(1); issue 14"
    options = {
        "samples": Option(2000, "", "samples of the identification trajectory (one period)"),
        "noise": Option(0.01, "", "relative noise on the measured loads (sigma = noise x the channel's RMS)"),
        "seed": Option(0, "", "seed of the trajectories and the noise"),
        "optimize": Option(False, "", "optimise the excitation for the regressor's condition number (slow)"),
        "margin": Option(0.005, "", "method 2: a removal is accepted while the prediction error stays below the "
                                    "full model's plus this"),
    }

    def run(self, data, cm=None, params=None, progress=None) -> ManeuverResult:
        from camber.ocp.identification.suspension import seed004_identification

        if data:
            raise CamberError(f"identification '{self.name}' runs on camber's virtual rig of the bundled geometry and "
                              f"reads no data files (its options: {', '.join(self.options)})")
        if int(self.samples) < 50:
            raise CamberError(f"identification '{self.name}': option 'samples' must be at least 50, got {self.samples}")
        if not (0 <= float(self.noise) < 1):
            raise CamberError(f"identification '{self.name}': option 'noise' must be in [0, 1), got {self.noise}")
        if progress is not None:
            progress(f"virtual rig: {int(self.samples)} samples, noise {float(self.noise):g}; both methods")
        res = seed004_identification(samples=int(self.samples), noise=float(self.noise), seed=int(self.seed),
                                     optimize=bool(self.optimize), margin=float(self.margin))
        metrics = {"parameters": len(res.names), "structurally_null": len(res.null),
                   "rank_over_samples": list(res.rank_over_samples), "regressor_agreement": float(res.agreement),
                   "paper_conclusion_holds": bool(res.paper_conclusion_holds)}
        units = {k: "" for k in metrics}
        for (method, noise), m in res.methods.items():
            key = f"{'svd' if method == 'svd' else 'elimination_svd'}_{'noisy' if noise else 'clean'}"
            row = m.row()
            for k in ("n_base", "condition", "identification_error", "cv_truth_relative_error"):
                metrics[f"{key}_{k}"] = row[k]
                units[f"{key}_{k}"] = ""
        rows = []
        for (method, noise), m in res.methods.items():
            if not noise:
                continue
            est = m.estimate
            for j, combo in enumerate(m.base.combinations()):
                true = float(m.reference[j])
                rows.append({"method": method, "base_parameter": combo, "value": float(est.values[j]),
                             "std": float(est.std[j]), "true": true,
                             "error_in_sigma": float((est.values[j] - true) / est.std[j]) if est.std[j] > 0 else float("nan")})
        result = self.result("pushrod_front", metrics=metrics, units=units,
                             documents={"estimates.csv": rows_csv(rows), "report.txt": res.report() + "\n",
                                        "identification.json": res.to_json() + "\n"})
        result.notes.append("the geometry, masses and rates are illustrative (the paper gives none); the rig is "
                            "camber's own inverse dynamics, independent of the regressor")
        result.identification = res
        return result
