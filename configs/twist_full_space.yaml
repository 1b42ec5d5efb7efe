name: twist_full_space
title: "The twisted spheroid (K' = K) without imposed symmetry: the loop of Fig. 6c beside the same loop in the full 3N unknowns"
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: loops
    kind: full_space
    parameter: phi0
    start: 1.5
    stop: 2.3
    step: 0.01
    back_to: 1.3
    seed: 1
    amplitude: 1.0e-4
    rates_at: [1.85, 1.9]
  - id: branch_point        # the symmetry-breaking branch point of the open branch and the branch it starts
    kind: branch_point
    parameter: phi0
    p_max: 3.14159265
expect:
  - quantity: branch_point_phi0
    value: full_space_onset_phi0
    tol: 0.01
    source: "the branch point (extended system, confirmed by the sector eigenvalue's sign change along the continuation) is where the sweep's full-space labels turn unstable"
    tol_reason: "the onset is interpolated between sweep points 0.01 apart"
  - quantity: branch_point_confirmed_by.difference
    value: 0.0
    tol: 1.0e-6
    source: "the extended system against Brent on the sector's leading eigenvalue along the branch"
    tol_reason: "the issue's 1e-6; both are exact to ~1e-10"
  - quantity: branch_point_degenerate
    value: 1
    tol: 0
    source: "sectors (-1, 1) and (-1, -1) are isospectral on the twisted branch: both vanish at the point"
    tol_reason: "a flag"
  - quantity: symmetric_loop.upper_critical_phi0
    value: 2.07
    tol: 0.01
    source: "Sec. III: 'A discontinuous transition appears at phi0 ~ 2.07' (Fig. 6c): the symmetric loop is the paper's"
    tol_reason: "one paper step (0.01)"
  - quantity: full_space_onset_phi0
    value: 1.78
    tol: 0.01
    source: "measured: the open branch's leading full-space eigenvalue (sectors (-1, 1), (-1, -1), degenerate) changes sign near phi0 = 1.78, well before the fold at 2.061"
    tol_reason: "linear interpolation between grid points 0.01 apart"
  - quantity: full_space_upper_critical_phi0
    value: full_space_onset_phi0
    tol: 0.01
    source: "the perturbed full-space up leg leaves the symmetric branch at the first grid point past the onset (the perturbation grows at the linear rate)"
    tol_reason: "one step"
  - quantity: full_space_upper_critical_phi0
    value: symmetric_loop.upper_critical_phi0
    relation: less
    tol: 0.2
    source: "the paper's hysteresis (Fig. 6c) is the symmetric one: without imposed symmetry the open branch is left far below the fold"
    tol_reason: "a sign, with margin"
  - quantity: full_space_rate.1.9
    value: 0.0
    relation: greater
    tol: 0.0
    source: "measured: the symmetric twist state at phi0 = 1.9 is unstable in the full space"
    tol_reason: "a sign"
