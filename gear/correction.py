"""Search for the flexspline profile-shift correction delta xi_f (xi_c fixed).

Two targets, as in the article:
- a minimum clearance H_min (default -0.005 mm): H_min(delta) falls monotonically as the
  flexspline tooth grows (deeper and thicker), so a bracketing root finder (Brent) on
  H_min(delta) - target inside [low, high] is exact to `xtol`;
- a fraction of negative positions in a band (default 0.30 to 0.40): the count is a step
  function of delta, found by bisection on its monotone trend until it lands in the band.
"""
from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from .design import GearDesign
from .errors import DesignError, InputError
from .gap import GapResult, gap_analysis

DEFAULT_RANGE = (-0.5, 0.5)


@dataclass(frozen=True)
class CorrectionResult:
    """The correction found and its gap analysis."""

    shift_correction: float
    gap: GapResult
    target: str
    evaluations: int


def _gap_at(design: GearDesign, delta: float, positions: int) -> GapResult:
    try:
        return gap_analysis(design.with_shift_correction(delta), positions)
    except DesignError as err:
        raise DesignError(f"at shift_correction = {delta:.6f}: {err}") from None


def correct_for_min_clearance(design: GearDesign, target_mm: float = -0.005,
                              positions: int = 210, search_range: tuple[float, float] = DEFAULT_RANGE,
                              xtol: float = 1e-7) -> CorrectionResult:
    """delta xi_f with H_min = target_mm (mm)."""
    low, high = search_range
    count = 0

    def residual(delta: float) -> float:
        nonlocal count
        count += 1
        return _gap_at(design, delta, positions).h_min_mm - target_mm

    r_low, r_high = residual(low), residual(high)
    if r_low * r_high > 0.0:
        raise InputError("target_min_mm", target_mm,
                         f"not reachable for shift_correction in [{low:g}, {high:g}]: H_min ranges "
                         f"from {r_high + target_mm:.6f} to {r_low + target_mm:.6f} mm")
    delta = brentq(residual, low, high, xtol=xtol)
    return CorrectionResult(delta, _gap_at(design, delta, positions), f"h_min_mm = {target_mm:g}", count + 1)


def correct_for_negative_fraction(design: GearDesign, band: tuple[float, float] = (0.30, 0.40),
                                  positions: int = 210,
                                  search_range: tuple[float, float] = DEFAULT_RANGE,
                                  max_steps: int = 80) -> CorrectionResult:
    """delta xi_f whose share of negative positions lies in `band` (aim: the band centre)."""
    f_lo, f_hi = band
    if not 0.0 <= f_lo < f_hi <= 1.0:
        raise InputError("negative_fraction", f"{f_lo}:{f_hi}", "must be LOW:HIGH with 0 <= LOW < HIGH <= 1")
    low, high = search_range
    aim = 0.5 * (f_lo + f_hi)

    def fraction(delta: float) -> tuple[float, GapResult]:
        g = _gap_at(design, delta, positions)
        return g.n_negative / g.n_positions, g

    frac_low, _ = fraction(low)
    frac_high, _ = fraction(high)
    if not frac_low <= aim <= frac_high:
        raise InputError("negative_fraction", f"{f_lo}:{f_hi}",
                         f"not reachable for shift_correction in [{low:g}, {high:g}]: the share of "
                         f"negative positions ranges from {frac_low:.3f} to {frac_high:.3f}")
    for step in range(max_steps):
        mid = 0.5 * (low + high)
        frac, g = fraction(mid)
        if f_lo <= frac <= f_hi and abs(frac - aim) <= 0.5 / positions + 1e-12:
            return CorrectionResult(mid, g, f"negative fraction in [{f_lo:g}, {f_hi:g}]", step + 3)
        if frac < aim:
            low = mid
        else:
            high = mid
    frac, g = fraction(0.5 * (low + high))
    if f_lo <= frac <= f_hi:
        return CorrectionResult(0.5 * (low + high), g, f"negative fraction in [{f_lo:g}, {f_hi:g}]", max_steps + 3)
    raise DesignError(f"the share of negative positions jumps over [{f_lo:g}, {f_hi:g}] "
                      f"near shift_correction {0.5 * (low + high):.6f}")
