# Direct simulation of the wheelset at one forward speed (parameter simulation_speed), from a
# small lateral disturbance z(0) = simulation_initial_z: it decays below the critical speed and
# grows onto the hunting limit cycle above it. Near V0 both are very slow (rate alpha' mu, about
# 1e-5 1/s at the default 3.3 m/s): the default 60 s looks like a constant-amplitude oscillation.
# Same names as `hopf-wheelset simulate --json`.

std_msgs/Header header          # stamp: when the simulation finished
uint32 parameters_revision      # parameter set of the computation (see HopfPoint)
float64 speed                   # forward speed V (m/s)
float64 gamma                   # reciprocal speed Gamma = f k/(m V) (1/s)
float64 duration                # simulated duration (s)
float64 critical_speed          # V0 of the same parameter set (m/s), for reference
float64[4] initial_state        # (z, dz/dt, theta, dtheta/dt) at t = 0
Sample[] samples                # at t = duration i/(n - 1), i = 0 .. n-1
ResultStatus status             # VALID, or FAILED for parameters_revision (then samples is empty)
