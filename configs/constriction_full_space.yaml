name: constriction_full_space
title: "Ring constriction without imposed symmetry: the loops of Figs. 2b (K'' = 0) and 4c (K' = K) beside the same loops in the full space, and the escape"
model: {N: 1000, K: 64, P: 0.01}
units: absolute   # F in force units and K' in its own units, as in the paper (the values below are at N = 1000, P = 0.01)
panels:
  - id: sphere
    kind: full_space
    parameter: F
    start: 0.0
    stop: 1.75
    step: 0.025
    back_to: 0.0
    seed: 1
    amplitude: 1.0e-4
    rates_at: [0.5, 1.0]
  - id: spheroid
    kind: full_space
    key: spheroid
    model: {K_prime: 64}
    parameter: F
    start: 0.0
    stop: 2.0
    step: 0.025
    back_to: 0.0
    seed: 1
    amplitude: 1.0e-4
    rates_at: [0.5, 1.0]
  - id: escape_sphere
    kind: movie
    key: escape_sphere
    parameter: F
    from_value: 1.0
    to_value: 1.0
    symmetry: none
    perturbation: mode
    amplitude: 1.0e-3
    frames: 60
    spacing: motion
  - id: escape_spheroid
    kind: movie
    key: escape_spheroid
    model: {K_prime: 64}
    parameter: F
    from_value: 1.0
    to_value: 1.0
    symmetry: none
    perturbation: mode
    amplitude: 1.0e-3
    frames: 60
    spacing: motion
expect:
  - quantity: symmetric_loop.upper_critical_F
    value: 1.685
    tol: 0.025
    source: "Sec. II: 'The one-cell state becomes unstable at F=1.685' (Fig. 2b): the symmetric loop is the paper's"
    tol_reason: "one step of this loop (0.025)"
  - quantity: full_space_rate.1
    value: 0.0
    relation: greater
    tol: 0.0
    source: "measured: the constricted one-cell state (K'' = 0) is unstable in the full space at every F > 0 (the rotation against the fixed-direction force)"
    tol_reason: "a sign"
  - quantity: spheroid.full_space_rate.1
    value: 0.0
    relation: greater
    tol: 0.0
    source: "measured: at K' = K too (the tangential sliding, a zero mode at F = 0, destabilised by the force)"
    tol_reason: "a sign"
  - quantity: full_space_upper_critical_F
    value: 0.0
    tol: 1.0e-12
    source: "unstable for every F > 0: the full-space up leg leaves the symmetric branch at the first step"
    tol_reason: "exact (the grid's first value)"
  - quantity: escape_sphere.growth_rate
    value: escape_sphere.leading_rate
    tol: 1.0e-5
    source: "linear theory: the perturbation along the leading eigenmode grows at its eigenvalue"
    tol_reason: "least-squares slope over a 30-fold growth"
  - quantity: escape_spheroid.growth_rate
    value: escape_spheroid.leading_rate
    tol: 1.0e-5
    source: "as above, K' = K"
    tol_reason: "as above"
