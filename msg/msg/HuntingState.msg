# The hunting state at the current forward speed (issue 13): is the straight run stable here,
# bistable (a disturbance can start flange hunting that does not die out) or hunting, and with
# what amplitude and frequency. Published on ~/hunting_state for every speed sample received on
# ~/forward_speed or ~/odom (up to hunting_state_rate per second, the latest sample wins), from
# the cached branch of ~/critical_speeds by interpolation along it; each interpolated quantity
# carries its error bound. The model is symmetric in the direction of travel: speed is |V|.

uint8 STABLE=0                   # below the nonlinear critical speed: no stable hunting orbit; every disturbance dies out
uint8 BISTABLE=1                 # between the nonlinear critical speed and V0: the straight run is stable, but a disturbance beyond threshold_lateral_amplitude starts hunting that does not die out
uint8 HUNTING=2                  # at or above V0: the straight run is unstable, the wheelset hunts
uint8 UNKNOWN=3                  # no valid branch for the current parameter revision (its computation failed or is not done): numbers NaN
uint8 UNRESOLVED=4               # below V0, but the nonlinear critical speed is not resolved: the Hopf point is subcritical and every orbit of the computed branch is unstable (it ended, e.g. at V0/max_speed_ratio, before its fold). Linearly stable, but a disturbance beyond threshold_lateral_amplitude need not die out, and whether a stable hunting orbit exists here is not known: not STABLE

std_msgs/Header header             # stamp: the input's (nav_msgs/Odometry header), or when a std_msgs/Float64 sample was received; frame_id: the input's
string source                      # the input the sample came from: forward_speed | odom
float64 measured_speed             # the sample as received (m/s, signed: negative is running backwards)
float64 speed                      # |measured_speed| (m/s): what the state is for
float64 linear_critical_speed      # V0 (m/s)
float64 nonlinear_critical_speed   # (m/s); NaN when the branch has no stable orbit (UNRESOLVED below V0)
uint8 regime                       # STABLE, BISTABLE, HUNTING, UNKNOWN or UNRESOLVED
float64 margin                     # nonlinear_critical_speed - speed (m/s): > 0 below it; NaN when there is none
bool has_orbit                     # a stable hunting orbit exists at this speed on the computed branch (BISTABLE or HUNTING within it); false: the amplitudes below are NaN
float64 lateral_amplitude          # max|y| of that orbit (m) (the largest if several are stable)
float64 yaw_amplitude              # its max|theta| (rad)
float64 period                     # its period (s)
float64 frequency                  # 1/period (Hz)
float64 lateral_amplitude_error    # bound on the interpolation error of lateral_amplitude (m)
float64 yaw_amplitude_error        # bound on that of yaw_amplitude (rad)
float64 period_error               # bound on that of period (s)
float64 threshold_lateral_amplitude  # BISTABLE: max|y| of the unstable orbit (m), the size of disturbance that starts hunting; UNRESOLVED: that of the branch's smallest unstable orbit at this speed, if the branch reaches it; NaN otherwise
uint32 parameters_revision         # parameter set of the branch used (see HopfPoint)
uint32 latest_revision             # newest accepted parameter revision; > parameters_revision: its branch is being computed and this state is from the older one
