"""The metrics the figures and the comparison read, by (name, stage) in metrics.json
(docs/formats.md). One place, so a renamed metric in `fineflow metrics` is one edit here.

Names as `fineflow metrics` writes them (docs/metrics.md);
stages are the case's snapshot stages (docs/case_files.md): `deposited` = start of spreading,
`blade_k`, `final`."""

# spreading sweep: bed quality on the final bed
PSI = ("psi", "final")                  # solid volume fraction, Eq. 14
XI = ("xi", "final")                    # surface roughness, Eq. 15-16
ALPHA = ("alpha", "final")              # coordination number
COVERAGE = ("coverage", "final")
PI = ("pi", "final")                    # Eq. 18-20, window-corrected (a Poisson pattern gives 1)
COMOVING = ("comoving_fraction", "blade_3")  # pile fraction moving with the blade at mid-travel (3 of 6)

# force-ratio sweep and start of spreading
GAMMA_F = ("gamma_f", "deposited")      # Eq. 17
GAMMA_E = ("gamma_e", "deposited")      # Eq. 17, 21
LAMBDA = ("lambda", "deposited")        # coarse / fine count
RBAR_EQ = ("req_mean", "deposited")     # Rbar_eq, Eq. 23-24, m
REQ_HISTOGRAM = ("req_histogram", "deposited")  # series: x = Req (m), value = fraction

# gamma along the blade travel (Figure 17): stage deposited, then blade_1..blade_N
TRAVEL_STAGES = ["deposited"] + [f"blade_{k}" for k in range(1, 7)]

# repose
REPOSE_ANGLE = ("repose_angle_fit", "final")      # profile fit, deg
REPOSE_ANGLE_2H_D = ("repose_angle_2h_d", "final")  # atan(2H/D_base), deg

# adhesion
CRITICAL_RADIUS = ("critical_radius", "final")    # escape test, m
CRITICAL_RADIUS_ERROR = ("critical_radius_relative_error", "final")  # simulated / Eq. 12 analytic - 1
ADHERED_MAX_DIAMETER = ("largest_adhered_diameter", "final")  # tap-off, m
ADHERED_HISTOGRAM = ("adhered_count", "final")   # series: x = diameter bin of the powder table (m), value = count
