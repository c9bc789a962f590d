# One periodic orbit (hunting limit cycle) at a forward speed, solved there by Newton shooting,
# with its Floquet multipliers. The same names as the "orbits" of `hopf-wheelset orbit --json`.

float64 speed                   # forward speed V (m/s)
float64 gamma                   # reciprocal speed Gamma = f k/(m V) (1/s)
float64 gamma_ratio             # Gamma/Gamma0 = V0/V (dimensionless)
float64 epsilon                 # Weber's amplitude parameter of the orbit (dimensionless)
float64 period                  # period T (s)
float64 lateral_amplitude       # max|z| (dimensionless, y/b)
float64 lateral_velocity_amplitude  # max|dz/dt| (1/s)
float64 yaw_amplitude           # max|theta| (rad)
float64 yaw_rate_amplitude      # max|dtheta/dt| (rad/s)
Complex floquet_multiplier      # the non-trivial Floquet multiplier of largest modulus
Complex[4] multipliers          # all four Floquet multipliers, the trivial one (= 1) first
bool stable                     # every non-trivial multiplier inside the unit circle: a wheelset settles on it
float64[4] initial_state        # initial state (z, dz/dt, theta, dtheta/dt), z(0) = 0
uint32 iterations               # Newton iterations of the shooting
float64 residual                # closure |x(T; s) - s|/|s| (dimensionless)
Sample[] samples                # z, dz/dt, theta, dtheta/dt over one period, t from 0
float64 lateral_amplitude_m     # max|y| = b max|z| (m)
float64 flange_penetration_m    # max(max|y| - flange_clearance, 0) (m); 0 without a flange (flange_stiffness = 0)
