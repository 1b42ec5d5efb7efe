name: constriction_cusp
title: "Constriction of the spheroid: fold and release F versus K'/K, and where the hysteresis closes"
units: natural   # K' values as multiples of K (64)
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: cusp
    kind: critical_vs
    parameter: K_prime
    driven: F
    values: [0, 0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 12, 16]
    refine_closing: true
  - id: fold_curve
    kind: fold_curve
    key: fold_curve
    units: absolute   # K' in its own units (the curve's range and grid), F in force units
    parameter: F
    second: K_prime
    range: [0, 1024]
    grid: [0, 32, 64, 128, 192, 256, 320, 384, 448, 512, 576, 640, 768, 1024]
expect:
  - quantity: critical_vs_K_prime.0.lower
    value: critical_vs_K_prime.0.release_theory
    tol: 1.0e-8
    source: "closed form P (cot(2 pi/N) + 1) at K' = 0"
    tol_reason: "exact lattice circles"
  - quantity: critical_vs_K_prime.2.width
    value: 0
    relation: greater
    tol: 0.0
    source: "Sec. II says the transition at K' = K (Fig. 4) is supercritical: we find a fold above the release (width > 0)"
    tol_reason: "a sign"
  - quantity: closing_K_prime_over_K
    value: 1
    relation: greater
    tol: 0.0
    source: "Sec. II: 'the subcritical bifurcation changes into the supercritical bifurcation as K'' increases': the closing lies above K' = K"
    tol_reason: "a sign: the hysteresis is still open at K' = K"
  - quantity: fold_curve.grid_max_difference
    value: 0
    tol: 1.0e-8
    source: "the fold curve continued in K' (extended system) against the grid of one-parameter folds (critical_vs, exact fixed-X maxima) at every grid K' with a fold"
    tol_reason: "two exact methods; both converge to ~1e-10"
  - quantity: fold_curve.grid_consistent
    value: 1
    tol: 0.0
    source: "the curve exists (reaches the K') exactly where the grid finds a fold: it ends at the contact before K' = 576"
    tol_reason: "a flag"
  - quantity: fold_curve.cusp_K_prime_scaled
    value: closing_K_prime_over_K
    tol: 1.0e-6
    source: "the codimension-two point where the fold meets the contact boundary X = 0 (an event on the curve) against the bisection of the slope dF*/dX at X = 0 (refine_closing)"
    tol_reason: "the bisection stops at 1e-6 K in K' (xtol); the curve's event is located to 1e-12 in arclength"
  - quantity: fold_curve.cusp_X
    value: 0
    tol: 1.0e-10
    source: "the curve ends on the contact boundary X = 0"
    tol_reason: "located by Brent on the gap"
