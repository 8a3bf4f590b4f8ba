//! Rotation maths shared by the codec and the emulator: quaternions `[w, x, y, z]`, Euler
//! angles `[azimuth, elevation, roll]` in degrees with R = Rz(az)·Ry(el)·Rx(roll), and the
//! receiver's axes (the columns of R). Plain `f64` arrays; nothing here knows the wire.

/// A unit quaternion, scalar first.
pub type Quat = [f64; 4];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

/// Hamilton product `a · b` (apply `b` first, then `a`).
pub fn quat_mul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Scales `q` to unit length; a zero or non-finite quaternion becomes the identity, so a
/// corrupt record can never produce NaN downstream.
pub fn normalize(q: Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_finite() && n > 1e-9 {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    } else {
        IDENTITY
    }
}

/// Rotation of `angle_deg` about a unit axis.
pub fn quat_from_axis_angle(axis: [f64; 3], angle_deg: f64) -> Quat {
    let h = angle_deg.to_radians() / 2.0;
    let s = h.sin();
    [h.cos(), axis[0] * s, axis[1] * s, axis[2] * s]
}

/// Quaternion of R = Rz(az)·Ry(el)·Rx(roll), angles in degrees.
pub fn quat_from_euler_deg(e: [f64; 3]) -> Quat {
    let z = quat_from_axis_angle([0.0, 0.0, 1.0], e[0]);
    let y = quat_from_axis_angle([0.0, 1.0, 0.0], e[1]);
    let x = quat_from_axis_angle([1.0, 0.0, 0.0], e[2]);
    normalize(quat_mul(quat_mul(z, y), x))
}

/// The rotation matrix's columns: the receiver's x, y, z axes in source coordinates.
pub fn axes_from_quat(q: Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = normalize(q);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ],
        [
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ],
        [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// Euler angles (degrees) of `q` for R = Rz(az)·Ry(el)·Rx(roll).
pub fn euler_deg_from_quat(q: Quat) -> [f64; 3] {
    let [c0, c1, c2] = axes_from_quat(q);
    // R[row][col] = c{col}[row].
    let az = c0[1].atan2(c0[0]);
    let el = (-c0[2]).clamp(-1.0, 1.0).asin();
    let roll = c1[2].atan2(c2[2]);
    [az.to_degrees(), el.to_degrees(), roll.to_degrees()]
}

/// Quaternion from the receiver's axes (columns of R); Shepperd's method, robust near 180°.
pub fn quat_from_axes(axes: [[f64; 3]; 3]) -> Quat {
    let m = |r: usize, c: usize| axes[c][r];
    let trace = m(0, 0) + m(1, 1) + m(2, 2);
    let q = if trace > 0.0 {
        let s = (trace + 1.0).sqrt() * 2.0;
        [
            s / 4.0,
            (m(2, 1) - m(1, 2)) / s,
            (m(0, 2) - m(2, 0)) / s,
            (m(1, 0) - m(0, 1)) / s,
        ]
    } else if m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2) {
        let s = (1.0 + m(0, 0) - m(1, 1) - m(2, 2)).max(0.0).sqrt() * 2.0;
        [
            (m(2, 1) - m(1, 2)) / s,
            s / 4.0,
            (m(0, 1) + m(1, 0)) / s,
            (m(0, 2) + m(2, 0)) / s,
        ]
    } else if m(1, 1) > m(2, 2) {
        let s = (1.0 + m(1, 1) - m(0, 0) - m(2, 2)).max(0.0).sqrt() * 2.0;
        [
            (m(0, 2) - m(2, 0)) / s,
            (m(0, 1) + m(1, 0)) / s,
            s / 4.0,
            (m(1, 2) + m(2, 1)) / s,
        ]
    } else {
        let s = (1.0 + m(2, 2) - m(0, 0) - m(1, 1)).max(0.0).sqrt() * 2.0;
        [
            (m(1, 0) - m(0, 1)) / s,
            (m(0, 2) + m(2, 0)) / s,
            (m(1, 2) + m(2, 1)) / s,
            s / 4.0,
        ]
    };
    normalize(q)
}

/// Normalised linear interpolation along the shorter arc; enough for densely keyed motion.
pub fn nlerp(a: Quat, b: Quat, t: f64) -> Quat {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    let s = if dot < 0.0 { -1.0 } else { 1.0 };
    normalize([
        a[0] + (s * b[0] - a[0]) * t,
        a[1] + (s * b[1] - a[1]) * t,
        a[2] + (s * b[2] - a[2]) * t,
        a[3] + (s * b[3] - a[3]) * t,
    ])
}

/// Angle in degrees between two rotations (0 when they are the same, whatever the sign of q).
pub fn angle_between_deg(a: Quat, b: Quat) -> f64 {
    let (a, b) = (normalize(a), normalize(b));
    let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]).abs();
    2.0 * dot.min(1.0).acos().to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trips_through_quaternion_and_axes() {
        for e in [[30.0, 20.0, -45.0], [-170.0, 80.0, 10.0], [0.0, 0.0, 0.0]] {
            let q = quat_from_euler_deg(e);
            let back = euler_deg_from_quat(q);
            for i in 0..3 {
                assert!((back[i] - e[i]).abs() < 1e-9, "{e:?} -> {back:?}");
            }
            assert!(angle_between_deg(quat_from_axes(axes_from_quat(q)), q) < 1e-6);
        }
    }

    #[test]
    fn azimuth_alone_turns_x_towards_y() {
        let axes = axes_from_quat(quat_from_euler_deg([90.0, 0.0, 0.0]));
        assert!((axes[0][1] - 1.0).abs() < 1e-12);
    }
}
