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
