name: movie_neck
title: "Movie: the twisted spheroid (K' = K) open at phi0 = 0.9994 fold = 2.06 snaps shut at phi0 = 1.0188 fold = 2.10 (neck of width 0)"
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: neck
    kind: movie
    units: fold    # phi0 as multiples of the exact fold (2.061275 at the paper's parameters): right at any N
    parameter: phi0
    from_value: 0.9994
    to_value: 1.0188
    ramp_step: 0.01
    frames: 60
    spacing: motion
    snapshots: 6
expect:
  - quantity: held_start
    value: 0
    tol: 0
    source: "Fig. 5(b): the profile at phi0 = 2.06 is still open (the neck closes above it; exact fold 2.061275)"
    tol_reason: "yes/no"
  - quantity: held_end
    value: 1
    tol: 0
    source: "Sec. III: at the critical value 2.07 'a neck structure of width 0 appears at y = 0' (Fig. 5c)"
    tol_reason: "yes/no: the dynamics at phi0 = 2.10 (past the fold) end on the contact hold"
