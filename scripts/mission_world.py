"""The scenario's world for the mission scripts (no ROS): the scenario and local planner files, the
obstacles as ellipsoids with the signed sphere-ellipsoid clearance of rattle_model/src/world.cpp, and
small helpers (a 4x4 solve, JSON-safe floats). Used by mission_record.py and the tests."""
import math
import os

import yaml

NAMES = ["m", "Ixx", "Iyy", "Izz"]

# ---------------------------------------------------------------------------------------------
# Scenario and settings


def load_scenario(path):
    with open(path) as f:
        sc = yaml.safe_load(f)
    robot_path = os.path.join(os.path.dirname(path), sc["robot_file"])
    with open(robot_path) as f:
        robot = yaml.safe_load(f)
    truth = dict(robot["inertial"])
    truth.update(sc.get("truth", {}) or {})
    sc["_truth_theta"] = [float(truth["mass"])] + [float(v) for v in truth["inertia_diag"]]
    sc["_radius"] = float(robot["collision_radius"])
    return sc


def load_local_planner_settings(path):
    """alpha, variance_floor[4] and the horizon N dt (s) of config/local_planner.yaml."""
    with open(path) as f:
        c = yaml.safe_load(f)
    w = c["information"]["weighting"]
    h = c["horizon"]
    return {"alpha": float(w["alpha"]), "variance_floor": [float(v) for v in w["variance_floor"]],
            "horizon_s": int(h["steps"]) * float(h["dt"])}


def scenario_obstacles(sc):
    """[(time_s, Ellipsoid)] of the scenario: the world's at 0, the insertions at their time."""
    out = [(0.0, Ellipsoid.from_yaml(o)) for o in (sc.get("world", {}).get("obstacles") or [])]
    for ins in sc.get("insertions") or []:
        out.append((float(ins["time"]), Ellipsoid.from_yaml(ins["obstacle"])))
    return out


# ---------------------------------------------------------------------------------------------
# Geometry: the signed sphere-ellipsoid clearance of rattle_model/src/world.cpp (Eberly).


def _rotate_inv(q, v):
    """R(q)^T v for a unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    x, y, z = -x, -y, -z  # conjugate
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx = y * v[2] - z * v[1]
    cy = z * v[0] - x * v[2]
    cz = x * v[1] - y * v[0]
    return (v[0] + 2.0 * (w * cx + y * cz - z * cy),
            v[1] + 2.0 * (w * cy + z * cx - x * cz),
            v[2] + 2.0 * (w * cz + x * cy - y * cx))


def _bisect_root(r, z, g):
    n = [r[i] * z[i] for i in range(len(r))]
    length = max(abs(v) for v in n)
    norm = length * math.sqrt(sum((v / length) ** 2 for v in n)) if length > 0.0 else 0.0
    s0 = z[-1] - 1.0
    s1 = 0.0 if g < 0.0 else norm - 1.0
    s = 0.0
    for _ in range(2000):
        s = 0.5 * (s0 + s1)
        if s == s0 or s == s1:
            break
        v = -1.0
        for i in range(len(r)):
            ratio = n[i] / (s + r[i])
            v += ratio * ratio
        if v > 0.0:
            s0 = s
        elif v < 0.0:
            s1 = s
        else:
            break
    return s


def _ellipse_distance(e0, e1, y0, y1):
    if y1 > 0.0:
        if y0 > 0.0:
            z0, z1 = y0 / e0, y1 / e1
            g = z0 * z0 + z1 * z1 - 1.0
            if g != 0.0:
                r0 = (e0 / e1) ** 2
                s = _bisect_root([r0, 1.0], [z0, z1], g)
                return math.hypot(r0 * y0 / (s + r0) - y0, y1 / (s + 1.0) - y1)
            return 0.0
        return abs(y1 - e1)
    numer0, denom0 = e0 * y0, e0 * e0 - e1 * e1
    if numer0 < denom0:
        xde0 = numer0 / denom0
        return math.hypot(e0 * xde0 - y0, e1 * math.sqrt(max(0.0, 1.0 - xde0 * xde0)))
    return abs(y0 - e0)


def _ellipsoid_distance(e, y):
    """Distance from y (first octant) to the ellipsoid with sorted axes e0 >= e1 >= e2."""
    if y[2] > 0.0:
        if y[1] > 0.0:
            if y[0] > 0.0:
                z = [y[i] / e[i] for i in range(3)]
                g = z[0] ** 2 + z[1] ** 2 + z[2] ** 2 - 1.0
                if g != 0.0:
                    r = [(e[0] / e[2]) ** 2, (e[1] / e[2]) ** 2, 1.0]
                    s = _bisect_root(r, z, g)
                    return math.sqrt(sum((r[i] * y[i] / (s + r[i]) - y[i]) ** 2 for i in range(3)))
                return 0.0
            return _ellipse_distance(e[1], e[2], y[1], y[2])
        if y[0] > 0.0:
            return _ellipse_distance(e[0], e[2], y[0], y[2])
        return abs(y[2] - e[2])
    denom0, denom1 = e[0] ** 2 - e[2] ** 2, e[1] ** 2 - e[2] ** 2
    numer0, numer1 = e[0] * y[0], e[1] * y[1]
    if numer0 < denom0 and numer1 < denom1:
        xde0, xde1 = numer0 / denom0, numer1 / denom1
        discr = 1.0 - xde0 * xde0 - xde1 * xde1
        if discr > 0.0:
            x = (e[0] * xde0, e[1] * xde1, e[2] * math.sqrt(discr))
            return math.sqrt((x[0] - y[0]) ** 2 + (x[1] - y[1]) ** 2 + x[2] ** 2)
    return _ellipse_distance(e[0], e[1], y[0], y[1])


class Ellipsoid:
    def __init__(self, oid, center, semi_axes, q_xyzw=(0.0, 0.0, 0.0, 1.0)):
        self.id = str(oid)
        self.center = tuple(float(v) for v in center)
        self.semi_axes = tuple(float(v) for v in semi_axes)
        n = math.sqrt(sum(float(v) ** 2 for v in q_xyzw)) or 1.0
        self.q = tuple(float(v) / n for v in q_xyzw)
        self.rotated = abs(self.q[3]) < 1.0 - 1e-15
        self.order = sorted(range(3), key=lambda i: -self.semi_axes[i])

    @staticmethod
    def from_yaml(o):
        return Ellipsoid(o.get("id", ""), o["center"], o["semi_axes"], o.get("orientation_xyzw", (0.0, 0.0, 0.0, 1.0)))

    def local(self, p):
        d = (p[0] - self.center[0], p[1] - self.center[1], p[2] - self.center[2])
        return _rotate_inv(self.q, d) if self.rotated else d

    def box_distance(self, p):
        """A lower bound on the distance from p to the ellipsoid: to its bounding box (0 inside it)."""
        y = self.local(p)
        return math.sqrt(sum(max(0.0, abs(y[i]) - self.semi_axes[i]) ** 2 for i in range(3)))

    def signed_distance(self, p):
        y = self.local(p)
        e = [self.semi_axes[i] for i in self.order]
        ya = [abs(y[i]) for i in self.order]
        d = _ellipsoid_distance(e, ya)
        inside = sum((y[i] / self.semi_axes[i]) ** 2 for i in range(3)) < 1.0
        return -d if inside else d


# ---------------------------------------------------------------------------------------------
# Linear algebra (4x4, no numpy needed)


def solve(A, b):
    """x with A x = b by Gaussian elimination with partial pivoting; None when singular."""
    n = len(b)
    M = [list(A[i]) + [b[i]] for i in range(n)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(M[r][c]))
        if not (abs(M[p][c]) > 0.0) or not math.isfinite(M[p][c]):
            return None
        M[c], M[p] = M[p], M[c]
        for r in range(c + 1, n):
            f = M[r][c] / M[c][c]
            for k in range(c, n + 1):
                M[r][k] -= f * M[c][k]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (M[r][n] - sum(M[r][k] * x[k] for k in range(r + 1, n))) / M[r][r]
    return x


def finite_or_none(v):
    """The value with every non-finite float replaced by None (valid JSON)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: finite_or_none(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite_or_none(x) for x in v]
    return v
