"""What Ma et al. 2019 (Powder Technology) report, as docs/study.md's table "What the paper
reports" reads it from the paper's text and figure axes. These are for comparison only, never
for tuning. Axis ranges are the extent of the paper's plot axes, so "inside the range" is a weak
check; point values are read from the text."""
from __future__ import annotations

SOURCE = "Ma et al. 2019, Powder Technology (as tabulated in docs/study.md, 'What the paper reports')"

# Figure 13a: psi against Psi (fraction, not percent)
PSI_AXIS = (0.49, 0.53)
PSI_OPTIMUM_PERCENT = 1.5            # maximum at Psi ~ 1.5%
PSI_GAIN_AT_OPTIMUM = 0.009          # +0.9% relative to the baseline
PSI_CHANGE_AT_3P8 = -0.0556          # -5.56% relative to the baseline at Psi = 3.8%
# Figure 13b: xi
XI_AXIS = (0.14, 0.21)
XI_OPTIMUM_PERCENT = 1.5             # minimum at Psi ~ 1.5%
XI_CHANGE_AT_OPTIMUM = -0.18         # 18% below the baseline
# Figure 13c: alpha
ALPHA_AXIS = (5.4, 6.2)
ALPHA_DIP_PERCENT = (1.5, 2.5)       # dips in this interval, then rises linearly
# Figure 15: PI
PI_AXIS = (1.1, 1.8)                 # for Psi 0.5-4%, rising almost linearly
PI_AXIS_PSI = (0.5, 4.0)
# Figure 16: force and energy ratios against Psi (0-20%)
GAMMA_F_AXIS = (200.0, 500.0)
GAMMA_F_AT_TRANSITION = (4.0, 262.0)   # (Psi %, value)
GAMMA_E_AXIS = (5e-4, 12e-4)
GAMMA_E_AT_TRANSITION = (4.0, 6.4e-4)
# Figure 17: along the blade travel
GAMMA_F_TRAVEL = (190.0, 270.0)      # roughly constant
GAMMA_E_TRAVEL = (5e-4, 9e-4)        # rises
# Figure 18b: Rbar_eq falls linearly from ~18.5 um to ~14.5 um for Psi 0-4%
RBAR_EQ_LINE = ((0.0, 18.5e-6), (4.0, 14.5e-6))
# Figure 14e and the transition
TRANSITION_PERCENT = 4.0             # the pile clumps and moves with the blade
LAMBDA_AT_TRANSITION_MAX = 2.0       # lambda <~ 2 at the transition
# Figure 8 and Eq. 12
ADHERED_MAX_DIAMETER = 27e-6         # no adhering particle with d > 27 um
ADHERED_BREAK_DIAMETER = 20e-6       # a break near d ~ 20 um
CRITICAL_RADIUS_EQ12 = (0.71e-9, 10e-6)  # (z0, r): z0 <= 0.71 nm for r = 10 um
# Figure 5: repose
REPOSE_STATEMENT = "z0 = 0.5 nm: the heap clumps and fails to flow; z0 = 1.0 nm: flows"

# How close a point value must be to count as agreeing. The paper's numbers are single
# realisations read from figures, so the tolerance is wide; it is stated, not fitted.
POINT_TOLERANCE = 0.15               # relative
ESCAPE_TOLERANCE = 0.02             # simulated escape radius vs Eq. 12 (docs/study.md, Case 3, (a))
OPTIMUM_TOLERANCE_PERCENT = 0.5      # the optimum's Psi within +-0.5 percentage points (one sweep step)
