//! Concave containers for the section-4 tests.

use glam::{DQuat, DVec3};
use liquid::{BoxRegion, Container, ContainerSpec, Pose, Shape, World};

pub fn spec(id: &str, shape: Shape, position: DVec3, volume_ml: f64) -> ContainerSpec {
    ContainerSpec {
        id: id.into(),
        movable: true,
        shape,
        pose: Pose::new(position, DQuat::IDENTITY),
        volume_ml,
        gas_tight_walls: false,
    }
}

/// Arms 2 cm square, 15 cm tall, 4 cm apart, on a 2 cm high bottom.
pub const U_WIDTH: f64 = 0.02;
pub const U_HEIGHT: f64 = 0.15;
pub const U_GAP: f64 = 0.04;
pub const U_BOTTOM: f64 = 0.02;

pub fn u_tube() -> Shape {
    Shape::UTube {
        width: U_WIDTH,
        height: U_HEIGHT,
        gap: U_GAP,
        bottom_height: U_BOTTOM,
    }
}

/// A 24-sided bottle: an 8 cm wide, 12 cm tall body, a 3 cm shoulder, a 5 cm neck 2.4 cm wide.
pub fn wine_bottle() -> Shape {
    Shape::Bottle {
        body_radius: 0.04,
        body_height: 0.12,
        shoulder_height: 0.03,
        neck_radius: 0.012,
        neck_height: 0.05,
        segments: 24,
    }
}

/// Two 4 × 10 × 4 cm chambers joined at the top by a 2 cm long, 1 cm high tunnel.
pub const CHAMBER: f64 = 0.04;
pub const CHAMBER_HEIGHT: f64 = 0.1;
pub const TUNNEL: f64 = 0.02;
pub const TUNNEL_HEIGHT: f64 = 0.01;

pub fn two_chambers() -> Shape {
    let z = 0.5 * CHAMBER;
    Shape::BoxTree {
        boxes: vec![
            BoxRegion {
                min: DVec3::new(-CHAMBER, 0.0, -z),
                max: DVec3::new(0.0, CHAMBER_HEIGHT, z),
                parent: None,
            },
            BoxRegion {
                min: DVec3::new(0.0, CHAMBER_HEIGHT - TUNNEL_HEIGHT, -z),
                max: DVec3::new(TUNNEL, CHAMBER_HEIGHT, z),
                parent: Some(0),
            },
            BoxRegion {
                min: DVec3::new(TUNNEL, 0.0, -z),
                max: DVec3::new(TUNNEL + CHAMBER, CHAMBER_HEIGHT, z),
                parent: Some(1),
            },
        ],
        mouth: None,
    }
}

/// Volume (mL) of region `r` below world height `y`, from the region's own cavity.
pub fn region_below(c: &Container, r: usize, y: f64) -> f64 {
    let pose = c.pose();
    let up = pose.local_direction(DVec3::Y);
    c.regions().regions()[r]
        .cavity
        .volume_below(up, y - pose.position.y)
        * 1e6
}

/// World height range of region `r`'s cavity.
pub fn region_range(c: &Container, r: usize) -> (f64, f64) {
    let pose = c.pose();
    let up = pose.local_direction(DVec3::Y);
    let (lo, hi) = c.regions().regions()[r].cavity.height_range(up);
    (pose.position.y + lo, pose.position.y + hi)
}

/// World heights of connection `k`'s face: low_ab and high_ab.
pub fn connection_range(c: &Container, k: usize) -> (f64, f64) {
    let pose = c.pose();
    let up = pose.local_direction(DVec3::Y);
    let (lo, hi) = c.regions().connection_range(k, up);
    (pose.position.y + lo, pose.position.y + hi)
}

pub fn region_volumes(world: &World, c: usize) -> Vec<f64> {
    world.containers()[c]
        .region_states()
        .iter()
        .map(|s| s.volume_ml)
        .collect()
}

/// Every region's level is consistent with its volume: v_r(level) = V_r for a region that is
/// neither empty nor full, and the regions' volumes add up to the container's.
pub fn assert_levels_consistent(c: &Container, tolerance_ml: f64) {
    let states = c.region_states();
    let sum: f64 = states.iter().map(|s| s.volume_ml).sum();
    assert!(
        (sum - c.volume_ml()).abs() <= tolerance_ml + 1.0,
        "Σ V_i = {sum} but V = {}",
        c.volume_ml()
    );
    for (r, s) in states.iter().enumerate() {
        assert!(s.volume_ml.is_finite(), "region {r}: {s:?}");
        assert!(
            s.volume_ml >= -tolerance_ml && s.volume_ml <= s.capacity_ml + tolerance_ml,
            "region {r} volume {} outside [0, {}]",
            s.volume_ml,
            s.capacity_ml
        );
        if let Some(y) = s.surface_y {
            assert!(y.is_finite(), "region {r}: level {y}");
            if s.volume_ml < s.capacity_ml - tolerance_ml {
                let v = region_below(c, r, y);
                assert!(
                    (v - s.volume_ml).abs() <= tolerance_ml,
                    "region {r}: v(level {y}) = {v} but V = {}",
                    s.volume_ml
                );
            }
        }
    }
}
