"""Messages and waiting shared by the local planner rostests (ISS two-walls start, attitude held)."""
import rospy
from nav_msgs.msg import Odometry
from rattle.msg import ParameterEstimate, Trajectory, TrajectoryPoint

Q = (0.0, 0.0, -0.7071068, 0.7071068)  # x, y, z, w
START = (10.8, -9.6, 4.8)


def odometry(position, frame="world"):
    """Odometry at rest at `position`, attitude Q, stamped now."""
    m = Odometry()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = frame
    m.child_frame_id = "body"
    m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z = position
    o = m.pose.pose.orientation
    o.x, o.y, o.z, o.w = Q
    return m


def estimate(var_m=15.0, mass=15.0):
    """The estimator's prior (inertia 0.1 kg m^2, variances 0.005) with mass variance var_m."""
    m = ParameterEstimate()
    m.header.stamp = rospy.Time.now()
    m.mass = mass
    m.inertia = [0.1, 0.1, 0.1]
    cov = [0.0] * 16
    for i, v in enumerate([var_m, 0.005, 0.005, 0.005]):
        cov[5 * i] = v
    m.covariance = cov
    return m


def global_plan(speed=0.01, rows=60):
    """A straight global plan from START towards the first slalom corner, rows 0.5 s apart."""
    m = Trajectory()
    m.header.stamp = rospy.Time.now()
    m.header.frame_id = "world"
    m.source = "global"
    for i in range(rows):
        p = TrajectoryPoint()
        p.time_from_start = rospy.Duration(0.5 * i)
        p.position.x = START[0] - speed * 0.5 * i
        p.position.y = START[1] + speed * 0.5 * i
        p.position.z = START[2]
        p.velocity.x, p.velocity.y = -speed, speed
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = Q
        m.points.append(p)
    return m


def wait_for(lock, cond, timeout, period=0.02):
    """Polls cond() under lock until it holds (True) or `timeout` s of ROS time pass (False)."""
    end = rospy.Time.now() + rospy.Duration(timeout)
    while not rospy.is_shutdown() and rospy.Time.now() < end:
        with lock:
            if cond():
                return True
        rospy.sleep(period)
    return False
