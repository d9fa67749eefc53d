# Information content and solver outcome of one local plan (rattle_local_planner), published on
# rattle/local_plan_info next to the plan itself on rattle/local_plan.
Header header                  # stamp = start time of the plan it describes; frame_id = world
uint32 plan_id                 # plan_id of that rattle/Trajectory
string source                  # "local" (a planned trajectory) or "fallback" (the global plan's segment)
string status                  # solved | solved_acceptable | timeout_feasible | failed_feasible |
                               # timeout_no_feasible | failed_no_feasible | cancelled | invalid_input
string message                 # solver or validation detail
float64[4] fisher_diag         # diag(F) of the plan, order [m, Ixx, Iyy, Izz], units kg^-2, (kg m^2)^-2
float64[4] gamma               # information weights Gamma used
float64[4] prior_variance      # diag(P) of the estimate used, SI^2
float64[4] predicted_variance  # diag((P^-1 + F)^-1) after flying the plan, SI^2
float64 solve_time_ms          # wall clock of the solve
uint32 iterations              # Ipopt iterations
float64 kkt_error              # Ipopt's unscaled overall NLP error at the returned point
float64 objective
bool warm_started
