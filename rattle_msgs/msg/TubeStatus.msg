# State of the robust tube MPC (rattle_tube_mpc_node), published every MPC step.
# Frames: world for every vector; per-axis arrays are ordered [x, y, z].
Header header
uint8 OK = 0
uint8 REDUCED_COVERAGE = 1     # W covers only m_hat +- coverage_sigma sigma (see reason)
uint8 NO_TUBE = 2              # no certified tube: zero force
uint8 INVALID_INPUT = 3        # odometry stale or non-finite: zero force, holding
uint8 QP_NOT_OPTIMAL = 4       # iteration limit: the feasible iterate was applied
uint8 status
string mode                    # "tracking local", "tracking global", "holding", "stopped"
string reason                  # why, when not OK; last tube update failure if any

# Estimate used by the tube and the nominal model
float64 mass_hat               # kg
float64 mass_sigma             # kg
float64 mass_low               # kg, m_hat - coverage_sigma sigma (clamped)
float64 coverage_sigma         # k' actually covered by W
uint64 tube_updates
uint64 recentre_count          # times x - z left Z and the nominal state was moved

# Control of this step (world frame)
geometry_msgs/Point nominal_position      # z0, m
geometry_msgs/Vector3 nominal_velocity    # z0, m/s
geometry_msgs/Vector3 v                   # nominal MPC input, N
geometry_msgs/Vector3 u_anc               # K (x - z0), N
geometry_msgs/Vector3 force               # v + u_anc, N
geometry_msgs/Vector3 error_position      # x - z0, m
geometry_msgs/Vector3 error_velocity      # x - z0, m/s

# Tube (per world axis)
float64[3] k_position          # K = [k_position, k_velocity] (u_anc = K e), N/m
float64[3] k_velocity          # N/(m/s)
float64[3] force_max           # F_max, N
float64[3] input_tightening    # h_Z(K'), N
float64[3] tightened_force_max # F_max - h_Z(K'), N
float64[3] w_position          # W half-width, m
float64[3] w_velocity          # W half-width, m/s
float64[3] z_position          # half-width of Z along position, m
float64[3] z_velocity          # half-width of Z along velocity, m/s
int32[3] mrpi_terms            # s of Algorithm 1
float64[3] mrpi_alpha          # certified alpha < 1
float64 mrpi_epsilon           # relative to W
TubePolygon[3] z_polygon       # Z in the (position, velocity) error plane of each axis, simplified for display:
                               # a subset of its vertices, every vertex of Z within 1e-3 of the extent of it

# Timing
float64 solve_ms
uint32 qp_iterations
