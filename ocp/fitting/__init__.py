"""Fitting tyre coefficients to measured data (Magic Formula stages and classic models)."""

from .data import CHANNELS, INPUTS, TyreData
from .fit import FIXED_QUANTITIES, determined_coefficients, fit_tyre
from .result import FitResult, StageResult
from .stages import MF_STAGES, MODES
from .classic import PolynomialFit, fit_classic, fit_polynomial, fitted_classic

__all__ = ["TyreData", "INPUTS", "CHANNELS", "fit_tyre", "FitResult", "StageResult", "MF_STAGES", "MODES",
           "FIXED_QUANTITIES", "determined_coefficients", "fit_classic", "fit_polynomial", "fitted_classic",
           "PolynomialFit"]
