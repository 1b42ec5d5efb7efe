name: movie_split
title: "Movie: the one-cell state just below the fold (F = 0.9975 fold = 1.685) pinches and splits into two cells at F = 1.0064 fold = 1.70 (K'' = 0)"
model: {N: 1000, K: 64, P: 0.01}
panels:
  - id: split
    kind: movie
    units: fold    # F as multiples of the exact fold (1.689186 at the paper's parameters): right at any N, P, K
    parameter: F
    from_value: 0.9975
    to_value: 1.0064
    ramp_step: 0.01
    frames: 60
    spacing: motion
    snapshots: 6
expect:
  - quantity: held_start
    value: 0
    tol: 0
    source: "Sec. II: at F = 1.685 the one-cell state is still stable (Fig. 2b, the last open point before the jump)"
    tol_reason: "yes/no"
  - quantity: held_end
    value: 1
    tol: 0
    source: "Sec. II: 'When F is increased, the one-cell state becomes unstable and splits into the two-cell state'"
    tol_reason: "yes/no: the dynamics at F = 1.70 (past the exact fold 1.689186) end on the contact hold"
  - quantity: X_start
    value: 0.503
    tol: 0.032
    source: "Sec. II: 'r jumps from r = 0.503 to 0' (r = X in the symmetric states)"
    tol_reason: "as for fig2's r_before_split: |dr/dF| ~ 13 at F = 1.685 times half a paper step (0.0025)"
    applies_at: {N: 1000, P/K: 0.00015625, K_prime/K: 0}
  - quantity: cell_radius
    value: cell_radius_theory
    tol: 2.5e-5
    tol_unit: length
    source: "Sec. II: 'The two cells take a circular form of radius R' ~ P N^2 / (16 K pi^2)'; on the lattice exactly P / (4 K sin^2(2 pi / N))"
    tol_reason: "the movie ends at the relaxation criterion max|dr/dt| <= 1e-7 x force scale, unpolished; the slow breathing mode leaves ~2e-5 (N/1000) relative; 2.5e-5 R = 1e-4 at the paper's parameters"
