name: fig2
title: "Fig. 2: ring constriction of the circle (K'' = 0): profiles, hysteresis of r(F), critical F versus P"
units: natural   # F in the force scale K 2 pi R / N (1.59155 at the paper's N, K, P), X in X0, P in model.P
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: a_profiles
    kind: profiles
    model: {P: 0.6}          # 0.6 x model.P = 0.006
    parameter: F
    values: [0.0, 0.84, 1.68]   # F = 0, 0.80, 1.60 at P = 0.006 (the last beyond the fold: two cells)
  - id: b_sweep
    kind: sweep
    parameter: F
    start: 0.0
    stop: 1.1                # F = 1.751
    step: 0.0025             # F = 0.00398 (the paper's apparent step is 0.005)
    back_to: 0.82
  - id: b_exact
    kind: fixed_x
    key: exact
    parameter: F
    X_min: 0.0025            # X0 = R = 3.958 at the paper's parameters
    X_max: 0.76
    X_points: 40
  - id: c_critical
    kind: critical_vs
    parameter: P
    driven: F
    values: [0.4, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0]
expect:
  - quantity: upper_critical_F
    value: 1.685
    tol: 0.005
    source: "Sec. II: 'The one-cell state becomes unstable at F=1.685 and r jumps from r=0.503 to 0'"
    tol_reason: "the paper's values are multiples of 0.005, its apparent step in F; ours is the last grid point before the jump"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
  - quantity: exact.fold_F
    value: 1.685
    tol: 0.005
    source: "Sec. II, F = 1.685 (the fold lies within one step above the last stable grid point)"
    tol_reason: "one paper step (0.005)"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
  - quantity: r_before_split
    value: 0.503
    tol: 0.032
    source: "Sec. II: 'r jumps from r=0.503 to 0'"
    tol_reason: "r ~ X_fold + c sqrt(F_fold - F) is steep at the last step before the fold: |dr/dF| ~ 13 at F = 1.685, times half a step (0.0025) = 0.032"
    applies_at: {N: 1000, P/K: 0.00015625, K_prime/K: 0}
  - quantity: lower_critical_F
    value: 1.595
    tol: 0.005
    source: "Sec. II: 'The two-cell state becomes unstable at F=1.595 and r jumps from 0 to r=0.978'"
    tol_reason: "one paper step (0.005); ours is the first grid point of the down sweep after the release"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
  - quantity: X_down.1.0025
    value: 0.978
    tol: 0.01
    source: "Sec. II: r = 0.978 on the one-cell branch at F = 1.595 (our down sweep passes F = 1.0025 x force scale = 1.5955 on the same branch)"
    tol_reason: "|dr/dF| ~ 4 on the open branch, times half a step (0.0025)"
    applies_at: {N: 1000, P/K: 0.00015625, K_prime/K: 0}
  - quantity: r_after_merge
    value: 0.978
    tol: 0.01
    source: "Sec. II: 'r jumps from 0 to r=0.978'"
    tol_reason: "|dr/dF| ~ 4 on the open branch, times half a step"
    deviation: "our release threshold is 1.60153 (exact), so the down sweep opens at the grid point F = 1.005 x force scale = 1.5995, not 1.595; r there is below 0.978. At F = 1.5955 our open branch has r = 0.978 as in the paper (check X_down.1.0025)."
    applies_at: {N: 1000, P/K: 0.00015625, K_prime/K: 0}
  - quantity: exact.release_F
    value: 1.595
    tol: 0.005
    source: "Sec. II, the lower critical value F = 1.595"
    tol_reason: "one paper step (0.005)"
    deviation: "the exact release threshold of the held two-cell state under the contact rule (held while the net force on the pair points inward) is 1.601528, 0.0065 above the paper's 1.595: more than one step. It equals the closed form P (cot(2 pi/N) + 1) (Eq. 5 plus the contact particle's own pressure) to 1e-12, checked below."
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
  - quantity: exact.release_F
    value: exact.release_theory
    tol: 1.0e-8
    source: "closed form: two lattice circles of N/2 particles; F_rel = P cot(2 pi/N) (Eq. 5 on the lattice) + P (pressure on the contact particle)"
    tol_reason: "the held two-cell state is exactly two regular N/2-gons; the residual tolerance 1e-10 x force scale bounds the difference"
  - quantity: exact.remerging_continuum
    value: 1.5915
    tol: 1.0e-4
    source: "Eq. (5): F_c ~ N P / (2 pi) = 1.5915 at N = 1000, P = 0.01 (solid line of Fig. 2c)"
    tol_reason: "four decimals"
    applies_at: {N: 1000, P: 0.01, K_prime/K: 0}
