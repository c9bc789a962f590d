# One periodic orbit of the continued branch (Newton shooting with pseudo-arclength continuation
# in Gamma, started from Weber's first points). Same names as the points of
# `hopf-wheelset branch --method continuation --json`.

float64 epsilon                 # Weber's amplitude parameter eps = p^T s (s: the orbit's initial state, p: Weber's unit direction; dimensionless)
float64 mu                      # mu = Gamma - Gamma0 (1/s)
float64 gamma                   # reciprocal speed Gamma (1/s)
float64 gamma_ratio             # Gamma/Gamma0 = V0/V (dimensionless)
float64 speed                   # forward speed V (m/s)
float64 period                  # period T (s)
float64 lateral_amplitude       # max|z| over one period (dimensionless, y/b)
float64 lateral_velocity_amplitude  # max|dz/dt| (1/s)
float64 yaw_amplitude           # max|theta| (rad)
float64 yaw_rate_amplitude      # max|dtheta/dt| (rad/s)
uint32 iterations               # Newton iterations of the corrector
bool converged                  # true for every reported point
float64 residual                # closure |x(T; s) - s|/|s| (dimensionless)
Complex floquet_multiplier      # the non-trivial Floquet multiplier of largest modulus
Complex[4] multipliers          # all four Floquet multipliers, the trivial one (= 1) first
bool stable                     # every non-trivial multiplier inside the unit circle
float64[4] initial_state        # initial state (z, dz/dt, theta, dtheta/dt), z(0) = 0
float64 step                    # arclength step that led to this point (scaled units)
float64 tangent_gamma           # dGamma/ds of the unit tangent (scaled); a sign change marks a fold
