name: critical_vs_P
title: "Upper (fold) and lower (release) critical F versus P, exactly (Fig. 2c as continuous curves; K'' = 0)"
units: natural   # P values as multiples of model.P (0.01)
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: critical
    kind: critical_vs
    parameter: P
    driven: F
    values: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0]
expect:
  - quantity: upper_scaling_spread
    value: 0
    tol: 1.0e-7
    source: "the scaling r -> (P/K) r: every force term is then proportional to P, so F_c / P depends on N and K'/K only"
    tol_reason: "each critical value is exact to ~1e-10 relative (residual 1e-10 x force scale, Brent to 1e-8 in X)"
  - quantity: lower_scaling_spread
    value: 0
    tol: 1.0e-7
    source: "as above, for the release threshold"
    tol_reason: "as above"
  - quantity: critical_vs_P.4.lower
    value: critical_vs_P.4.release_theory
    tol: 1.0e-8
    source: "closed form P (cot(2 pi/N) + 1) at P = 0.01 (Eq. 5 on the lattice plus the contact particle's pressure)"
    tol_reason: "the held state is two exact lattice circles"
  - quantity: critical_vs_P.4.upper
    value: 1.685
    tol: 0.005
    source: "Sec. II: upper critical F = 1.685 at P = 0.01"
    tol_reason: "one paper step"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
