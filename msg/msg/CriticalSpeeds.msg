# The critical speeds (issue 11), as `hopf-wheelset critical-speeds --json`: the linear critical
# speed V0 (the Hopf point: the straight run loses stability), the nonlinear critical speed (the
# lowest speed with a stable hunting orbit: the one railway stability is certified by) and the
# bistable range between them, where the straight run is stable but a large enough disturbance
# starts hunting that does not die out. Computed from the branch continued on the contact-resolving
# mesh (with the flange when flange_stiffness > 0; the same computation on the flange-free model
# otherwise), with its located folds and multiplier crossings. All speeds in m/s.

std_msgs/Header header              # stamp: when the computation finished
uint32 parameters_revision          # parameter set (see HopfPoint)
uint64 parameters_hash              # its hash (see HopfPoint)
bool flange                         # flange_stiffness > 0: the branch is the flanged one
float64 linear_critical_speed       # V0 (m/s)
bool has_nonlinear_critical_speed   # false: not resolved (nonlinear_critical_speed NaN): the Hopf point is subcritical and every orbit of the computed branch, down to branch_min_speed, is unstable; it ended (see end) before any stable orbit was found. Not "no bistability": follow the branch further (max_speed_ratio for end = max_speed_ratio)
float64 nonlinear_critical_speed    # lowest speed with a stable periodic orbit (m/s, to the digits its error supports); V0 for a supercritical Hopf point with no fold below it
float64 nonlinear_critical_speed_error  # its error estimate (m/s): the located point's (from meshes refined x1, x2, x4), 1e-12 V0 for the Hopf point; NaN when a computed orbit sets it or there is none
string nonlinear_from               # what sets it: hopf | fold | point (a computed orbit) | another special kind | unresolved
bool bistable                       # nonlinear_critical_speed < V0: a bistable range exists (false with has_nonlinear_critical_speed false: unknown, not absent)
float64 bistable_min_speed          # lower end of the bistable range (m/s; NaN when not bistable)
float64 bistable_max_speed          # upper end (= V0, m/s; NaN when not bistable)
LocatedPoint[] special_points       # the located folds and multiplier crossings, in order along the branch
uint32 branch_points                # orbits computed along the branch
string end                          # why the branch ended: max_speed_ratio | max_lateral_amplitude | max_points | step_too_small
float64 branch_min_speed            # lowest forward speed of any orbit on the computed branch (m/s; NaN when FAILED): with has_nonlinear_critical_speed false, every orbit down to it is unstable
float64 compute_time                # wall-clock time of the branch and its located points (s)
ResultStatus status                 # VALID, or FAILED for parameters_revision (then no numbers: NaN and empty)
