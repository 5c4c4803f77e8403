"""The metrics the figures and the comparison read, by (name, stage) in metrics.json
(docs/formats.md). One place, so a renamed metric in `fineflow metrics` is one edit here.

Names as `fineflow metrics` writes them (docs/metrics.md);
stages are the case's snapshot stages (docs/case_files.md): `deposited` = start of spreading,
`blade_k`, `final`."""

# spreading sweep: bed quality on the final bed
PSI = ("psi", "final")                  # solid volume fraction, Eq. 14
XI = ("xi", "final")                    # surface roughness, Eq. 15-16
# the variant compared with the paper first, ours beside it (docs/metrics.md says why)
ALPHA = ("alpha_range", "final")        # coordination number over pairs within zmax (the paper's PFC contacts)
ALPHA_OVERLAP = ("alpha_overlap", "final")  # coordination number over overlapping contacts only
COVERAGE = ("coverage", "final")
PI = ("pi_uncorrected", "final")        # Eq. 18-20 as printed (the literal PI, compared with the paper)
PI_UNIFORM = ("pi_uncorrected_uniform", "final")  # the literal PI of a uniform pattern of the same N in the window
PI_CORRECTED = ("pi", "final")          # window-corrected: a uniform pattern gives 1 whatever N
COMOVING = ("comoving_fraction", "blade_3")  # pile fraction moving with the blade at mid-travel (3 of 6)

# force-ratio sweep and start of spreading
GAMMA_F = ("gamma_f", "deposited")      # Eq. 17
GAMMA_E = ("gamma_e", "deposited")      # Eq. 17, 21
LAMBDA = ("lambda", "deposited")        # coarse / fine count
RBAR_EQ = ("req_pairs_mean", "deposited")  # Rbar_eq of particle pairs (Eq. 22-24), m: compared with the paper
RBAR_EQ_WITH_BED = ("req_mean", "deposited")  # Rbar_eq of pairs and bed interactions (Req = R), m
REQ_HISTOGRAM = ("req_histogram", "deposited")  # series: x = Req (m), value = fraction

# gamma along the blade travel (Figure 17): stage deposited, then blade_1..blade_N
TRAVEL_STAGES = ["deposited"] + [f"blade_{k}" for k in range(1, 7)]

# repose
REPOSE_ANGLE = ("repose_angle_fit", "final")      # profile fit, deg
REPOSE_ANGLE_2H_D = ("repose_angle_2h_d", "final")  # atan(2H/D_base), deg
REPOSE_RETAINED = ("repose_retained_fraction", "final")  # clumping: fraction left within the cylinder's radius

# adhesion
CRITICAL_RADIUS = ("critical_radius", "final")    # escape test, m
CRITICAL_RADIUS_ERROR = ("critical_radius_relative_error", "final")  # simulated / Eq. 12 analytic - 1
ADHERED_MAX_DIAMETER = ("largest_adhered_diameter", "final")  # tap-off, m
ADHERED_HISTOGRAM = ("adhered_count", "final")   # series: x = diameter bin of the powder table (m), value = count
