# A time-stamped plan; header.stamp is the time of the first row. header.frame_id is the world.
Header header
string source                # "global", "local", "fallback", ...
uint32 plan_id               # increases with every new plan from the same source
TrajectoryPoint[] points
float64 stop_duration        # s; > 0: after the last row, a straight-line stop from its velocity at constant
                             # deceleration over this time, its force_world held (model/trajectory.h); 0: at rest
