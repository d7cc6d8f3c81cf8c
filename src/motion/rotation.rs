//! Rotation maths for channel values in degrees: a fast, accurate batch sine/cosine for forward
//! kinematics and conversions between rotation channels and quaternions.

use glam::{EulerRot, Quat};

const ROUNDING_MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding and subtracting rounds to integer.

/// Writes the sine and cosine of half of each angle (degrees) into `sines` and `cosines`.
///
/// Branch-free so the compiler vectorises it; the error against `f64` maths is below 4e-7 (far below the precision of
/// any capture file) for angles up to a million degrees. The three slices must have the same length.
pub fn half_angle_sin_cos(angles_degrees: &[f32], sines: &mut [f32], cosines: &mut [f32]) {
    const LANES: usize = 8;
    let length = angles_degrees.len().min(sines.len()).min(cosines.len());
    let (angles, sines, cosines) = (
        &angles_degrees[..length],
        &mut sines[..length],
        &mut cosines[..length],
    );
    let whole = length / LANES * LANES;
    // Fixed-size lanes let the compiler keep the polynomial in vector registers.
    for ((angle_lanes, sine_lanes), cosine_lanes) in angles[..whole]
        .chunks_exact(LANES)
        .zip(sines[..whole].chunks_exact_mut(LANES))
        .zip(cosines[..whole].chunks_exact_mut(LANES))
    {
        let angle_lanes: &[f32; LANES] = angle_lanes.try_into().expect("exact chunk");
        let (sine_out, cosine_out) = half_angle_sin_cos_lanes(angle_lanes);
        sine_lanes.copy_from_slice(&sine_out);
        cosine_lanes.copy_from_slice(&cosine_out);
    }
    for index in whole..length {
        (sines[index], cosines[index]) = half_angle_sin_cos_one(angles[index]);
    }
}

/// [`half_angle_sin_cos_one`] on eight lanes, written stage by stage so each stage is one
/// vector operation.
#[inline(always)]
fn half_angle_sin_cos_lanes(angles: &[f32; 8]) -> ([f32; 8], [f32; 8]) {
    let shifted: [f32; 8] = std::array::from_fn(|i| angles[i] * (0.5 / 90.0) + ROUNDING_MAGIC);
    let quadrant: [u32; 8] = std::array::from_fn(|i| shifted[i].to_bits() & 3);
    let t: [f32; 8] = std::array::from_fn(|i| {
        (angles[i] * 0.5 - (shifted[i] - ROUNDING_MAGIC) * 90.0) * (std::f32::consts::PI / 180.0)
    });
    let t2: [f32; 8] = std::array::from_fn(|i| t[i] * t[i]);
    let sin_reduced: [f32; 8] = std::array::from_fn(|i| {
        let t2 = t2[i];
        t[i] * (1.0 + t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0))))
    });
    let cos_reduced: [f32; 8] = std::array::from_fn(|i| {
        let t2 = t2[i];
        1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40_320.0))))
    });
    let swap: [u32; 8] = std::array::from_fn(|i| 0u32.wrapping_sub(quadrant[i] & 1));
    let sines = std::array::from_fn(|i| {
        let (s, c) = (sin_reduced[i].to_bits(), cos_reduced[i].to_bits());
        let first = (s & !swap[i]) | (c & swap[i]);
        f32::from_bits(first ^ ((quadrant[i] & 2) << 30))
    });
    let cosines = std::array::from_fn(|i| {
        let (s, c) = (sin_reduced[i].to_bits(), cos_reduced[i].to_bits());
        let second = (c & !swap[i]) | (s & swap[i]);
        f32::from_bits(second ^ ((quadrant[i].wrapping_add(1) & 2) << 30))
    });
    (sines, cosines)
}

/// Sine and cosine of half an angle given in degrees (see [`half_angle_sin_cos`]).
#[inline(always)]
pub fn half_angle_sin_cos_one(angle_degrees: f32) -> (f32, f32) {
    let half_degrees = angle_degrees * 0.5;
    // Reduce to [-45, 45] degrees by whole quarter turns.
    let shifted = half_degrees * (1.0 / 90.0) + ROUNDING_MAGIC;
    // The nearest whole number of quarter turns sits in the low mantissa bits of `shifted`.
    let quadrant = shifted.to_bits() & 3;
    let quarter_turns = shifted - ROUNDING_MAGIC;
    let reduced_radians = (half_degrees - quarter_turns * 90.0) * (std::f32::consts::PI / 180.0);
    let t2 = reduced_radians * reduced_radians;
    let sin_reduced =
        reduced_radians * (1.0 + t2 * (-1.0 / 6.0 + t2 * (1.0 / 120.0 + t2 * (-1.0 / 5040.0))));
    let cos_reduced =
        1.0 + t2 * (-0.5 + t2 * (1.0 / 24.0 + t2 * (-1.0 / 720.0 + t2 * (1.0 / 40_320.0))));
    // Quadrant q: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s) for q = 0, 1, 2, 3.
    let swap_mask = 0u32.wrapping_sub(quadrant & 1);
    let (s_bits, c_bits) = (sin_reduced.to_bits(), cos_reduced.to_bits());
    let first = (s_bits & !swap_mask) | (c_bits & swap_mask);
    let second = (c_bits & !swap_mask) | (s_bits & swap_mask);
    let sin_sign = (quadrant & 2) << 30;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 30;
    (
        f32::from_bits(first ^ sin_sign),
        f32::from_bits(second ^ cos_sign),
    )
}

/// The quaternion of one rotation channel from its half-angle sine and cosine.
#[inline(always)]
pub fn axis_quat(axis: usize, half_sin: f32, half_cos: f32) -> Quat {
    match axis {
        0 => Quat::from_xyzw(half_sin, 0.0, 0.0, half_cos),
        1 => Quat::from_xyzw(0.0, half_sin, 0.0, half_cos),
        _ => Quat::from_xyzw(0.0, 0.0, half_sin, half_cos),
    }
}

/// The rotation of channels listed in order, each `(axis, degrees)`: `R(first) * R(second) ...`.
pub fn quat_from_rotation_channels(channels: &[(usize, f32)]) -> Quat {
    channels
        .iter()
        .fold(Quat::IDENTITY, |rotation, &(axis, degrees)| {
            let (sine, cosine) = half_angle_sin_cos_one(degrees);
            rotation * axis_quat(axis, sine, cosine)
        })
}

/// Angles in degrees for three distinct axes in the listed order whose product is `rotation`.
///
/// Of the equivalent angle sets, the one nearest `near_degrees` (per angle, by whole turns) is
/// returned, so that a sequence of rotations keeps continuous channel curves.
pub fn rotation_channels_from_quat(
    axes: [usize; 3],
    rotation: Quat,
    near_degrees: [f32; 3],
) -> Option<[f32; 3]> {
    let order = match axes {
        [0, 1, 2] => EulerRot::XYZ,
        [0, 2, 1] => EulerRot::XZY,
        [1, 0, 2] => EulerRot::YXZ,
        [1, 2, 0] => EulerRot::YZX,
        [2, 0, 1] => EulerRot::ZXY,
        [2, 1, 0] => EulerRot::ZYX,
        _ => return None,
    };
    let (a, b, c) = rotation.to_euler(order);
    let mut degrees = [a.to_degrees(), b.to_degrees(), c.to_degrees()];
    for (angle, near) in degrees.iter_mut().zip(near_degrees) {
        *angle += whole_turns(near - *angle) * 360.0;
    }
    Some(degrees)
}

/// `degrees` in whole turns, rounded to the nearest (halves away from zero): exactly
/// `(degrees / 360.0).round()`, without the call into the maths library that rounding costs
/// on baseline x86-64 (inverse kinematics rounds 18 angles a leg solve).
pub fn whole_turns(degrees: f32) -> f32 {
    let turns = degrees / 360.0;
    // Beyond 2^23 every f32 is whole; NaN and infinities fall through too.
    if turns.is_nan() || turns.abs() >= 8_388_608.0 {
        return turns.round();
    }
    // Exact, and signed like `turns` (-0.4 rounds to -0.0): `turns` with its fraction's bits
    // dropped.
    let truncated = (turns as i32 as f32).copysign(turns);
    let fraction = turns - truncated;
    if fraction >= 0.5 {
        truncated + 1.0
    } else if fraction <= -0.5 {
        truncated - 1.0
    } else {
        truncated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_sine_and_cosine_match_f64_maths() {
        let angles: Vec<f32> = (-200_000..200_000).map(|i| i as f32 * 0.37).collect();
        let mut sines = vec![0.0; angles.len()];
        let mut cosines = vec![0.0; angles.len()];
        half_angle_sin_cos(&angles, &mut sines, &mut cosines);
        for ((&angle, &sine), &cosine) in angles.iter().zip(&sines).zip(&cosines) {
            let half_radians = (angle as f64 * 0.5).to_radians();
            assert!(
                (sine as f64 - half_radians.sin()).abs() < 4e-7,
                "sin at {angle}"
            );
            assert!(
                (cosine as f64 - half_radians.cos()).abs() < 4e-7,
                "cos at {angle}"
            );
        }
    }

    #[test]
    fn whole_turns_round_like_the_maths_library() {
        let mut values: Vec<f32> = (-20_000..20_000).map(|i| i as f32 * 9.0).collect();
        values.extend((-1000..1000).map(|i| i as f32 * 0.37 + 0.001));
        values.extend([
            180.0,
            -180.0,
            540.0,
            -540.0,
            179.99998,
            -179.99998,
            0.0,
            -0.0,
            3.0e9,
            -3.0e9,
            8_388_607.5 * 360.0,
            -8_388_607.5 * 360.0,
            8_388_608.0 * 360.0,
            -8_388_608.0 * 360.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            1.0e-40,
            -1.0e-40,
            f32::MAX,
            f32::MIN,
        ]);
        for degrees in values {
            let expected = (degrees / 360.0).round();
            assert_eq!(
                whole_turns(degrees).to_bits(),
                expected.to_bits(),
                "{degrees}"
            );
        }
        assert!(whole_turns(f32::NAN).is_nan());
        assert_eq!(whole_turns(f32::INFINITY), f32::INFINITY);
    }

    #[test]
    fn quarter_turn_boundaries_are_exact() {
        for (angle, sine, cosine) in [
            (0.0, 0.0, 1.0),
            (180.0, 1.0, 0.0),
            (-180.0, -1.0, 0.0),
            (360.0, 0.0, -1.0),
            (540.0, -1.0, 0.0),
        ] {
            let (s, c) = half_angle_sin_cos_one(angle);
            assert!(
                (s - sine).abs() < 1e-7 && (c - cosine).abs() < 1e-7,
                "{angle}: {s} {c}"
            );
        }
    }

    #[test]
    fn euler_orders_round_trip_through_quaternions() {
        let orders = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
        ];
        for axes in orders {
            let angles = [31.0f32, -47.0, 112.0];
            let rotation = quat_from_rotation_channels(&[
                (axes[0], angles[0]),
                (axes[1], angles[1]),
                (axes[2], angles[2]),
            ]);
            let recovered =
                rotation_channels_from_quat(axes, rotation, angles).expect("distinct axes");
            for (a, b) in angles.iter().zip(recovered) {
                assert!(
                    (a - b).abs() < 1e-3,
                    "{axes:?}: {angles:?} vs {recovered:?}"
                );
            }
        }
    }

    #[test]
    fn decomposition_picks_the_turn_nearest_the_previous_angles() {
        let rotation = quat_from_rotation_channels(&[(2, 350.0)]);
        let recovered =
            rotation_channels_from_quat([2, 0, 1], rotation, [355.0, 0.0, 0.0]).expect("order");
        assert!((recovered[0] - 350.0).abs() < 1e-3, "{recovered:?}");
    }
}
