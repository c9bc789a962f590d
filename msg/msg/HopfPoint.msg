# The Hopf point of the wheelset: the critical speed V0 at which hunting sets in, with the
# quantities of the paper's linear analysis. Same names as `hopf-wheelset hopf --json`.

std_msgs/Header header         # stamp: when the computation finished

# The parameter set this was computed from.
uint32 parameters_revision     # 0 for the start-up set, +1 for every accepted parameter change
uint64 parameters_hash         # FNV-1a 64 of the parameter values (the little-endian bytes of each value's IEEE-754 bits, in parameter_names order)
string[] parameter_names       # every node parameter, in `hopf-wheelset params` order
float64[] parameter_values     # their values (SI units as listed by `hopf-wheelset params`)

float64 gamma0                 # reciprocal speed at the bifurcation, Gamma0 (1/s)
float64 beta                   # angular frequency of the critical pair (rad/s)
float64 period0                # period of the linear oscillation at onset, T0 = 2 pi/beta (s)
float64 critical_speed         # critical speed V0 = f k/(m Gamma0) (m/s)
float64 alpha_prime            # alpha' = Re delta'(0) = d Re(critical eigenvalue)/d mu at mu = Gamma - Gamma0 = 0, eq. (12) (dimensionless); < 0: unstable above V0
float64 beta_prime             # beta' = Im delta'(0), eq. (12) (dimensionless)
Complex[4] eigenvalues         # eigenvalues of A0 (1/s): i beta, -i beta, then the fast pair
float64 c1                     # c1 of eq. (62) (dimensionless)
float64 criterion_64           # the paper's stability expression (64) (only its sign matters); > 0: stable orbits
float64 p3_bound_ratio         # bound (76): p3 < p3_bound_ratio h3 (or > when p3_bound_upper is false)
bool p3_bound_upper            # whether (76) is an upper bound on p3
float64 first_lyapunov         # first Lyapunov coefficient l1 (dimensionless); < 0: supercritical
bool supercritical             # l1 < 0: stable orbits bifurcate at speeds above V0
float64 eta0                   # leading-order mu(epsilon)/epsilon^2 predicted by l1 (1/s)
float64 lateral_amplitude_per_epsilon  # leading-order max|z|/epsilon (dimensionless)

# Which results of this parameter revision are valid. ~/hopf_point is published as soon as the
# Hopf point is known (all three PENDING), and again as each result is published or fails.
# Inside Branch and ContinuedBranch: the state when that message was published.
ResultStatus branch_status             # ~/branch (Weber's branch)
ResultStatus continued_branch_status   # ~/continued_branch (what ~/get_orbit answers from)
ResultStatus time_series_status        # ~/time_series
