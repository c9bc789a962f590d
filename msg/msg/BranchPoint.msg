# One periodic orbit (hunting limit cycle) of Weber's branch, at amplitude parameter epsilon.
# Same names as the points of `hopf-wheelset branch --json`.

std_msgs/Header header          # stamp: when this point was computed
uint32 parameters_revision      # parameter set of the computation (see HopfPoint)
uint32 index                    # position in the sweep, from 0

float64 epsilon                 # amplitude parameter epsilon (dimensionless)
float64 mu                      # mu = Gamma - Gamma0 (1/s)
float64 gamma                   # reciprocal speed Gamma (1/s)
float64 gamma_ratio             # Gamma/Gamma0 = V0/V (dimensionless)
float64 speed                   # forward speed V (m/s)
float64 period                  # period T (s)
float64 lateral_amplitude       # max|z| over one period (dimensionless, y/b)
float64 lateral_velocity_amplitude  # max|dz/dt| (1/s)
float64 yaw_amplitude           # max|theta| (rad)
float64 yaw_rate_amplitude      # max|dtheta/dt| (rad/s)
uint32 iterations               # iterations of Weber's scheme (44) used
bool converged                  # true for every reported point
float64 residual                # final closure |x(T) - s|/|s| (dimensionless)
float64 contraction_rate        # observed ratio of successive updates of the iteration
Complex floquet_multiplier      # the non-trivial Floquet multiplier of largest modulus
Complex[4] multipliers          # all four Floquet multipliers, the trivial one (= 1) first
bool stable                     # every non-trivial multiplier inside the unit circle
float64[4] initial_state        # initial state s = (z, dz/dt, theta, dtheta/dt) of the orbit
float64[4] w                    # w of eq. (37) (same units as the state)
float64 eta                     # eta = mu/epsilon^2 (1/s)
float64 p_correction            # P = (T - T0)/epsilon^2 (s)
