//! The pass that prepares a new orientation measures on its way what its queries read first
//! (`Cavity::prepare_for`: the volume below F for V_m, the level's first guess), and the
//! vertices' runs find the extent, the lowest vertex and F: answers must be those of a cavity
//! queried without either, bit for bit, over random sequences of orientations (tilted, upright
//! with horizontal faces, upside down), heights and volumes.

use glam::{DQuat, DVec3};
use liquid::geometry::Cavity;
use liquid::geometry::shapes::{cuboid, cylinder, lathe};
use proptest::prelude::*;

/// Two copies of each mesh, built alike: one prepared with `prepare_for`, one not. Small and
/// fine meshes, a cup of three bands (20,000 faces) and a box (horizontal faces upright).
fn twins() -> Vec<(Cavity, Cavity)> {
    let make: [fn() -> Cavity; 4] = [
        || cylinder(0.04, 0.1, 12).unwrap(),
        || cuboid(DVec3::new(0.1, 0.2, 0.05)).unwrap(),
        || cylinder(0.04, 0.1, 700).unwrap(),
        || {
            lathe(
                &[(0.035, 0.0), (0.04, 0.03), (0.042, 0.07), (0.043, 0.1)],
                2500,
            )
            .unwrap()
        },
    ];
    make.iter().map(|m| (m(), m())).collect()
}

/// Every answer a step reads of one orientation, as bits.
fn answers(c: &Cavity, up: DVec3, h: f64, v: f64) -> Vec<u64> {
    let (lo, hi) = c.height_range(up);
    let f = c.outflow_point(up);
    let low = c.lowest_vertex(up);
    [
        c.volume_below(up, h),
        c.level_for_volume(up, v),
        c.section_area(up, h),
        c.max_volume(up),
        lo,
        hi,
        f.x,
        f.y,
        f.z,
        low.x,
        low.y,
        low.z,
    ]
    .map(f64::to_bits)
    .to_vec()
}

/// An up direction: a rotation of `Y` by small or large angles, or exactly upright or
/// upside down (where the cup's base and mouth, and the box's sides, are horizontal).
fn up_direction() -> impl Strategy<Value = DVec3> {
    prop_oneof![
        Just(DVec3::Y),
        Just(-DVec3::Y),
        (-0.3f64..0.3, -0.3f64..0.3).prop_map(|(a, b)| DQuat::from_euler(
            glam::EulerRot::XZY,
            a,
            b,
            0.0
        ) * DVec3::Y),
        (-3.2f64..3.2, -3.2f64..3.2).prop_map(|(a, b)| DQuat::from_euler(
            glam::EulerRot::XZY,
            a,
            b,
            0.0
        ) * DVec3::Y),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn a_pass_that_measures_on_its_way_answers_as_the_streaming_passes_bit_for_bit(
        steps in prop::collection::vec((up_direction(), 0.0f64..1.0, 0.0f64..1.0, any::<bool>()), 1..12)
    ) {
        for (prepared, fresh) in twins() {
            for &(up, at, fill, same_volume) in &steps {
                let (lo, hi) = fresh.height_range(up);
                let h = lo + at * (hi - lo);
                let v = fill * fresh.volume();
                // The level asked for is the one foreseen, or another (a volume that changed
                // between the pose and the level, as capture does).
                let asked = if same_volume { v } else { v * 0.9 };
                prepared.prepare_for(up, h, v);
                let got = answers(&prepared, up, h, asked);
                let want = answers(&fresh, up, h, asked);
                prop_assert_eq!(got, want, "up {} h {} v {}", up, h, v);
            }
        }
    }
}
