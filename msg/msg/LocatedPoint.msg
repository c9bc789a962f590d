# A special point of the flanged branch (a fold, a real multiplier through +1 or -1, a torus),
# located on the branch's mesh and confirmed on that mesh refined x2 and x4 (more while the
# accuracy_tolerance asks for it), with its error estimates; values are given to the digits
# their errors support. The same names as the "special_points" of
# `hopf-wheelset critical-speeds --json` (orbit fields flattened, SI amplitudes added).

string kind                     # fold | branch_point | period_doubling | torus
uint32 index                    # index in the branch of the orbit after it
float64 speed                   # forward speed V there (m/s), extrapolated from the refined meshes
float64 speed_error             # its error estimate (m/s)
float64 bisection_speed         # for a fold: the extremum of V along the same sections by golden-section search on the branch's mesh, an independent location (m/s, to that mesh's accuracy); NaN for other kinds
float64 period                  # period T of the orbit there (s), extrapolated the same way
float64 period_error            # its error estimate (s)
float64 lateral_amplitude       # max|z| (dimensionless, y/b)
float64 lateral_amplitude_m     # max|y| = b max|z| (m)
float64 flange_penetration_m    # max(max|y| - flange_clearance, 0) (m); 0 without a flange
float64 yaw_amplitude           # max|theta| (rad)
Complex floquet_multiplier      # the non-trivial Floquet multiplier of largest modulus
Complex[4] multipliers          # all four Floquet multipliers, the trivial one (= 1) first
float64 test_function           # the test function there (zero to the location's accuracy)
bool stable_after               # stability of the branch after it
