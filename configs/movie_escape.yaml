name: movie_escape
title: "Movie: the open twisted spheroid (K' = K) at phi0 = 1.9 leaves its mirror symmetry in the full space and necks off centre"
model: {N: 1000, K: 64, P: 0.01, K_prime: 64, twist: true}
panels:
  - id: escape
    kind: movie
    parameter: phi0
    from_value: 1.9
    to_value: 1.9
    symmetry: none
    perturbation: mode
    amplitude: 1.0e-3
    frames: 80
    spacing: motion
    snapshots: 6
expect:
  - quantity: held_start
    value: 0
    tol: 0
    source: "Fig. 6a: at phi0 = 1.9 the symmetric twist state is open (below the fold 2.061)"
    tol_reason: "yes/no"
  - quantity: growth_rate
    value: leading_rate
    tol: 2.0e-5
    source: "linear theory: a perturbation along the leading full-space eigenmode grows at its eigenvalue"
    tol_reason: "least-squares slope of log|r - r_sym| over a 30-fold growth, nonlinear corrections ~ amplitude"
  - quantity: held_end
    value: 1
    tol: 0
    source: "the contact rule holds the chain off the axis: the escape ends held at off-centre necks"
    tol_reason: "yes/no"
  - quantity: winding_end.0
    value: winding_start.0
    tol: 1.0e-6
    source: "the axis is impenetrable: the winding of each arc about it is conserved (2 phi0 = 3.8)"
    tol_reason: "round-off of the azimuths summed along the arc"
  - quantity: winding_end.1
    value: winding_start.1
    tol: 1.0e-6
    source: "as above, the other arc"
    tol_reason: "as above"
